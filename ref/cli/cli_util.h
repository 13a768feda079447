// Small helpers shared by the lfm subcommands: thread defaults, option checks with readable
// messages, image sizes and the camera options of the viewer commands (render, export-draws).
#pragma once

#include "raster/draw_list.h"
#include "ref/bundle/bundle.h"
#include "ref/cli/command.h"
#include "ref/render/render.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/calibration.h"

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

namespace lfm::cli {

inline int default_threads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// ---- option checks ----------------------------------------------------------------------
// CLI11's PositiveNumber and NonNegativeNumber print the range of a double (300 digits); these
// say what is expected in words: "--threads: expected an integer >= 1, got 0".

inline CLI::Validator integer_at_least(long long lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        long long v = 0;
        const char* b = s.data() + (!s.empty() && s[0] == '+');
        const auto [p, ec] = std::from_chars(b, s.data() + s.size(), v);
        if (ec != std::errc() || p != s.data() + s.size() || s.empty())
          return "expected an integer, got '" + s + "'";
        if (v < lo) return "expected an integer >= " + std::to_string(lo) + ", got " + s;
        return {};
      },
      "", "INT>=" + std::to_string(lo));
}

// A finite number >= lo ("0: the default" options take lo = 0).
inline CLI::Validator number_at_least(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
          return "expected a finite number, got '" + s + "'";
        if (v < lo) {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%g", lo);
          return std::string("expected a number >= ") + buf + ", got " + s;
        }
        return {};
      },
      "", "NUMBER>=" + std::to_string(lo));
}

// Worker threads: at least 1. Raster threads: 0 (all cores) or more.
inline CLI::Validator kThreadsCheck = integer_at_least(1);
inline CLI::Validator kRasterThreadsCheck = integer_at_least(0);

// Runs `parse` (a stage's parser of an option value: a profile, a method name, ...) and turns
// what it throws into a UsageError naming the option.
template <typename F>
auto option_value(const std::string& option, F&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const std::exception& e) {
    throw UsageError(option + ": " + e.what());
  }
}

// `--view-res`: 8, 16, 32, or "auto" (stored as kViewResolutionAuto: each owner's own,
// view_resampling.h). The value is checked when the command runs (check_view_resolution_option).
inline CLI::Option* add_view_res_option(CLI::App& app, int& n, const std::string& help) {
  return app.add_option("--view-res", n, help + " (8, 16, 32 or auto: per vertex from its views)")
      ->transform(CLI::Transformer(std::map<std::string, std::string>{
          {"auto", std::to_string(kViewResolutionAuto)}}));
}
inline CLI::Option* add_view_res_option(CLI::App& app, std::vector<int>& n, const std::string& help) {
  return app.add_option("--view-res", n, help + " (each 8, 16, 32 or auto: per vertex from its views)")
      ->delimiter(',')
      ->transform(CLI::Transformer(std::map<std::string, std::string>{
          {"auto", std::to_string(kViewResolutionAuto)}}));
}

// `--view-interp`: delaunay or mls (view_resampling.h ViewInterpolation), parsed into the enum;
// one value, or (a vector) comma separated. The default shown is the value bound.
inline CLI::Option* add_view_interp_option(CLI::App& app, ViewInterpolation& v, const std::string& help) {
  return app
      .add_option("--view-interp",
                  [&v](const CLI::results_t& r) {
                    v = view_interpolation_from_string(r.at(0));
                    return true;
                  },
                  help + " (delaunay: linear, the paper's; mls: quadratic moving least squares)")
      ->check(CLI::IsMember({"delaunay", "mls"}))
      ->type_name("TEXT")
      ->default_str(std::string(to_string(v)));
}
inline CLI::Option* add_view_interp_option(CLI::App& app, std::vector<ViewInterpolation>& v, const std::string& help) {
  return app
      .add_option("--view-interp",
                  [&v](const CLI::results_t& r) {
                    v.clear();
                    for (const std::string& s : r) v.push_back(view_interpolation_from_string(s));
                    return true;
                  },
                  help)
      ->delimiter(',')
      ->expected(1, CLI::detail::expected_max_vector_size)
      ->check(CLI::IsMember({"delaunay", "mls"}))
      ->type_name("TEXT ...");
}

// `--quant-steps`: the terms' steps of --compress quant and pack (ref/bundle/compress.h), comma
// separated; checked with the compression (check_compress_options).
inline CLI::Option* add_quant_steps_option(CLI::App& app, std::vector<int>& steps) {
  return app
      .add_option("--quant-steps", steps,
                  "quant and pack: each term's step in 8-bit levels, term 1 first, the last repeating (default 1,16: "
                  "term 1 as it is, later terms to multiples of 16)")
      ->delimiter(',');
}

// "WxH", each in 1 .. raster::kMaxFramebufferSize.
inline std::pair<int, int> parse_size(const std::string& s, const std::string& option = "--size") {
  int w = 0, h = 0;
  char x = 0;
  char rest = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') ||
      w < 1 || h < 1 || w > raster::kMaxFramebufferSize || h > raster::kMaxFramebufferSize)
    throw UsageError(option + " '" + s + "': expected WxH, each in 1.." +
                     std::to_string(raster::kMaxFramebufferSize));
  return {w, h};
}

// ---- --camera NAME | --look-at eye,target[,up] [--fov D], and --size WxH ---------------------

inline constexpr int kLookAtDefaultSize = 512;

struct CameraArgs {
  std::string camera;
  std::vector<double> look_at;
  double fov = 36;
  std::string size;
  CLI::Option* fov_option = nullptr;  // to tell a given --fov from the default
};

inline void add_camera_options(CLI::App& app, CameraArgs& a) {
  app.add_option("--camera", a.camera, "a camera of the bundle (its case's render cameras)");
  app.add_option("--look-at", a.look_at, "eye x,y,z, target x,y,z [, up x,y,z] (comma separated; "
                                         "up defaults to 0,1,0)")
      ->delimiter(',')
      ->expected(6, 9);
  a.fov_option = app.add_option("--fov", a.fov, "horizontal field of view in degrees, above 0 and "
                                                "below 179 (with --look-at)")
                     ->capture_default_str();
  app.add_option("--size", a.size, "image size WxH (default: the camera's; 512x512 with --look-at)");
}

inline Eigen::Vector3d look_at_up(const CameraArgs& a) {
  const auto& v = a.look_at;
  return v.size() == 9 ? Eigen::Vector3d(v[6], v[7], v[8]) : Eigen::Vector3d(0, 1, 0);
}

// The camera options checked before any work (calibration.h look_at_problem: the rule every
// reader of cameras applies): UsageError naming the option.
inline void check_camera_args(const CameraArgs& a) {
  if (a.camera.empty() == a.look_at.empty())
    throw UsageError("give exactly one of --camera NAME and --look-at ...");
  if (!a.look_at.empty() && a.look_at.size() != 6 && a.look_at.size() != 9)
    throw UsageError("--look-at: expected 6 values (eye, target) or 9 (eye, target, up), got " +
                     std::to_string(a.look_at.size()));
  if (!a.camera.empty() && a.fov_option && a.fov_option->count() > 0)
    throw UsageError("--fov goes with --look-at; a bundle camera has its own field of view "
                     "(--size resizes it)");
  int w = kLookAtDefaultSize, h = kLookAtDefaultSize;
  if (!a.size.empty()) std::tie(w, h) = parse_size(a.size);
  if (a.look_at.empty()) return;
  const auto& v = a.look_at;
  if (auto p = look_at_problem({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, look_at_up(a), a.fov, w, h)) {
    const char* option = p->part == CameraPart::fov ? "--fov" : p->part == CameraPart::size ? "--size" : "--look-at";
    throw UsageError(std::string(option) + ": " + p->what);
  }
}

inline CameraView camera_of(const Bundle& b, const CameraArgs& a) {
  check_camera_args(a);
  CameraView cam;
  if (!a.camera.empty()) {
    cam = bundle_camera(b, a.camera);
  } else {
    const auto& v = a.look_at;
    cam = look_at_camera({v[0], v[1], v[2]}, {v[3], v[4], v[5]}, look_at_up(a), a.fov,
                         kLookAtDefaultSize, kLookAtDefaultSize);
  }
  if (!a.size.empty()) {
    auto [w, h] = parse_size(a.size);
    if (w != cam.width || h != cam.height) cam = resize_camera(cam, w, h);
  }
  return cam;
}

}  // namespace lfm::cli
