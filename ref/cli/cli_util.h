// Small helpers shared by the lfm subcommands: thread defaults, peak memory, image sizes and
// the camera options of the viewer commands (render, export-draws).
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"

#include <CLI/CLI.hpp>
#include <sys/resource.h>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace lfm::cli {

inline int default_threads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Peak resident memory of this process (Linux reports kilobytes).
inline double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

// "WxH", each in 1 .. raster::kMaxFramebufferSize.
inline std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(s.c_str(), "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1 ||
      w > raster::kMaxFramebufferSize || h > raster::kMaxFramebufferSize)
    throw std::runtime_error("--size '" + s + "': expected WxH, each in 1.." +
                             std::to_string(raster::kMaxFramebufferSize));
  return {w, h};
}

// --camera NAME | --look-at eye,target[,up] [--fov D], and --size WxH.
struct CameraArgs {
  std::string camera;
  std::vector<double> look_at;
  double fov = 36;
  std::string size;
};

inline void add_camera_options(CLI::App& app, CameraArgs& a) {
  app.add_option("--camera", a.camera, "a camera of the bundle (its case's render cameras)");
  app.add_option("--look-at", a.look_at, "eye x,y,z, target x,y,z [, up x,y,z] (comma separated)")
      ->delimiter(',')
      ->expected(6, 9);
  app.add_option("--fov", a.fov, "horizontal field of view in degrees (with --look-at)")->capture_default_str();
  app.add_option("--size", a.size, "image size WxH (default: the camera's; 512x512 with --look-at)");
}

inline CameraView camera_of(const Bundle& b, const CameraArgs& a) {
  if (a.camera.empty() == a.look_at.empty())
    throw std::runtime_error("give exactly one of --camera NAME and --look-at ...");
  CameraView cam;
  if (!a.camera.empty()) {
    cam = bundle_camera(b, a.camera);
  } else {
    const auto& v = a.look_at;
    const Eigen::Vector3d up = v.size() == 9 ? Eigen::Vector3d(v[6], v[7], v[8]) : Eigen::Vector3d(0, 1, 0);
    cam = look_at_camera({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, up, a.fov, 512, 512);
  }
  if (!a.size.empty()) {
    auto [w, h] = parse_size(a.size);
    if (w != cam.width || h != cam.height) cam = resize_camera(cam, w, h);
  }
  return cam;
}

}  // namespace lfm::cli
