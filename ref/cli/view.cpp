// lfm view: the bundle viewer as a self-contained WebGL2 page (ref/conform/viewer.h).
#include "ref/cli/command.h"
#include "ref/conform/viewer.h"

#include <cstdio>
#include <memory>
#include <string>

namespace {

struct ViewArgs {
  std::string bundle, out;
};

const lfm::cli::Command view_cmd{
    "", "view",
    "write a self-contained web page that renders a bundle with WebGL2 (WSAD, =/-, mouse)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ViewArgs>();
      app.add_option("BUNDLE", a->bundle, "bundle folder (lfm process)")->required();
      app.add_option("--out", a->out, "folder for index.html and bundle.js (replaced whole when it is "
                                      "empty or an earlier view page)")->required();
      return [a] {
        const lfm::ViewerStats s = lfm::write_viewer(a->bundle, a->out);
        std::printf("wrote %s/index.html (%d atlases, %.1f MB): open it in a browser with WebGL2\n",
                    a->out.c_str(), s.atlases, s.bytes / 1e6);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
