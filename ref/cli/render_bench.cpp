// lfm export-draws / bench render: a bundle's frame as a draw-list file, and its timing
// against llvmpipe on the same draw list.
#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/bundle/bundle.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_render.h"
#endif

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ExportArgs {
  std::string bundle, out, fault = "none";
  lfm::cli::CameraArgs cam;
};

const lfm::cli::Command export_cmd{
    "", "export-draws",
    "write the exact draw list of one frame of a bundle (per-pass vertex attributes included)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ExportArgs>();
      app.add_option("BUNDLE", a->bundle, "bundle folder")->required();
      lfm::cli::add_camera_options(app, a->cam);
      app.add_option("--fault", a->fault, "a deliberate fault (see lfm render --fault)")->capture_default_str();
      app.add_option("--out", a->out, "draw-list file (.drawlist)")->required();
      return [a] {
        const lfm::Bundle b = lfm::read_bundle(a->bundle);
        const lfm::CameraView cam = lfm::cli::camera_of(b, a->cam);
        const lfm::raster::DrawList list = lfm::build_draw_list(b, cam, lfm::parse_fault(a->fault));
        lfm::raster::write_draw_list(list, a->out);
        std::printf("wrote %s: %dx%d, %zu triangles, %zu passes, %zu textures\n", a->out.c_str(),
                    list.width, list.height, list.triangles.size(), list.passes.size(),
                    list.textures.size());
        return lfm::cli::kExitOk;
      };
    }};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct BenchArgs {
  std::string bundle, case_file = "cases/bunny.json", camera = "front", size = "1024x1024",
                      profile = "exact";
  int rank = 3, frames = 5, threads = 0;
  bool no_gl = false, json = false;
};

const lfm::cli::Command bench_render_cmd{
    "bench", "render",
    "time one bundle frame through raster/ and through llvmpipe (same draw list, one run)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<BenchArgs>();
      app.add_option("--bundle", a->bundle, "bundle folder (default: process --case with svd, --rank)");
      app.add_option("--case", a->case_file, "case processed when no --bundle is given")->capture_default_str();
      app.add_option("--rank", a->rank, "K when processing the case")->capture_default_str();
      app.add_option("--camera", a->camera, "bundle camera")->capture_default_str();
      app.add_option("--size", a->size, "frame size WxH")->capture_default_str();
      app.add_option("--profile", a->profile, "raster/ profile")->capture_default_str();
      app.add_option("--frames", a->frames, "timed frames (median)")->check(CLI::Range(1, 1000))->capture_default_str();
      app.add_option("--threads", a->threads, "raster/ threads (0: all)");
      app.add_flag("--no-gl", a->no_gl, "skip llvmpipe");
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        lfm::Bundle b;
        const fs::path tmp = fs::temp_directory_path() / ("lfm-bench-render-" + std::to_string(::getpid()));
        if (a->bundle.empty()) {
          lfm::ProcessOptions o;
          o.factor.rank = a->rank;
          o.float_atlases = false;
          o.resample.threads = lfm::cli::default_threads();
          try {
            const lfm::PipelineInput in =
                lfm::read_input(a->case_file, tmp / "capture", o.resample.threads, o.resample.progress);
            lfm::ResampledLightField lf = lfm::resample_input(in, o.resample);
            b = lfm::bundle_light_field(lf, in, o, nullptr, nullptr, true);
          } catch (...) {
            fs::remove_all(tmp);
            throw;
          }
          fs::remove_all(tmp);
        } else {
          b = lfm::read_bundle(a->bundle);
        }
        auto [w, h] = lfm::cli::parse_size(a->size);
        const lfm::CameraView cam = lfm::resize_camera(lfm::bundle_camera(b, a->camera), w, h);
        const lfm::raster::DrawList list = lfm::build_draw_list(b, cam);
        const lfm::raster::Profile profile = lfm::raster::parse_profile(a->profile);
        std::vector<double> ours;
        lfm::raster::Framebuffer fb;
        for (int i = 0; i < a->frames; ++i) {
          const auto t0 = std::chrono::steady_clock::now();
          fb = lfm::raster::execute(list, profile, {lfm::raster::Executor::fused, a->threads});
          ours.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::size_t covered = 0;
        for (auto v : fb.writes) covered += v > 0;
        json j = {{"bench", "render"}, {"width", w}, {"height", h}, {"profile", profile.name},
                  {"triangles", list.triangles.size()}, {"passes", list.passes.size()},
                  {"covered_pixels", covered}, {"frames", a->frames}, {"ours_s", median(ours)}};
#ifdef LFM_WITH_GL
        if (!a->no_gl) {
          try {
            lfm::gl::GlSession s(lfm::gl::driver_by_name("llvmpipe"));
            j["llvmpipe_s"] = median(s.time_frames(list, a->frames));
            j["llvmpipe_renderer"] = s.renderer();
            j["ratio_llvmpipe"] = median(ours) / j["llvmpipe_s"].get<double>();
          } catch (const std::exception& e) {
            j["llvmpipe_error"] = e.what();
          }
        }
#endif
        std::cout << (a->json ? j.dump() : j.dump(2)) << "\n";
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
