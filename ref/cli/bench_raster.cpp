// `lfm bench raster`: the exact rasterizer's fused and plain executors against Mesa's
// llvmpipe and softpipe on the same LFM-like draw list, side by side in one run
// (ref/bench/raster_bench.h, ref/gl/gl_bench.h); --bc1 adds the same frame with its textures
// stored as BC1. Exit 1 when fused and plain differ.
#include "raster/decoded_textures.h"
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/base/json_text.h"
#include "ref/bench/raster_bench.h"
#include "ref/bench/timing.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_bench.h"
#endif

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <random>

namespace {

struct Options {
  lfm::bench::RasterBenchOptions o;
  bool no_gl = false;
  bool json = false;
  bool bc1 = false;
};

// The frame with every texture stored as bc1 blocks of its size, timed with the fused executor
// as the uncompressed frame is: bc1_fused_s and ratio_bc1 (bc1 / uncompressed). The blocks are
// random (fixed seed). The decodes are kept from frame to frame (raster/decoded_textures.h), as
// a renderer drawing many frames keeps them, so the timed frames are the steady ones: rgb8
// sampling of texels of the same size, whatever they hold, plus finding each texture's decode
// by its content. bc1_first_frame_s is a frame that decodes every texture (a cache of its own).
void add_bc1_timing(nlohmann::json& out, const lfm::bench::RasterBench& b, const Options& a) {
  lfm::raster::DrawList list = b.list;
  std::mt19937_64 rng(24);
  for (lfm::raster::Texture& t : list.textures) {
    t.format = lfm::raster::TextureFormat::bc1;
    t.texels.resize(t.texel_bytes());
    for (auto& byte : t.texels) byte = static_cast<std::uint8_t>(rng() >> 56);
  }
  const lfm::raster::Profile profile = lfm::raster::parse_profile(a.o.profile);
  lfm::raster::DecodedTextures decoded;
  lfm::raster::Framebuffer fb;  // one framebuffer for every frame, as the uncompressed frames'
  const double s = lfm::bench::median(lfm::bench::time_runs(a.o.frames, [&] {
    lfm::raster::execute(list, profile, fb, {lfm::raster::Executor::fused, a.o.threads, &decoded});
  }));
  const double first = lfm::bench::median(lfm::bench::time_runs(a.o.frames, [&] {
    lfm::raster::DecodedTextures fresh;
    lfm::raster::execute(list, profile, fb, {lfm::raster::Executor::fused, a.o.threads, &fresh});
  }));
  out["bc1_fused_s"] = s;
  out["bc1_first_frame_s"] = first;
  out["ratio_bc1"] = b.fused_s > 0 ? s / b.fused_s : 0.0;
}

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
      app.add_flag("--bc1", a->bc1, "also time the frame with bc1 textures (bc1_fused_s, ratio_bc1)");
      return [a] {
        lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a->o.profile); });
        lfm::bench::RasterBench b = lfm::bench::run_raster_bench(a->o);
        nlohmann::json& out = b.result;
        if (a->bc1) add_bc1_timing(out, b, *a);
#ifdef LFM_WITH_GL
        if (!a->no_gl) lfm::gl::add_gl_timings(out, b.list, a->o.frames, {"llvmpipe", "softpipe"}, b.fused_s);
#endif
        if (a->json) {
          std::cout << lfm::json_text(out, 2) << "\n";
        } else {
          std::printf("frame %dx%d, %zu triangles, %zu passes, median of %d frames\n", a->o.size,
                      a->o.size, b.list.triangles.size(), b.list.passes.size(), a->o.frames);
          for (const char* k : {"fused_s", "plain_s", "bc1_fused_s", "bc1_first_frame_s", "ratio_bc1", "llvmpipe_s", "softpipe_s",
                              "ratio_llvmpipe", "ratio_softpipe"})
            if (out.contains(k)) std::printf("  %-15s %.4f\n", k, out[k].get<double>());
          std::printf("  fused == plain: %s\n", b.fused_equals_plain ? "yes" : "NO");
        }
        return b.fused_equals_plain ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
      };
    }};

}  // namespace
