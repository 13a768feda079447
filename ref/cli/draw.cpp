// `lfm draw`: renders a draw-list file (raster/draw_list_io.h) with raster/ under a profile and
// writes the frame as an RGB8 PNG, top row first (the framebuffer is bottom row first, so rows
// are flipped; alpha is dropped, as viewers would hide pixels by it), and optionally the
// per-pixel fragment counts as an 8-bit grey PNG (value = fragments written, saturating at 255).
#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/base/framebuffer_image.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

namespace {

struct Options {
  std::string file;
  std::string profile;
  std::string executor = "fused";
  int threads = 0;
  std::string out;
  std::string writes;
  bool json = false;
};

// Outputs are exact 8-bit data: only PNG (lossless, 8 bits) is accepted.
void require_png(const std::string& option, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".png")
    throw lfm::cli::UsageError(option + " " + path +
                               ": must name a .png file (8-bit lossless: the pixels are exact)");
}

const lfm::cli::Command reg{
    "", "draw", "render a draw-list file (.drawlist) with raster/ under a profile into a PNG",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Options>();
      // No CLI::ExistingFile check: a missing input is an error (exit 3, read_draw_list names
      // the file), not a usage error.
      app.add_option("FILE", o->file, "draw-list file (format: raster/draw_list_io.h)")->required();
      app.add_option("--profile", o->profile,
                     "raster profile: exact, llvmpipe or softpipe, optionally "
                     "NAME:field=value,... (see lfm profiles)")
          ->required();
      app.add_option("--executor", o->executor, "raster executor")
          ->check(CLI::IsMember({"plain", "fused"}))->capture_default_str();
      app.add_option("--threads", o->threads, "raster threads (0: all cores)")
          ->capture_default_str()->check(lfm::cli::kRasterThreadsCheck);
      app.add_option("--out", o->out, "the frame: RGB8 PNG, top row first, alpha dropped")
          ->required();
      app.add_option("--writes", o->writes,
                     "fragments written per pixel: 8-bit grey PNG, top row first");
      app.add_flag("--json", o->json, "print one JSON object");
      return [o] {
        using namespace lfm;
        require_png("--out", o->out);
        if (!o->writes.empty()) require_png("--writes", o->writes);
        const raster::Profile profile = cli::option_value("--profile", [&] { return raster::parse_profile(o->profile); });
        const raster::DrawList list = raster::read_draw_list(o->file);
        raster::ExecuteOptions options;
        options.executor = o->executor == "plain" ? raster::Executor::plain : raster::Executor::fused;
        options.threads = o->threads;
        const raster::Framebuffer fb = raster::execute(list, profile, options);
        write_image(o->out, framebuffer_to_image(fb, true));
        if (!o->writes.empty()) write_image(o->writes, framebuffer_writes_to_image(fb));
        std::int64_t covered = 0;
        for (std::uint8_t w : fb.writes) covered += w != 0;
        if (o->json) {
          nlohmann::json j{{"file", o->file},
                           {"width", fb.width},
                           {"height", fb.height},
                           {"triangles", list.triangles.size()},
                           {"passes", list.passes.size()},
                           {"textures", list.textures.size()},
                           {"profile", o->profile},
                           {"executor", o->executor},
                           {"covered_pixels", covered},
                           {"out", o->out}};
          if (!o->writes.empty()) j["writes"] = o->writes;
          std::cout << lfm::json_text(j, 2) << "\n";
        } else {
          std::printf("draw: %s: %dx%d, %zu triangles, %zu passes, profile %s (%s): %lld pixels "
                      "covered -> %s%s%s\n",
                      o->file.c_str(), fb.width, fb.height, list.triangles.size(),
                      list.passes.size(), o->profile.c_str(), o->executor.c_str(),
                      static_cast<long long>(covered), o->out.c_str(),
                      o->writes.empty() ? "" : ", ", o->writes.c_str());
        }
        return cli::kExitOk;
      };
    }};

}  // namespace
