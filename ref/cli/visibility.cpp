// lfm visibility: the visibility stage on its own (ref/resampling/visibility.h), the views
// each vertex map would hold (--rings, ref/resampling/unseen_surface.h ring_view_counts) and
// what rule 5 admits with and without its edge limit (--footprint-trace, footprint_admitted).
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/unseen_surface.h"
#include "ref/resampling/visibility.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>

namespace {

void print_stats(const lfm::Visibility& vis) {
  const lfm::VisibilityStats s = lfm::visibility_stats(vis);
  std::printf("%d views, %d triangles\n", vis.views, vis.triangles);
  std::printf("triangles per view: min %d, mean %.1f, max %d\n", s.min_per_view, s.mean_per_view,
              s.max_per_view);
  std::printf("views per triangle: min %d, mean %.1f, max %d; %d triangles seen by no view\n",
              s.min_per_triangle, s.mean_per_triangle, s.max_per_triangle, s.triangles_unseen);
  std::printf("histogram of views per triangle:\n");
  for (std::size_t i = 0; i < s.histogram_counts.size(); ++i)
    std::printf("  %4d..%-4d views: %d triangles\n", s.histogram_edges[i],
                s.histogram_edges[i + 1] - 1, s.histogram_counts[i]);
  const std::vector<int> pv = vis.triangles_per_view();
  std::printf("triangles per view:");
  for (int v = 0; v < vis.views; ++v) std::printf("%s%d", v % 20 ? " " : "\n  ", pv[v]);
  std::printf("\n");
}

// Bins of views per map: 0, 1, ..., kRingHistogramTop - 1, and kRingHistogramTop or more.
constexpr int kRingHistogramTop = 7;

// --rings as JSON: {"vertices", "maps" (vertices with a seen ring triangle), "no_seen_ring",
// "map": {"mean", "at_most_one", "histogram"}, "all_but_one": {"mean", "at_most_one",
// "missing_fraction"}}; means over "maps", missing_fraction of the all-but-one rule's
// (view, ring triangle) entries.
nlohmann::json rings_json(const lfm::RingViewCounts& r) {
  long long maps = 0, sum_map = 0, sum_abo = 0, one_map = 0, one_abo = 0, missing = 0, entries = 0;
  std::vector<long long> hist(kRingHistogramTop + 1, 0);
  for (std::size_t v = 0; v < r.map.size(); ++v) {
    if (r.map[v] < 0) continue;
    ++maps;
    sum_map += r.map[v];
    sum_abo += r.all_but_one[v];
    one_map += r.map[v] <= 1;
    one_abo += r.all_but_one[v] <= 1;
    ++hist[std::min(r.map[v], kRingHistogramTop)];
    missing += r.missing[v];
    entries += static_cast<long long>(r.all_but_one[v]) * r.seen_ring[v];
  }
  const auto mean = [&](long long s) { return maps > 0 ? static_cast<double>(s) / maps : 0.0; };
  nlohmann::json j;
  j["vertices"] = r.map.size();
  j["maps"] = maps;
  j["no_seen_ring"] = static_cast<long long>(r.map.size()) - maps;
  j["map"] = {{"mean", mean(sum_map)}, {"at_most_one", one_map}, {"histogram", hist}};
  j["all_but_one"] = {{"mean", mean(sum_abo)},
                      {"at_most_one", one_abo},
                      {"missing_fraction", entries > 0 ? static_cast<double>(missing) / entries : 0.0}};
  return j;
}

void print_rings(const nlohmann::json& j) {
  std::printf("vertex maps: %lld of %lld vertices have a seen ring triangle (%lld have none)\n",
              j["maps"].get<long long>(), j["vertices"].get<long long>(), j["no_seen_ring"].get<long long>());
  std::printf("views per map, the views that see every seen ring triangle: mean %.2f, %lld maps with at most one\n",
              j["map"]["mean"].get<double>(), j["map"]["at_most_one"].get<long long>());
  std::printf("  histogram 0..%d+ views:", kRingHistogramTop);
  for (const auto& h : j["map"]["histogram"]) std::printf(" %lld", h.get<long long>());
  std::printf("\nviews that see all but one: mean %.2f, %lld maps with at most one, %.1f%% of the entries missing\n",
              j["all_but_one"]["mean"].get<double>(), j["all_but_one"]["at_most_one"].get<long long>(),
              100 * j["all_but_one"]["missing_fraction"].get<double>());
}

// --footprint-trace as JSON: {"with_limit": {"max_edge_pixels", "pairs", "angle_histogram"
// (kFootprintTraceBins counts, bin b from 10 b to 10 (b + 1) degrees), "median_longest_edge"},
// "without_limit": the same with "max_edge_pixels" null}.
nlohmann::json admitted_json(const lfm::FootprintAdmitted& a, double max_edge) {
  nlohmann::json j;
  j["max_edge_pixels"] = std::isfinite(max_edge) ? nlohmann::json(max_edge) : nlohmann::json();
  j["pairs"] = a.pairs;
  j["angle_histogram"] = a.angle_histogram;
  j["median_longest_edge"] = a.median_longest_edge;
  return j;
}

void print_trace(const nlohmann::json& j) {
  std::printf("rule 5's footprint trace: (view, triangle) pairs visible with rule 5 and not without it\n");
  std::printf("  angle between the view direction and the face normal, bins of %d degrees from 0 to 90\n",
              lfm::kFootprintTraceBinDegrees);
  for (const char* key : {"with_limit", "without_limit"}) {
    const nlohmann::json& a = j[key];
    if (a["max_edge_pixels"].is_null())
      std::printf("  no edge limit:");
    else
      std::printf("  edge limit %g pixels:", a["max_edge_pixels"].get<double>());
    std::printf(" %lld pairs, median longest projected edge %.2f pixels; by angle:", a["pairs"].get<long long>(),
                a["median_longest_edge"].get<double>());
    for (const auto& h : a["angle_histogram"]) std::printf(" %lld", h.get<long long>());
    std::printf("\n");
  }
}

struct VisOpts {
  std::string input;
  int threads = lfm::cli::default_threads();
  bool json = false, no_rays = false, footprint = true, rings = false, trace = false;
  double crease_angle = 0;
};
const lfm::cli::Command visibility_cmd{
    "", "visibility", "which views see which triangles (CalcVisibility) and summary counts",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<VisOpts>();
      app.add_option("INPUT", o->input, "capture folder (calibration.txt and one mesh; lfm process --help) or case file")
          ->required();
      app.add_option("--threads", o->threads, "worker threads")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", o->json, "print one JSON object");
      app.add_flag("--no-exact-rays", o->no_rays, "skip rule 4b (AABB-tree rays), depth buffer only");
      app.add_flag("--footprint-visibility,!--no-footprint-visibility", o->footprint,
                   "rule 5 (the default): a small triangle that covers no depth sample is tested at its "
                   "footprint; --no-footprint-visibility: it is unseen in that view");
      app.add_flag("--rings", o->rings,
                   "also count, per vertex, the views its map would hold (the views that see every seen "
                   "triangle of its ring, and all but one)");
      app.add_flag("--footprint-trace", o->trace,
                   "also report the (view, triangle) pairs rule 5 admits (seen with it, not without it), with "
                   "its edge limit and without: by angle to the face normal, and their median longest edge "
                   "(three visibility runs)");
      app.add_option("--crease-angle", o->crease_angle,
                     "--rings on the mesh split along creases above this angle (degrees; lfm library's 60, "
                     "ref/scene/creases.h); 0: the mesh as read")
          ->check(CLI::Range(0.0, 180.0))->capture_default_str();
      return [o] {
        if (o->trace && !o->footprint)
          throw lfm::cli::UsageError(
              "--footprint-trace compares rule 5 on and off: drop --no-footprint-visibility");
        lfm::PipelineInput in = lfm::read_geometry(o->input);
        lfm::split_input_creases(in, o->crease_angle);  // the partition only
        lfm::VisibilityOptions opt;
        opt.threads = o->threads;
        opt.exact_rays = !o->no_rays;
        opt.footprint = o->footprint;
        opt.progress = lfm::stderr_is_terminal();
        const lfm::Visibility vis = lfm::CalcVisibility(in.mesh, in.frames, in.calibration, opt);
        nlohmann::json j = lfm::visibility_stats_json(vis);
        if (o->rings) j["rings"] = rings_json(lfm::ring_view_counts(in.mesh, vis));
        if (o->trace) {
          lfm::VisibilityOptions off = opt, unlimited = opt;
          off.footprint = false;
          unlimited.footprint_max_edge_pixels = std::numeric_limits<double>::infinity();
          const lfm::Visibility without = lfm::CalcVisibility(in.mesh, in.frames, in.calibration, off);
          const lfm::Visibility all = lfm::CalcVisibility(in.mesh, in.frames, in.calibration, unlimited);
          j["footprint_trace"] = {
              {"with_limit", admitted_json(lfm::footprint_admitted(in.mesh, in.frames, in.calibration, vis, without),
                                           opt.footprint_max_edge_pixels)},
              {"without_limit", admitted_json(lfm::footprint_admitted(in.mesh, in.frames, in.calibration, all, without),
                                              unlimited.footprint_max_edge_pixels)}};
        }
        if (o->json) {
          std::cout << lfm::json_text(j) << "\n";
          return lfm::cli::kExitOk;
        }
        print_stats(vis);
        if (o->rings) print_rings(j["rings"]);
        if (o->trace) print_trace(j["footprint_trace"]);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
