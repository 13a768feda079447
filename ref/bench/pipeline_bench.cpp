#include "ref/bench/pipeline_bench.h"

#include "raster/execute.h"
#include "raster/fused_executor.h"
#include "raster/profile.h"
#include "ref/bench/timing.h"
#include "ref/bundle/bundle.h"
#include "ref/render/render.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/visibility.h"
#include "ref/scene/case.h"
#include "ref/scene/mesh.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>

namespace lfm::bench {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A folder under the system's temporary directory, removed with everything in it when the
// benchmark ends (normally or by an exception).
struct ScratchFolder {
  fs::path path;
  explicit ScratchFolder(const std::string& name)
      : path(fs::temp_directory_path() / (name + std::to_string(::getpid()))) {}
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
};

// One run on a capture: resampling, then every matrix assembled (streamed, not factorized).
json resample_run(const std::string& label, const PipelineInput& in, const ResampleOptions& o) {
  StageTimes timing;
  const ResampledLightField lf = resample_input(in, o, &timing);
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::size_t> entries{0};
  for_each_matrix(lf, o.threads, [&](const LightFieldMatrix& m) {
    entries += static_cast<std::size_t>(m.row_count()) * m.column_count();
  });
  const double decomp_s = seconds_since(t0);
  const ResampleDiagnostics& d = lf.diag;
  std::size_t tri_views = 0;
  for (const auto& t : lf.textures) tri_views += t.views.size();
  return {{"mesh", label},
          {"triangles", d.triangles},
          {"vertices", d.vertices},
          {"views", d.views},
          {"triangle_views", tri_views},
          {"texels", d.texels},
          {"samples", d.samples},
          {"size_class_counts", d.size_class_counts},
          {"fallbacks", d.fallback_counts},
          {"visibility_s", timing.visibility_s},
          {"resample_s", timing.resample_s},
          {"texture_s", d.texture_seconds},
          {"view_map_s", d.view_map_seconds},
          {"decomp_s", decomp_s},
          {"matrix_entries_per_channel", entries.load()},
          {"resample_ns_per_triangle_view", tri_views ? timing.resample_s * 1e9 / tri_views : 0.0},
          {"resample_ns_per_sample", d.samples ? timing.resample_s * 1e9 / d.samples : 0.0},
          {"peak_mb", peak_rss_mb()}};
}

}  // namespace

json run_capture_bench(const CaptureBenchOptions& o) {
  const Case c = read_case(o.case_file);
  ScratchFolder scratch("lfm_bench_capture_");
  const fs::path dir = o.out.empty() ? scratch.path : fs::path(o.out);
  StageTimes times;
  const PipelineInput in = capture_case(c, dir, o.threads, o.progress, &times);
  const auto t0 = std::chrono::steady_clock::now();
  VisibilityOptions opt;
  opt.threads = o.threads;
  opt.progress = o.progress;
  const Visibility vis = CalcVisibility(in.mesh, in.frames, in.calibration, opt);
  const double vis_s = seconds_since(t0);
  const VisibilityStats s = visibility_stats(vis);
  return {{"case", c.name},
          {"views", static_cast<int>(in.calibration.views.size())},
          {"triangles", vis.triangles},
          {"width", c.rig.width},
          {"height", c.rig.height},
          {"threads", o.threads},
          {"capture_s", times.capture_s},
          {"visibility_s", vis_s},
          {"peak_mb", peak_rss_mb()},
          {"mean_views_per_triangle", s.mean_per_triangle},
          {"mean_triangles_per_view", s.mean_per_view}};
}

json run_resample_bench(const ResampleBenchOptions& a) {
  const Case c = read_case(a.case_file);
  ResampleOptions o;
  o.threads = a.threads;
  o.progress = a.progress;
  if (!a.sizes.empty()) o.sizes = a.sizes;
  if (a.view_resolution != 0) o.view_resolution = a.view_resolution;
  o.view_interpolation = a.view_interpolation;
  check_size_classes(o.sizes);
  check_view_resolution_option(o.view_resolution);
  ScratchFolder tmp("lfm_bench_resample_");
  json runs = json::array();
  runs.push_back(resample_run("original", capture_case(c, tmp.path / "base", a.threads, o.progress, nullptr, true), o));
  if (a.subdivided) {
    Case sub = c;
    const Mesh fine = subdivide_midpoint(ParseSDF(c.mesh_path));
    fs::create_directories(tmp.path);
    sub.mesh_path = (tmp.path / "subdivided.obj").string();
    write_obj(fine, sub.mesh_path);
    runs.push_back(resample_run("subdivided", capture_case(sub, tmp.path / "fine", a.threads, o.progress, nullptr, true), o));
  }
  return {{"bench", "resample"}, {"case", c.name}, {"threads", a.threads},
          {"view_resolution", o.view_resolution == kViewResolutionAuto ? json("auto") : json(o.view_resolution)},
          {"view_interpolation", std::string(to_string(o.view_interpolation))}, {"sizes", o.sizes},
          {"resample_s", runs[0]["resample_s"]}, {"peak_mb", runs[0]["peak_mb"]},
          {"runs", runs}};
}

json run_process_bench(const std::string& case_file, const ProcessOptions& options) {
  ScratchFolder tmp("lfm-bench-process-");
  const ProcessResult r = process(case_file, tmp.path / "capture", tmp.path / "bundle", options);
  json j = {{"bench", "process"}, {"case", case_file}, {"threads", options.resample.threads},
            {"bundle", bundle_summary_json(r.bundle)}, {"peak_mb", peak_rss_mb()}};
  j.update(stage_times_json(r.times));
  return j;
}

RenderBench run_render_bench(const RenderBenchOptions& a) {
  Bundle b;
  if (a.bundle.empty()) {
    ScratchFolder tmp("lfm-bench-render-");
    ProcessOptions o;
    o.factor.rank = a.rank;
    o.float_atlases = false;
    o.resample.threads = a.process_threads;
    const PipelineInput in = read_input(a.case_file, tmp.path / "capture", o.resample.threads, o.resample.progress);
    ResampledLightField lf = resample_input(in, o.resample);
    b = bundle_light_field(lf, in, o, nullptr, nullptr, true);
  } else {
    b = read_bundle(a.bundle);
  }
  const CameraView cam = resize_camera(bundle_camera(b, a.camera), a.width, a.height);
  RenderBench rb;
  rb.list = build_draw_list(b, cam);
  const raster::Profile profile = raster::parse_profile(a.profile);
  std::vector<double> ours;
  raster::Framebuffer fb;
  for (int i = 0; i < a.frames; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    raster::execute(rb.list, profile, fb, {raster::Executor::fused, a.threads});  // one framebuffer, as GL's
    ours.push_back(seconds_since(t0));
  }
  std::size_t covered = 0;
  for (auto v : fb.writes) covered += v > 0;
  rb.ours_s = median(ours);
  rb.result = {{"bench", "render"}, {"width", a.width}, {"height", a.height}, {"profile", profile.name},
               {"fused_kernel", raster::fused_kernel_name(profile)},
               {"triangles", rb.list.triangles.size()}, {"passes", rb.list.passes.size()},
               {"covered_pixels", covered}, {"frames", a.frames}, {"ours_s", rb.ours_s}};
  return rb;
}

}  // namespace lfm::bench
