// lfm render / bench render: the viewer, a bundle and a camera through raster/.
#include "raster/profile.h"
#include "ref/bundle.h"
#include "ref/calibration.h"
#include "ref/cli/command.h"
#include "ref/image_io.h"
#include "ref/render.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CameraArgs {
  std::string camera;
  std::vector<double> look_at;  // ex ey ez tx ty tz [ux uy uz]
  double fov = 36;
  std::string size;             // WxH
};

void add_camera_options(CLI::App& app, CameraArgs& a) {
  app.add_option("--camera", a.camera, "a camera of the bundle (its case's render cameras)");
  app.add_option("--look-at", a.look_at, "eye x,y,z, target x,y,z [, up x,y,z] (comma separated)")
      ->delimiter(',')
      ->expected(6, 9);
  app.add_option("--fov", a.fov, "horizontal field of view in degrees (with --look-at)")->capture_default_str();
  app.add_option("--size", a.size, "image size WxH (default: the camera's; 512x512 with --look-at)");
}

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(s.c_str(), "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1 ||
      w > lfm::raster::kMaxFramebufferSize || h > lfm::raster::kMaxFramebufferSize)
    throw std::runtime_error("--size '" + s + "': expected WxH, each in 1.." +
                             std::to_string(lfm::raster::kMaxFramebufferSize));
  return {w, h};
}

lfm::CameraView camera_of(const lfm::Bundle& b, const CameraArgs& a) {
  if (a.camera.empty() == a.look_at.empty())
    throw std::runtime_error("give exactly one of --camera NAME and --look-at ...");
  lfm::CameraView cam;
  if (!a.camera.empty()) {
    cam = lfm::bundle_camera(b, a.camera);
  } else {
    const Eigen::Vector3d eye(a.look_at[0], a.look_at[1], a.look_at[2]);
    const Eigen::Vector3d target(a.look_at[3], a.look_at[4], a.look_at[5]);
    const Eigen::Vector3d up = a.look_at.size() == 9
                                   ? Eigen::Vector3d(a.look_at[6], a.look_at[7], a.look_at[8])
                                   : Eigen::Vector3d(0, 1, 0);
    auto [w, h] = a.size.empty() ? std::pair<int, int>{512, 512} : parse_size(a.size);
    cam = lfm::look_at_camera(eye, target, up, a.fov, w, h);
  }
  if (!a.size.empty()) {
    auto [w, h] = parse_size(a.size);
    if (w != cam.width || h != cam.height) cam = lfm::resize_camera(cam, w, h);
  }
  return cam;
}

struct RenderArgs {
  std::string bundle, out, profile = "exact", fault = "none", dump_dir;
  CameraArgs cam;
  bool float_mode = false, json = false;
  int threads = 0;
};

int run_render(const RenderArgs& a) {
  const lfm::Bundle b = lfm::read_bundle(a.bundle, a.float_mode);
  const lfm::CameraView cam = camera_of(b, a.cam);
  const auto t0 = std::chrono::steady_clock::now();
  std::string what;
  if (a.float_mode) {
    if (a.fault != "none") throw std::runtime_error("--fault applies to the profile renderer, not --float");
    lfm::write_image(a.out, lfm::render_float(b, cam, a.threads));
    what = "float";
  } else {
    const lfm::raster::Profile profile = lfm::raster::parse_profile(a.profile);
    std::vector<lfm::ImageU8> passes;
    const lfm::ImageU8 img = lfm::render_frame(b, cam, profile, lfm::parse_fault(a.fault), a.threads,
                                               a.dump_dir.empty() ? nullptr : &passes);
    if (!a.dump_dir.empty()) {
      fs::create_directories(a.dump_dir);
      for (std::size_t i = 0; i < passes.size(); ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "pass_%03zu.png", i);
        lfm::write_image((fs::path(a.dump_dir) / name).string(), passes[i]);
      }
    }
    lfm::write_image(a.out, img);
    what = profile.name;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (a.json)
    std::cout << json{{"out", a.out}, {"mode", what}, {"width", cam.width}, {"height", cam.height},
                      {"passes", b.passes.size()}, {"fault", a.fault}, {"seconds", s}}
                     .dump()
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
      app.add_option("--profile", a->profile, "rasterizer profile, PROFILE[:field=value,...]")->capture_default_str();
      app.add_flag("--float", a->float_mode,
                   "the same decomposition without quantization or saturation (EXR keeps floats)");
      app.add_option("--dump-passes", a->dump_dir, "write the framebuffer after every pass here");
      app.add_option("--fault", a->fault,
                     "render with a deliberate fault, to test checkers: drop-pass, swap-term-textures, "
                     "add-for-subtract, half-pixel-offset, mirror-view-map, slot-rect-off-by-one")
          ->capture_default_str();
      app.add_option("--out", a->out, "image file (PNG, EXR, ...)")->required();
      app.add_option("--threads", a->threads, "threads (0: all; the image does not depend on it)");
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] { return run_render(*a); };
    }};

}  // namespace
