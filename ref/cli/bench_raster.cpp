// `lfm bench raster`: the exact rasterizer's fused and plain executors against Mesa's
// llvmpipe and softpipe on the same LFM-like draw list, side by side in one run
// (ref/bench/raster_bench.h, ref/gl/gl_bench.h). Exit 1 when fused and plain differ.
#include "raster/profile.h"
#include "ref/base/json_text.h"
#include "ref/bench/raster_bench.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_bench.h"
#endif

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace {

struct Options {
  lfm::bench::RasterBenchOptions o;
  bool no_gl = false;
  bool json = false;
};

const lfm::cli::Command reg{
    "bench", "raster",
    "time the fused and plain executors and llvmpipe/softpipe on an LFM-like frame",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<Options>();
      lfm::bench::RasterBenchOptions& o = a->o;
      app.add_option("--size", o.size, "frame width and height in pixels")->check(CLI::Range(16, 8192));
      app.add_option("--triangles", o.triangles, "about this many triangles")->check(CLI::Range(8, 2000000));
      app.add_option("--passes", o.passes, "product passes")->check(CLI::Range(1, 64));
      app.add_option("--frames", o.frames, "timed frames per renderer (median reported)")->check(CLI::Range(1, 1000));
      app.add_option("--threads", o.threads, "threads for raster/ (0: all)")->check(lfm::cli::kRasterThreadsCheck);
      app.add_option("--profile", o.profile, "raster/ profile");
      app.add_flag("--no-gl", a->no_gl, "skip the OSMesa drivers");
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a->o.profile); });
        lfm::bench::RasterBench b = lfm::bench::run_raster_bench(a->o);
        nlohmann::json& out = b.result;
#ifdef LFM_WITH_GL
        if (!a->no_gl) lfm::gl::add_gl_timings(out, b.list, a->o.frames, {"llvmpipe", "softpipe"}, b.fused_s);
#endif
        if (a->json) {
          std::cout << lfm::json_text(out, 2) << "\n";
        } else {
          std::printf("frame %dx%d, %zu triangles, %zu passes, median of %d frames\n", a->o.size,
                      a->o.size, b.list.triangles.size(), b.list.passes.size(), a->o.frames);
          for (const char* k : {"fused_s", "plain_s", "llvmpipe_s", "softpipe_s", "ratio_llvmpipe", "ratio_softpipe"})
            if (out.contains(k)) std::printf("  %-15s %.4f\n", k, out[k].get<double>());
          std::printf("  fused == plain: %s\n", b.fused_equals_plain ? "yes" : "NO");
        }
        return b.fused_equals_plain ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
      };
    }};

}  // namespace
