// lfm eval's outputs: the JSON report, the budget and the charts (eval.h).
#include "ref/studies/eval.h"

#include "raster/profile.h"

#include <nlohmann/json.hpp>

#include <algorithm>

namespace lfm {

namespace {

nlohmann::json region_json(const RegionPsnr& p) {
  nlohmann::json j, px;
  for (int r = 0; r < kRegionCount; ++r) {
    const std::string name(to_string(static_cast<Region>(r)));
    j[name] = p.db[r];
    px[name] = p.pixels[r];
  }
  j["pixels"] = px;
  return j;
}

}  // namespace

nlohmann::json eval_report_json(const EvalReport& r, const EvalOptions& options) {
  using nlohmann::json;
  json runs = json::array();
  for (const auto& run : r.runs) {
    json cams = json::array();
    for (const auto& c : run.cameras) {
      json jc = {{"camera", c.camera},   {"psnr_db", c.psnr_db},         {"like_db", c.like_db},
                 {"interior_db", c.interior_db}, {"counted_pixels", c.counted_pixels}};
      if (options.with_float) jc["psnr_float_db"] = c.psnr_float_db;
      cams.push_back(jc);
    }
    json jr = {{"method", run.method},
               {"unseen_db", run.unseen_db},
               {"rank", run.rank},
               {"partition", run.partition},
               {"psnr_db", run.psnr_db},
               {"factor_rel_error", run.factor_rel_error},
               {"term_passes", run.term_passes},
               {"factor_s", run.factor_s},
               {"truth", region_json(run.truth)},
               {"like", region_json(run.like)},
               {"captured", region_json(run.captured)},
               {"cameras", cams}};
    if (options.with_float) {
      jr["psnr_float_db"] = run.psnr_float_db;
      jr["float_like"] = region_json(run.float_like);
      jr["float_truth"] = region_json(run.float_truth);
      jr["atlas8_like"] = region_json(run.atlas8_like);
      if (run.partition == r.partition) {
        json budget = json::array();
        for (const BudgetRow& row : eval_budget(r, run, options.profile)) {
          json cost;
          for (int k = 0; k < kRegionCount; ++k)
            cost[std::string(to_string(static_cast<Region>(k)))] = row.cost_db[k];
          budget.push_back({{"stage", row.stage}, {"detail", row.detail},
                            {"psnr", region_json(row.psnr)}, {"cost_db", cost}});
        }
        jr["budget"] = budget;
      }
    }
    runs.push_back(jr);
  }
  json seams = json::array();
  for (const auto& s : r.seams)
    seams.push_back({{"partition", s.partition}, {"method", s.method}, {"rank", s.rank},
                     {"seam_rmse", s.seam_rmse}, {"interior_rmse", s.interior_rmse},
                     {"seam_pairs", s.seam_pairs}, {"interior_pairs", s.interior_pairs},
                     {"psnr_db", s.psnr_db}});
  return {{"case", r.case_name},
          {"cameras", r.cameras},
          {"captured_cameras", r.captured_cameras},
          {"profile", options.profile},
          {"view_resolution", r.view_resolution == kViewResolutionAuto ? json("auto") : json(r.view_resolution)},
          {"view_interpolation", std::string(to_string(r.view_interpolation))},
          {"partition", r.partition},
          {"sizes", r.sizes},
          {"photo_size", {r.photo_width, r.photo_height}},
          {"capture_s", r.capture_s},
          {"resample_s", r.resample_s},
          {"texels", r.texels},
          {"triangles_unseen", r.triangles_unseen},
          {"vertices", r.vertices},
          {"ring_split", {{"share", r.ring_share},
                          {"rings_poor", r.ring_split.rings_poor},
                          {"vertices_split", r.ring_split.vertices_split},
                          {"vertices_added", r.ring_split.vertices_added}}},
          {"unseen", {{"pixels", r.unseen_pixels}, {"ceiling_db", r.ceiling_unseen_db}}},
          {"photographs", region_json(r.photographs)},
          {"ceiling", region_json(r.ceiling)},
          {"ceiling_truth", region_json(r.ceiling_truth)},
          {"runs", runs},
          {"seams", seams}};
}

std::vector<BudgetRow> eval_budget(const EvalReport& r, const EvalRun& run, const std::string& profile) {
  std::vector<BudgetRow> rows = {
      {"photographs", "8-bit, 4 samples per pixel, at the held-out cameras", r.photographs, {}},
      {"resampling", "the resampled light field, no factorization (N = " +
                         view_resolution_name(r.view_resolution) + ")", r.ceiling, {}},
      {"factorization", run.method + " K = " + std::to_string(run.rank) + ", ideal float",
       run.float_like, {}},
      {"8-bit atlases", "the atlases' bytes, float evaluation", run.atlas8_like, {}},
      {"rasterization", profile + " profile: " + framebuffer_name(raster::parse_profile(profile)) +
                            ", " + std::to_string(run.term_passes) + " term passes", run.like, {}}};
  for (std::size_t i = 1; i < rows.size(); ++i)
    for (int k = 0; k < kRegionCount; ++k) rows[i].cost_db[k] = rows[i - 1].psnr.db[k] - rows[i].psnr.db[k];
  return rows;
}

const BudgetRow& costliest_stage(const std::vector<BudgetRow>& budget) {
  std::size_t best = 1;
  const int in = static_cast<int>(Region::interior);
  for (std::size_t i = 2; i < budget.size(); ++i)
    if (budget[i].cost_db[in] > budget[best].cost_db[in]) best = i;  // ties: the earlier stage
  return budget[best];
}

Chart budget_chart(const EvalReport& r, const std::vector<std::vector<BudgetRow>>& budgets,
                   const std::vector<std::string>& names) {
  Chart c;
  c.title = "lfm eval --budget " + r.case_name + ": PSNR after each stage (like-for-like truth, " +
            std::to_string(r.cameras.size()) + " held-out cameras)";
  for (int k = 0; k < kRegionCount; ++k) {
    const std::string region(to_string(static_cast<Region>(k)));
    ChartPanel p{region + " pixels", "stage (0 photographs, 1 resampling, 2 factorization, 3 8-bit atlases, 4 rasterization)",
                 "PSNR (dB)", false, false, {}};
    for (std::size_t b = 0; b < budgets.size(); ++b)
      for (std::size_t i = 0; i < budgets[b].size(); ++i)
        series_named(p, names[b]).points.push_back(
            {static_cast<double>(i), std::min(budgets[b][i].psnr.db[k], 99.0),
             b == 0 ? budgets[b][i].stage : ""});
    c.panels.push_back(p);
  }
  c.panel_width = 480;
  return c;
}

Chart eval_chart(const EvalReport& r, const std::string& profile) {
  Chart c;
  c.title = "lfm eval " + r.case_name + ": PSNR at " + std::to_string(r.cameras.size()) +
            " held-out cameras (" + profile + " profile)";
  ChartPanel time{"accuracy against factorization time", "factorization time (s, log)",
                  "PSNR (dB)", true, false, {}};
  ChartPanel passes{"accuracy against rendering cost", "term passes per frame", "PSNR (dB)",
                    false, false, {}};
  for (const auto& run : r.runs) {
    if (run.partition != r.partition) continue;
    const std::string label = "K=" + std::to_string(run.rank);
    series_named(time, run.method).points.push_back({std::max(run.factor_s, 1e-6), run.psnr_db, label});
    series_named(passes, run.method)
        .points.push_back({static_cast<double>(run.term_passes), run.psnr_db, label});
  }
  c.panels = {time, passes};
  return c;
}

}  // namespace lfm
