#include "ref/studies/adapt.h"

#include "ref/base/progress.h"
#include "ref/factorization/adaptive_rank.h"
#include "ref/render/frame_stats.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/studies/eval_targets.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// 10 log10(1 / mse) of the factors against the light field: every owner's matrix entries.
double light_field_psnr(const LightFieldFactors& f) {
  double err2 = 0, entries = 0;
  for (const OwnerFactors& of : f.owners)
    for (int c = 0; c < kLightFieldChannels; ++c) {
      err2 += of.error[c] * of.error[c];
      entries += static_cast<double>(of.surface[c].rows()) * static_cast<double>(of.view[c].rows());
    }
  // Values in [0, 1] (the light field's unit); an exact fit reports eval's infinite-PSNR cap.
  return err2 > 0 && entries > 0 ? 10 * std::log10(entries / err2) : kInfinitePsnr;
}

struct Context {
  const PipelineInput& in;
  ResampledLightField& lf;
  std::vector<EvalTarget>& held;
  const AdaptOptions& options;
  bool masks_made = false;
};

AdaptBundle make_bundle(Context& cx, const ProcessOptions& po, const fs::path& dir, const std::string& setting) {
  AdaptBundle a;
  a.setting = setting;
  a.target_psnr = po.rank_target.active() ? po.rank_target.value : 0;
  StageTimes t;
  LightFieldFactors factors;
  const Bundle b = bundle_light_field(cx.lf, cx.in, po, &t, &factors);
  a.factor_s = t.factor_s;
  a.light_field_psnr = light_field_psnr(factors);
  a.rank_histogram.assign(static_cast<std::size_t>(factors.rank) + 1, 0);
  for (const OwnerFactors& of : factors.owners) {
    ++a.rank_histogram[static_cast<std::size_t>(of.rank)];
    a.mean_rank += of.rank;
  }
  if (!factors.owners.empty()) a.mean_rank /= static_cast<double>(factors.owners.size());
  write_bundle(b, dir, false, cx.options.threads);
  const BundleBytes bytes = bundle_bytes(dir);
  a.bytes = bytes.total;
  a.surface_bytes = bytes.surface;
  a.view_bytes = bytes.view;
  a.manifest_bytes = bytes.manifest;
  a.term_passes = term_pass_count(b);
  a.pass_triangles = term_pass_triangles(b);
  if (!cx.masks_made) {
    make_masks(cx.held, b, cx.options.threads);
    cx.masks_made = true;
  }
  const raster::Profile profile = raster::profile_exact();
  PooledScores like{};
  double fragments = 0;
  for (const EvalTarget& tr : cx.held) {
    pool(like, score_regions(tr.like, render_frame(b, tr.view, profile, RenderFault::none, cx.options.threads),
                             tr.masks_like));
    fragments += static_cast<double>(frame_stats(build_draw_list(b, tr.view), tr.ours).fragments);
  }
  a.fragments_per_frame = fragments / static_cast<double>(cx.held.size());
  const RegionPsnr p = region_psnr(like);
  a.all_db = p[Region::all];
  a.interior_db = p[Region::interior];
  a.band_db = p[Region::band];
  a.highlights_db = p[Region::highlights];
  return a;
}

nlohmann::json bundle_json(const AdaptBundle& a) {
  return {{"setting", a.setting},         {"target_psnr", a.target_psnr},
          {"light_field_psnr", a.light_field_psnr}, {"mean_rank", a.mean_rank},
          {"rank_histogram", a.rank_histogram},     {"bytes", a.bytes},
          {"surface_bytes", a.surface_bytes},       {"view_bytes", a.view_bytes},
          {"manifest_bytes", a.manifest_bytes},     {"term_passes", a.term_passes},
          {"pass_triangles", a.pass_triangles},     {"fragments_per_frame", a.fragments_per_frame},
          {"psnr_all", a.all_db},                   {"psnr_interior", a.interior_db},
          {"psnr_band", a.band_db},                 {"psnr_highlights", a.highlights_db},
          {"factor_s", a.factor_s}};
}

}  // namespace

AdaptResult run_adapt(const std::string& case_file, const AdaptOptions& o, const fs::path& out) {
  if (o.rank < 1 || o.rank > 16) throw std::invalid_argument("--rank must be 1..16");
  const int max_rank = o.max_rank == 0 ? std::min(16, 2 * o.rank) : o.max_rank;
  if (max_rank < 1 || max_rank > 16) throw std::invalid_argument("--max-rank must be 1..16");
  if (!(o.tolerance_db > 0)) throw std::invalid_argument("--tolerance must be above 0 dB");
  const Case c = read_case(case_file);
  if (c.render_cameras.empty())
    throw std::invalid_argument(case_file + ": the case has no render_cameras to score at");
  // Both bundles are replaced whole: refused before any work when either holds files that are
  // not a bundle's (the output rule, raster/atomic_file.h).
  check_bundle_folder(out / "fixed");
  check_bundle_folder(out / "adaptive");
  AdaptResult r;
  r.case_name = c.name;
  PipelineInput in = capture_case(c, out / "capture", o.threads, o.progress);
  ProcessOptions po;
  po.resample.threads = o.threads;
  po.resample.progress = o.progress;
  if (o.view_resolution != 0) po.resample.view_resolution = o.view_resolution;
  po.resample.view_interpolation = o.view_interpolation;
  if (!o.sizes.empty()) po.resample.sizes = o.sizes;
  po.factor.method = factor::parse_method(o.method);
  po.float_atlases = false;
  ResampledLightField lf = resample_input(in, po.resample);
  const Scene scene = make_scene(c);
  std::vector<EvalTarget> held = held_out_targets(c, scene, in.mesh);
  for (const EvalTarget& t : held) r.cameras.push_back(t.name);
  Context cx{in, lf, held, o};

  po.factor.rank = o.rank;
  r.fixed = make_bundle(cx, po, out / "fixed", o.method + " K=" + std::to_string(o.rank));
  const double goal = r.fixed.interior_db;

  // Bisection for the lowest target whose bundle reaches the fixed bundle's interior PSNR
  // less the tolerance (the interior PSNR rises with the target; a lower target stores less).
  double lo = r.fixed.light_field_psnr - kAdaptBracketBelowDb, hi = r.fixed.light_field_psnr + kAdaptBracketAboveDb;
  po.factor.rank = max_rank;
  Progress bar("adapt", kAdaptMaxSteps, "bundles", o.progress);
  int best = -1;
  for (int step = 0; step < kAdaptMaxSteps; ++step) {
    const double target = 0.5 * (lo + hi);
    po.rank_target = rank_target_psnr(target);
    std::ostringstream name;
    name.precision(4);
    name << o.method << " psnr=" << target << " K<=" << max_rank;
    const fs::path dir = out / ("adaptive.try" + std::to_string(step));
    r.steps.push_back(make_bundle(cx, po, dir, name.str()));
    bar.add();
    if (r.steps.back().interior_db >= goal - o.tolerance_db) {
      if (best >= 0) fs::remove_all(out / ("adaptive.try" + std::to_string(best)));
      best = step;
      hi = target;
    } else {
      fs::remove_all(dir);
      lo = target;
    }
  }
  std::error_code ec;
  fs::remove_all(out / "adaptive", ec);
  if (best >= 0) {
    r.adaptive = r.steps[static_cast<std::size_t>(best)];
    r.matched = std::abs(r.adaptive.interior_db - goal) <= o.tolerance_db;
    fs::rename(out / ("adaptive.try" + std::to_string(best)), out / "adaptive");
  } else {
    // No target in the bracket reached it (the cap max_rank is too low): the nearest is
    // reported, unmatched, and no adaptive bundle is kept.
    for (const AdaptBundle& a : r.steps)
      if (std::abs(a.interior_db - goal) < std::abs(r.adaptive.interior_db - goal) || r.adaptive.setting.empty())
        r.adaptive = a;
  }
  return r;
}

nlohmann::json adapt_json(const AdaptResult& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const AdaptBundle& a : r.steps) steps.push_back(bundle_json(a));
  return {{"case", r.case_name},   {"cameras", r.cameras}, {"fixed", bundle_json(r.fixed)},
          {"adaptive", bundle_json(r.adaptive)}, {"matched", r.matched}, {"steps", steps}};
}

std::string adapt_text(const AdaptResult& r) {
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-26s %10s %12s %7s %12s %10s %9s %9s %9s\n", "bundle", "bytes",
                "fragments", "passes", "pass tris", "mean rank", "interior", "all", "highl");
  s << line;
  for (const AdaptBundle* a : {&r.fixed, &r.adaptive}) {
    std::snprintf(line, sizeof line, "%-26s %10lld %12.0f %7d %12lld %10.3f %9.2f %9.2f %9.2f\n",
                  a->setting.c_str(), a->bytes, a->fragments_per_frame, a->term_passes, a->pass_triangles,
                  a->mean_rank, a->interior_db, a->all_db, a->highlights_db);
    s << line;
  }
  auto change = [](double fixed, double adaptive) {
    const double pct = fixed > 0 ? 100.0 * (adaptive / fixed - 1) : 0.0;
    char b[64];
    std::snprintf(b, sizeof b, "%.1f%% %s", std::abs(pct), pct <= 0 ? "fewer" : "more");
    return std::string(b);
  };
  std::snprintf(line, sizeof line, "%s: interior %+.2f dB; bytes %s, fragments per frame %s (%d bundles tried)\n",
                r.matched ? "matched" : "NOT matched within the tolerance", r.adaptive.interior_db - r.fixed.interior_db,
                change(static_cast<double>(r.fixed.bytes), static_cast<double>(r.adaptive.bytes)).c_str(),
                change(r.fixed.fragments_per_frame, r.adaptive.fragments_per_frame).c_str(),
                static_cast<int>(r.steps.size()));
  s << line;
  return s.str();
}

}  // namespace lfm
