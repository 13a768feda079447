// `lfm sweep --recommend DB`: the cheapest setting of a sweep whose interior PSNR reaches DB,
// or the knee of the bytes front when none does (sweep.h "the recommendation").
#include "ref/resampling/view_resampling.h"
#include "ref/studies/sweep.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

namespace lfm {

namespace {

// The setting in words, each part of its key named: what a user types back into lfm process.
std::string setting_words(const SweepRow& r) {
  const SweepSetting& s = r.setting;
  char buf[160];
  std::string w = "method " + s.method + ", ";
  if (s.target == "fixed") {
    w += "rank " + std::to_string(s.rank);
  } else {
    std::snprintf(buf, sizeof buf, "adaptive rank (%s %.6g, at most %d terms, mean %.2f)",
                  s.target == "psnr" ? "light-field PSNR at least" : "relative error at most",
                  s.target_value, s.rank, r.mean_rank);
    w += buf;
  }
  w += ", view maps " + view_resolution_label(s.view_resolution) + ", " +
       std::string(to_string(s.view_interpolation)) + " view interpolation, size classes ";
  for (std::size_t i = 0; i < s.sizes.size(); ++i) w += (i ? "," : "") + std::to_string(s.sizes[i]);
  return w;
}

// The lfm process options of a setting (the defaults left out would give the same, but the
// line is meant to be copied: every part is spelled out).
std::string process_options(const SweepSetting& s) {
  char buf[64];
  std::string o = "--method " + s.method;
  if (s.target == "fixed") {
    o += " --rank " + std::to_string(s.rank);
  } else {
    std::snprintf(buf, sizeof buf, " --%s %.9g --max-rank %d", s.target == "psnr" ? "target-psnr" : "target-error",
                  s.target_value, s.rank);
    o += buf;
  }
  o += " --view-res " + view_resolution_name(s.view_resolution) + " --view-interp " +
       std::string(to_string(s.view_interpolation)) + " --sizes ";
  for (std::size_t i = 0; i < s.sizes.size(); ++i) o += (i ? "," : "") + std::to_string(s.sizes[i]);
  return o;
}

}  // namespace

SweepRecommendation recommend_setting(const std::vector<SweepRow>& rows, double interior_psnr_db) {
  SweepRecommendation rec;
  rec.interior_psnr_db = interior_psnr_db;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SweepRow& r = rows[i];
    if (rec.best < 0 || r.psnr_interior > rows[rec.best].psnr_interior) rec.best = static_cast<long>(i);
    if (!(r.psnr_interior >= interior_psnr_db)) continue;
    ++rec.reaching;
    // The front's order (pareto_front): bytes ascending, then interior PSNR descending, then
    // row order, so the choice is the first front point that reaches the target.
    if (rec.row < 0 || r.bundle_bytes < rows[rec.row].bundle_bytes ||
        (r.bundle_bytes == rows[rec.row].bundle_bytes && r.psnr_interior > rows[rec.row].psnr_interior))
      rec.row = static_cast<long>(i);
  }
  rec.reached = rec.row >= 0;
  if (!rec.reached) {
    const ParetoFront f = pareto_front(rows, SweepCost::bytes);
    if (f.knee >= 0) rec.row = static_cast<long>(f.rows[f.knee]);
  }
  return rec;
}

std::string recommendation_text(const std::vector<SweepRow>& rows, const SweepRecommendation& rec) {
  char buf[512];
  std::string s;
  if (rec.row < 0) {
    std::snprintf(buf, sizeof buf, "Recommendation for interior PSNR >= %.2f dB: none (the sweep has no rows)\n",
                  rec.interior_psnr_db);
    return buf;
  }
  const SweepRow& r = rows[rec.row];
  if (rec.reached) {
    std::snprintf(buf, sizeof buf,
                  "Recommended for interior PSNR >= %.2f dB: %s, the fewest bundle bytes of the %d "
                  "of %zu settings that reach it:\n",
                  rec.interior_psnr_db, r.setting.label().c_str(), rec.reaching, rows.size());
  } else {
    const SweepRow& b = rows[rec.best];
    std::snprintf(buf, sizeof buf,
                  "No setting reaches interior PSNR %.2f dB (the best, %s, reaches %.2f dB); the knee "
                  "of the bytes front instead: %s\n",
                  rec.interior_psnr_db, b.setting.label().c_str(), b.psnr_interior, r.setting.label().c_str());
  }
  s += buf;
  s += "  " + setting_words(r) + "\n";
  std::snprintf(buf, sizeof buf,
                "  %lld bundle bytes, %d term passes; PSNR interior %.2f dB, all %.2f, band %.2f, "
                "highlights %.2f, photographs %.2f\n",
                r.bundle_bytes, r.term_passes, r.psnr_interior, r.psnr_all, r.psnr_band, r.psnr_highlights,
                r.psnr_captured);
  s += buf;
  s += "  lfm process options: " + process_options(r.setting) + "\n";
  return s;
}

nlohmann::json recommendation_json(const std::vector<SweepRow>& rows, const SweepRecommendation& rec) {
  using nlohmann::json;
  json j;
  j["interior_psnr_at_least"] = rec.interior_psnr_db;
  j["reached"] = rec.reached;
  j["choice"] = rec.row < 0 ? json(nullptr)
                : rec.reached ? json("cheapest reaching the target")
                              : json("knee of the bytes front");
  j["reaching"] = rec.reaching;
  j["best_interior_psnr"] = rec.best < 0 ? json(nullptr) : json(rows[rec.best].psnr_interior);
  j["setting"] = rec.row < 0 ? json(nullptr) : sweep_row_json(rows[rec.row]);
  if (rec.row >= 0) j["process_options"] = process_options(rows[rec.row].setting);
  return j;
}

}  // namespace lfm
