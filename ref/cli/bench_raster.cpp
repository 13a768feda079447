// `lfm bench raster`: the exact rasterizer's fused and plain executors against Mesa's
// llvmpipe and softpipe on the same LFM-like draw list, side by side in one run.
#include "raster/execute.h"
#include "ref/bench/raster_frames.h"
#include "ref/cli/command.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_render.h"
#endif

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

namespace {

struct Options {
  int size = 1024;
  int triangles = 3674;  // the Stanford bunny's count (FACTS.md orientation figures)
  int passes = 9;
  int frames = 5;
  int threads = 0;
  std::string profile = "exact";
  bool no_gl = false;
  bool json = false;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

template <typename F>
std::vector<double> time_runs(int frames, F&& frame) {
  frame();  // warm-up, untimed
  std::vector<double> seconds;
  for (int i = 0; i < frames; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    frame();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return seconds;
}

const lfm::cli::Command reg{
    "bench", "raster",
    "time the fused and plain executors and llvmpipe/softpipe on an LFM-like frame",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Options>();
      app.add_option("--size", o->size, "frame width and height in pixels")->check(CLI::Range(16, 8192));
      app.add_option("--triangles", o->triangles, "about this many triangles")->check(CLI::Range(8, 2000000));
      app.add_option("--passes", o->passes, "product passes")->check(CLI::Range(1, 64));
      app.add_option("--frames", o->frames, "timed frames per renderer (median reported)")->check(CLI::Range(1, 1000));
      app.add_option("--threads", o->threads, "threads for raster/ (0: all)");
      app.add_option("--profile", o->profile, "raster/ profile");
      app.add_flag("--no-gl", o->no_gl, "skip the OSMesa drivers");
      app.add_flag("--json", o->json, "print one JSON object");
      return [o] {
        using namespace lfm;
        const raster::DrawList list = bench::lfm_like_frame(o->size, o->triangles, o->passes);
        const raster::Profile profile = raster::parse_profile(o->profile);
        nlohmann::json out;
        out["size"] = o->size;
        out["triangles"] = list.triangles.size();
        out["passes"] = list.passes.size();
        out["frames"] = o->frames;
        out["profile"] = profile.name;
        raster::Framebuffer fused_fb, plain_fb;
        const double fused = median(time_runs(o->frames, [&] {
          fused_fb = raster::execute(list, profile, {raster::Executor::fused, o->threads});
        }));
        const double plain = median(time_runs(o->frames, [&] {
          plain_fb = raster::execute(list, profile, {raster::Executor::plain, o->threads});
        }));
        out["fused_s"] = fused;
        out["plain_s"] = plain;
        out["fused_equals_plain"] = fused_fb.color == plain_fb.color && fused_fb.writes == plain_fb.writes;
        std::size_t covered = 0;
        for (auto w : fused_fb.writes) covered += w > 0;
        out["covered_pixels"] = covered;
#ifdef LFM_WITH_GL
        if (!o->no_gl) {
          for (const char* name : {"llvmpipe", "softpipe"}) {
            try {
              gl::GlSession session(gl::driver_by_name(name));
              out[std::string(name) + "_s"] = median(session.time_frames(list, o->frames));
              out[std::string(name) + "_renderer"] = session.renderer();
            } catch (const std::exception& e) {
              out[std::string(name) + "_error"] = e.what();
            }
          }
          if (out.contains("llvmpipe_s") && out["llvmpipe_s"].get<double>() > 0)
            out["ratio_llvmpipe"] = fused / out["llvmpipe_s"].get<double>();
          if (out.contains("softpipe_s") && out["softpipe_s"].get<double>() > 0)
            out["ratio_softpipe"] = fused / out["softpipe_s"].get<double>();
        }
#endif
        if (o->json) {
          std::cout << out.dump(2) << "\n";
        } else {
          std::printf("frame %dx%d, %zu triangles, %zu passes, median of %d frames\n", o->size,
                      o->size, list.triangles.size(), list.passes.size(), o->frames);
          for (const char* k : {"fused_s", "plain_s", "llvmpipe_s", "softpipe_s", "ratio_llvmpipe", "ratio_softpipe"})
            if (out.contains(k)) std::printf("  %-15s %.4f\n", k, out[k].get<double>());
          std::printf("  fused == plain: %s\n", out["fused_equals_plain"].get<bool>() ? "yes" : "NO");
        }
        return out["fused_equals_plain"].get<bool>() ? 0 : 1;
      };
    }};

}  // namespace
