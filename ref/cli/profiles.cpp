// `lfm profiles`: the shipped hardware profiles and every field's value.
#include "raster/profile.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"

#include <cstdio>
#include <memory>

namespace {

const lfm::cli::Command reg{
    "", "profiles", "list the rasterizer profiles and their fields (PROFILE[:field=value,...])",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto spec = std::make_shared<std::string>();
      app.add_option("PROFILE", *spec, "a profile, optionally with overrides; all when omitted");
      return [spec] {
        using namespace lfm::raster;
        if (!spec->empty()) {
          const Profile p = lfm::cli::option_value("PROFILE", [&] { return parse_profile(*spec); });
          std::printf("%s\n%s", p.name.c_str(), describe_profile(p).c_str());
          return lfm::cli::kExitOk;
        }
        for (const Profile* p : all_profiles())
          std::printf("%s: %s\n%s\n", p->name.c_str(), p->description.c_str(), describe_profile(*p).c_str());
        // The BC1 decodes by name (raster/bc1.h gives each one's source), for bc1_decode=NAME.
        std::printf("bc1_decode values:");
        for (Bc1Decode d : all_bc1_decodes()) std::printf(" %s", bc1_decode_name(d));
        std::printf("\n");
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
