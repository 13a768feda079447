// lfm export-draws / bench render: a bundle's frame as a draw-list file, and its timing
// against llvmpipe on the same draw list (ref/bench/pipeline_bench.h, ref/gl/gl_bench.h).
#include "raster/draw_list_io.h"
#include "raster/profile.h"
#include "ref/base/json_text.h"
#include "ref/bench/pipeline_bench.h"
#include "ref/bundle/bundle.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/render/render.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_bench.h"
#endif

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace {

using nlohmann::json;

struct ExportArgs {
  std::string bundle, out, fault = "none";
  lfm::cli::CameraArgs cam;
};

const lfm::cli::Command export_cmd{
    "", "export-draws",
    "write the exact draw list of one frame of a bundle (per-pass vertex attributes included; "
    "a large file, see --help)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ExportArgs>();
      app.add_option("BUNDLE", a->bundle, "bundle folder")->required();
      lfm::cli::add_camera_options(app, a->cam);
      app.add_option("--fault", a->fault, "a deliberate fault (see lfm render --fault)")->capture_default_str();
      app.add_option("--out", a->out, "draw-list file (.drawlist)")->required();
      // The size follows from the format (raster/draw_list_io.h "Size of a file"). Measured on
      // a bunny bundle (svd K=3, 31 passes) at --look-at 0,5,30,0,5,0: 148,575,313 bytes, of
      // which 142,666,599 are the 12 atlases' texels and 5,835,056 the passes.
      app.footer("The file is large: it holds every atlas of the bundle uncompressed (width x "
                 "height x 3 bytes each, where the bundle's PNGs are compressed), 16 bytes per "
                 "vertex, 12 per triangle, and per pass 52 bytes for each triangle it draws with "
                 "two textures (28 with one): a 4-byte index and 24 bytes of texture coordinates "
                 "per texture unit. One frame of the bunny (svd K=3) is about 150 MB, 96% of it "
                 "texels. The bytes written are printed on stderr.");
      return [a] {
        lfm::cli::check_camera_args(a->cam);
        const lfm::RenderFault fault = lfm::cli::option_value("--fault", [&] { return lfm::parse_fault(a->fault); });
        const lfm::Bundle b = lfm::read_bundle(a->bundle);
        const lfm::CameraView cam = lfm::cli::camera_of(b, a->cam);
        const lfm::raster::DrawList list = lfm::build_draw_list(b, cam, fault);
        lfm::raster::write_draw_list(list, a->out);
        std::printf("wrote %s: %dx%d, %zu triangles, %zu passes, %zu textures\n", a->out.c_str(),
                    list.width, list.height, list.triangles.size(), list.passes.size(),
                    list.textures.size());
        // On stderr, so that stdout stays the one summary line scripts already read.
        const std::uintmax_t bytes = std::filesystem::file_size(a->out);
        std::fprintf(stderr, "lfm export-draws: %s is %ju bytes (%.1f MB)\n", a->out.c_str(), bytes,
                     static_cast<double>(bytes) / 1e6);
        return lfm::cli::kExitOk;
      };
    }};

struct BenchArgs {
  lfm::bench::RenderBenchOptions o;
  std::string size = "1024x1024";
  bool no_gl = false, json = false;
};

const lfm::cli::Command bench_render_cmd{
    "bench", "render",
    "time one bundle frame through raster/ and through llvmpipe (same draw list, one run)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<BenchArgs>();
      a->o.case_file = "cases/bunny.json";
      app.add_option("--bundle", a->o.bundle, "bundle folder (default: process --case with svd, --rank)");
      app.add_option("--case", a->o.case_file, "case processed when no --bundle is given")->capture_default_str();
      app.add_option("--rank", a->o.rank, "K when processing the case")->check(CLI::Range(1, 16))->capture_default_str();
      app.add_option("--camera", a->o.camera, "bundle camera")->capture_default_str();
      app.add_option("--size", a->size, "frame size WxH")->capture_default_str();
      app.add_option("--profile", a->o.profile, "raster/ profile")->capture_default_str();
      app.add_option("--frames", a->o.frames, "timed frames (median)")->check(CLI::Range(1, 1000))->capture_default_str();
      app.add_option("--threads", a->o.threads, "raster/ threads (0: all)")->check(lfm::cli::kRasterThreadsCheck);
      app.add_flag("--no-gl", a->no_gl, "skip llvmpipe");
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        std::tie(a->o.width, a->o.height) = lfm::cli::parse_size(a->size);
        lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a->o.profile); });
        a->o.process_threads = lfm::cli::default_threads();
        lfm::bench::RenderBench rb = lfm::bench::run_render_bench(a->o);
#ifdef LFM_WITH_GL
        if (!a->no_gl) lfm::gl::add_gl_timings(rb.result, rb.list, a->o.frames, {"llvmpipe"}, rb.ours_s);
#endif
        std::cout << (a->json ? lfm::json_text(rb.result) : lfm::json_text(rb.result, 2)) << "\n";
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
