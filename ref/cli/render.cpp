// lfm render: the viewer, a bundle and a camera through raster/ (ref/render/render.h).
#include "raster/profile.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/bundle/bundle.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

namespace {

using nlohmann::json;

using lfm::cli::CameraArgs;
using lfm::cli::UsageError;
using lfm::cli::add_camera_options;
using lfm::cli::camera_of;

struct RenderArgs {
  std::string bundle, out, profile = "exact", fault = "none", dump_dir;
  CameraArgs cam;
  bool float_mode = false, json = false;
  int threads = 0;
  CLI::Option* profile_option = nullptr;
};

// Every option checked before the bundle is read.
void check_args(const RenderArgs& a) {
  lfm::cli::check_camera_args(a.cam);
  if (a.float_mode) {
    if (a.profile_option->count() > 0)
      throw UsageError("--float renders without a profile (ideal float arithmetic); drop --profile "
                       "or --float");
    if (a.fault != "none")
      throw UsageError("--fault applies to the profile renderer, not --float; drop one of them");
    if (!a.dump_dir.empty())
      throw UsageError("--dump-passes applies to the profile renderer, not --float; drop one of them");
  } else {
    lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a.profile); });
    lfm::cli::option_value("--fault", [&] { return lfm::parse_fault(a.fault); });
  }
}

int run_render(const RenderArgs& a) {
  check_args(a);
  const lfm::Bundle b = lfm::read_bundle(a.bundle, a.float_mode);
  const lfm::CameraView cam = camera_of(b, a.cam);
  const auto t0 = std::chrono::steady_clock::now();
  std::string what;
  if (a.float_mode) {
    lfm::write_image(a.out, lfm::render_float(b, cam, a.threads));
    what = "float";
  } else {
    const lfm::raster::Profile profile = lfm::raster::parse_profile(a.profile);
    std::vector<lfm::ImageU8> passes;
    const lfm::ImageU8 img = lfm::render_frame(b, cam, profile, lfm::parse_fault(a.fault), a.threads,
                                               a.dump_dir.empty() ? nullptr : &passes);
    if (!a.dump_dir.empty()) lfm::write_pass_images(a.dump_dir, passes);
    lfm::write_image(a.out, img);
    what = profile.name;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (a.json)
    std::cout << lfm::json_text(json{{"out", a.out}, {"mode", what}, {"width", cam.width},
                                     {"height", cam.height}, {"passes", b.passes.size()},
                                     {"fault", a.fault}, {"seconds", s}})
              << "\n";
  else
    std::printf("rendered %s (%dx%d, %s, %zu passes) in %.2f s\n", a.out.c_str(), cam.width,
                cam.height, what.c_str(), b.passes.size(), s);
  return lfm::cli::kExitOk;
}

const lfm::cli::Command render_cmd{
    "", "render", "render a bundle from a camera through raster/ (a profile) or in ideal float",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<RenderArgs>();
      app.add_option("BUNDLE", a->bundle, "bundle folder (lfm process)")->required();
      add_camera_options(app, a->cam);
      a->profile_option = app.add_option("--profile", a->profile,
                                         "rasterizer profile, PROFILE[:field=value,...] (not with --float)")
                              ->capture_default_str();
      app.add_flag("--float", a->float_mode,
                   "the same decomposition without quantization or saturation (EXR keeps floats)");
      app.add_option("--dump-passes", a->dump_dir, "write the framebuffer after every pass here");
      app.add_option("--fault", a->fault,
                     "render with a deliberate fault, to test checkers: drop-pass, swap-term-textures, "
                     "add-for-subtract, half-pixel-offset, mirror-view-map, slot-rect-off-by-one; on a "
                     "compressed bundle bc1-thirds-rounding, bc1-no-three-colour, bc1-blocks-transposed")
          ->capture_default_str();
      app.add_option("--out", a->out, "image file (PNG, EXR, ...)")->required();
      app.add_option("--threads", a->threads, "threads (0: all; the image does not depend on it)")
          ->check(lfm::cli::kRasterThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] { return run_render(*a); };
    }};

}  // namespace
