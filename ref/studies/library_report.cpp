// The library run's outputs (library.h): results.json, the tables, the growth fits, the charts.
#include "ref/studies/library.h"

#include "raster/atomic_file.h"
#include "ref/base/chart.h"
#include "ref/base/json_text.h"
#include "ref/base/escape.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kResultsFormat = "lfm-library 4";
// Version 3 is read as a run without the ring split (it has no ring_share), version 2 also
// without the crease split (no crease_angle_deg).
constexpr const char* kResultsFormat3 = "lfm-library 3";
constexpr const char* kResultsFormat2 = "lfm-library 2";

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string setting_name(const LibrarySetting& s) { return s.method + " K=" + std::to_string(s.rank); }
std::string setting_key(const LibrarySetting& s) { return s.method + "_k" + std::to_string(s.rank); }

// Every name from a file goes through ref/base/escape.h: csv_field for CSV, md for a table cell.
std::string md(const std::string& s) { return markdown_cell(s); }

double triangles_x_views(const LibraryMesh& m) { return double(m.triangles) * m.views; }
double texels_x_views(const LibraryMesh& m) { return double(m.texels) * m.views; }

std::vector<const LibraryMesh*> used(const LibraryResult& r) {
  std::vector<const LibraryMesh*> u;
  for (const auto& m : r.results)
    if (m.status == "ok") u.push_back(&m);
  std::stable_sort(u.begin(), u.end(), [](const LibraryMesh* a, const LibraryMesh* b) {
    return a->triangles < b->triangles;
  });
  return u;
}

// One stage's time (or size) per mesh, for the fits and the charts.
struct Measure {
  std::string name;
  std::function<double(const LibraryMesh&)> value;
};

std::vector<Measure> time_measures(const LibraryResult& r) {
  std::vector<Measure> v = {
      {"capture", [](const LibraryMesh& m) { return m.capture_s; }},
      {"visibility", [](const LibraryMesh& m) { return m.visibility_s; }},
      {"resample", [](const LibraryMesh& m) { return m.resample_s; }}};
  for (std::size_t i = 0; i < r.settings.size(); ++i) {
    const std::string n = setting_name(r.settings[i]);
    v.push_back({"factor " + n, [i](const LibraryMesh& m) { return m.runs[i].factor_s; }});
    v.push_back({"tile " + n, [i](const LibraryMesh& m) { return m.runs[i].tile_s; }});
    v.push_back({"write " + n, [i](const LibraryMesh& m) { return m.runs[i].write_s; }});
  }
  v.push_back({"total", [](const LibraryMesh& m) {
                 double t = m.capture_s + m.load_s + m.visibility_s + m.resample_s;
                 for (const auto& run : m.runs) t += run.factor_s + run.tile_s + run.write_s;
                 return t;
               }});
  return v;
}

std::vector<Measure> byte_measures(const LibraryResult& r) {
  std::vector<Measure> v;
  for (std::size_t i = 0; i < r.settings.size(); ++i)
    v.push_back({"bundle bytes " + setting_name(r.settings[i]),
                 [i](const LibraryMesh& m) { return double(m.runs[i].bundle_bytes); }});
  return v;
}

// Least squares of log y on log x; r2 of that fit (1 when every point lies on the line).
void fit_loglog(const std::vector<std::pair<double, double>>& pts, int& n, double& slope, double& r2) {
  n = 0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (const auto& [x, y] : pts) {
    if (!(x > 0) || !(y > 0)) continue;
    const double lx = std::log(x), ly = std::log(y);
    ++n;
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly, syy += ly * ly;
  }
  slope = r2 = 0;
  if (n < 2) return;
  const double vx = sxx - sx * sx / n, vy = syy - sy * sy / n, cxy = sxy - sx * sy / n;
  if (!(vx > 0)) return;
  slope = cxy / vx;
  r2 = vy > 0 ? cxy * cxy / (vx * vy) : 1;
}

std::vector<GrowthFit> fits(const LibraryResult& r, const std::vector<Measure>& measures) {
  std::vector<GrowthFit> out;
  const auto u = used(r);
  for (const Measure& me : measures) {
    std::vector<std::pair<double, double>> all, large, texels;
    for (const LibraryMesh* m : u) {
      all.push_back({triangles_x_views(*m), me.value(*m)});
      if (m->triangles >= kGrowthFitMinTriangles) large.push_back(all.back());
      texels.push_back({texels_x_views(*m), me.value(*m)});
    }
    GrowthFit g;
    g.stage = me.name;
    fit_loglog(all, g.points, g.exponent, g.r2);
    fit_loglog(large, g.points_large, g.exponent_large, g.r2_large);
    int n = 0;
    fit_loglog(texels, n, g.exponent_texels, g.r2_texels);
    out.push_back(g);
  }
  return out;
}

std::string fits_table(const std::vector<GrowthFit>& f, const char* what) {
  std::ostringstream s;
  s << "| " << what << " | meshes | exponent | R² | meshes >= " << kGrowthFitMinTriangles
    << " triangles | exponent | R² | against texels x views: exponent | R² |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const GrowthFit& g : f)
    s << "| " << g.stage << " | " << g.points << " | " << fmt("%.3f", g.exponent) << " | "
      << fmt("%.3f", g.r2) << " | " << g.points_large << " | " << fmt("%.3f", g.exponent_large)
      << " | " << fmt("%.3f", g.r2_large) << " | " << fmt("%.3f", g.exponent_texels) << " | "
      << fmt("%.3f", g.r2_texels) << " |\n";
  return s.str();
}

std::string describe_run(const LibraryResult& r) {
  std::ostringstream s;
  s << r.views << " views of " << r.size << "x" << r.size << " pixels per mesh, the pipeline's view "
       "maps (a resolution per vertex, the MLS fit), "
    << (r.crease_angle_deg > 0 ? "vertices split along creases above " + fmt("%g", r.crease_angle_deg) + " degrees, "
                               : std::string())
    << "triangles smaller than the depth samples seen at their footprint (visibility rule 5), "
    << (r.ring_share > 0 ? "vertices split where their rings share fewer than " + fmt("%g", r.ring_share) +
                               " of their least-seen face's views, "
                         : std::string())
    << "size classes";
  for (int c : library_size_classes()) s << " " << c;
  s << "; settings";
  for (const auto& st : r.settings) s << " " << setting_name(st) << (&st == &r.settings.back() ? "" : ",");
  s << "; at most " << r.max_triangles << " triangles; material "
    << (r.material == lfm::json_text(json::parse(kAutoMaterialJson)) ? "the default (ref/scene/auto_case.h)"
                                                            : "from --material");
  return s.str();
}

constexpr int kAll = 0, kInterior = 1, kBand = 2, kHighlights = 3;

// A PSNR for the tables: "-" where no pixel was counted (kInfinitePsnr's 999).
std::string db(double v) { return v >= 999 ? "-" : fmt("%.2f", v); }

std::string library_csv(const LibraryResult& r) {
  std::ostringstream s;
  s << "mesh,status,reason,notes,triangles,vertices,views,size,texels,unseen_triangles,unseen_pixels,"
       "views_per_map_mean,photographs_interior_db,ceiling_interior_db,method,rank,all_db,interior_db,"
       "band_db,highlights_db,unseen_db,costliest_stage,costliest_db,factor_rel_error,term_passes,"
       "fragments_per_frame,bundle_bytes,needed_bytes,needed_fragments_per_frame,needed_interior_db\n";
  for (const LibraryMesh& m : r.results) {
    const std::string head = csv_field(m.file) + "," + m.status + "," + csv_field(m.reason) + "," +
                             csv_field(m.notes) + "," + std::to_string(m.triangles) + "," +
                             std::to_string(m.vertices) + "," + std::to_string(m.views) + "," +
                             std::to_string(m.size) + ",";
    if (m.runs.empty()) {
      s << head << std::string(21, ',') << "\n";
      continue;
    }
    const LibraryAdaptive* need = library_needed(m, kLibraryTargetInteriorDb);
    for (const LibraryRun& run : m.runs)
      s << head << m.texels << "," << m.triangles_unseen << "," << m.unseen_pixels << ","
        << fmt("%.1f", m.views_per_map_mean) << "," << fmt("%.3f", m.photographs[kInterior]) << ","
        << fmt("%.3f", m.ceiling[kInterior]) << "," << run.method << "," << run.rank << ","
        << fmt("%.3f", run.like[kAll]) << "," << fmt("%.3f", run.like[kInterior]) << ","
        << fmt("%.3f", run.like[kBand]) << "," << fmt("%.3f", run.like[kHighlights]) << ","
        << fmt("%.3f", run.unseen_db) << "," << run.costliest << "," << fmt("%.3f", run.costliest_db) << ","
        << fmt("%.6f", run.factor_rel_error) << "," << run.term_passes << ","
        << fmt("%.0f", run.fragments_per_frame) << "," << run.bundle_bytes << ","
        << (need ? std::to_string(need->bytes) : "") << ","
        << (need ? fmt("%.0f", need->fragments_per_frame) : "") << ","
        << (need ? fmt("%.3f", need->like[kInterior]) : "") << "\n";
  }
  return s.str();
}

// The median of the meshes' interior PSNR at setting i.
double median_interior(const std::vector<const LibraryMesh*>& u, std::size_t i) {
  std::vector<double> v;
  for (const LibraryMesh* m : u) v.push_back(m->runs[i].like[kInterior]);
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// The setting of the fixed bundle the adaptive one is compared with: svd K = 3 when run, else
// the last.
std::size_t fixed_setting(const LibraryResult& r) {
  for (std::size_t i = 0; i < r.settings.size(); ++i)
    if (r.settings[i].method == "svd" && r.settings[i].rank == 3) return i;
  return r.settings.size() - 1;
}

// What a mesh's figures say about its low interior: the measured facts, largest first.
std::string anomaly_facts(const LibraryMesh& m, const LibraryRun& run) {
  std::ostringstream s;
  s << "costliest " << run.costliest << " (" << fmt("%.2f", run.costliest_db) << " dB); photographs "
    << db(m.photographs[kInterior]) << ", resampling ceiling " << db(m.ceiling[kInterior])
    << " dB; " << fmt("%.1f", m.views_per_map_mean) << " views per view map (min " << m.views_per_map_min << ")";
  if (m.triangles_unseen)
    s << "; " << m.triangles_unseen << " triangles no view saw (" << m.unseen_pixels << " pixels, "
      << db(run.unseen_db) << " dB there)";
  return s.str();
}

std::string needs_table(const LibraryResult& r, const std::vector<const LibraryMesh*>& u) {
  const std::size_t fx = fixed_setting(r);
  const std::string fixed = setting_name(r.settings[fx]);
  std::ostringstream s;
  s << "\n## What each mesh needs for " << fmt("%.0f", kLibraryTargetInteriorDb)
    << " dB of interior\n\nThe adaptive svd bundle of fewest bytes (light-field PSNR target per owner, at most "
    << kLibraryAdaptiveMaxRank << " terms) whose interior PSNR reaches " << fmt("%.0f", kLibraryTargetInteriorDb)
    << " dB, against the fixed " << fixed << " bundle; \"not reached\": no target up to every owner at "
    << kLibraryAdaptiveMaxRank << " terms reaches it (the interior at the cap is given).\n\n"
    << "| mesh | triangles | target dB | mean rank | most terms | view maps | KiB | fragments per frame | "
       "interior dB | " << fixed << " KiB | " << fixed << " fragments | " << fixed << " interior dB | bytes needed / "
    << fixed << " |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LibraryMesh* m : u) {
    const LibraryRun& f = m->runs[fx];
    const LibraryAdaptive* need = library_needed(*m, kLibraryTargetInteriorDb);
    s << "| " << md(m->file) << " | " << m->triangles << " | ";
    if (need)
      s << (need->target > 0 ? fmt("%.0f", need->target) : "cap") << " | " << fmt("%.2f", need->mean_rank)
        << " | " << need->max_rank << " | " << md(m->view_maps) << " | " << fmt("%.1f", need->bytes / 1024.0)
        << " | " << fmt("%.0f", need->fragments_per_frame) << " | " << db(need->like[kInterior]) << " | ";
    else
      s << "not reached | | | " << md(m->view_maps) << " | | | "
        << (m->adaptive.empty() ? "-" : db(m->adaptive.back().like[kInterior])) << " | ";
    s << fmt("%.1f", f.bundle_bytes / 1024.0) << " | " << fmt("%.0f", f.fragments_per_frame) << " | "
      << db(f.like[kInterior]) << " | "
      << (need && f.bundle_bytes > 0 ? fmt("%.2f", double(need->bytes) / f.bundle_bytes) : "-") << " |\n";
  }
  return s.str();
}

std::string anomalies(const LibraryResult& r, const std::vector<const LibraryMesh*>& u) {
  std::ostringstream s;
  const std::size_t fx = fixed_setting(r);
  std::size_t k1 = r.settings.size();
  for (std::size_t i = 0; i < r.settings.size(); ++i)
    if (r.settings[i].method == r.settings[fx].method && r.settings[i].rank == 1) k1 = i;
  const double median = median_interior(u, fx);
  s << "\n## Anomalies\n\nMedian interior PSNR at " << setting_name(r.settings[fx]) << ": "
    << fmt("%.2f", median) << " dB. Every mesh where " << setting_name(r.settings[fx])
    << " is not better than K = 1 in the interior, and every mesh more than 6 dB below the median, with "
       "its measured budget (LIBRARY.md gives the cause of each):\n\n| mesh | why listed | facts |\n|---|---|---|\n";
  for (const LibraryMesh* m : u) {
    const LibraryRun& f = m->runs[fx];
    std::string why;
    if (k1 < r.settings.size() && k1 != fx && !(f.like[kInterior] > m->runs[k1].like[kInterior]))
      why = setting_name(r.settings[fx]) + " " + fmt("%.2f", f.like[kInterior]) + " dB, K = 1 " +
            fmt("%.2f", m->runs[k1].like[kInterior]) + " dB";
    if (f.like[kInterior] < median - 6)
      why += (why.empty() ? "" : "; ") + fmt("%.2f", median - f.like[kInterior]) + " dB below the median";
    if (!why.empty()) s << "| " << md(m->file) << " | " << why << " | " << anomaly_facts(*m, f) << " |\n";
  }
  return s.str();
}

std::string library_md(const LibraryResult& r) {
  const auto u = used(r);
  int skipped = 0, failed = 0;
  for (const auto& m : r.results) skipped += m.status == "skipped", failed += m.status == "failed";
  std::ostringstream s;
  s << "# lfm library: " << r.results.size() << " meshes, " << u.size() << " used, " << skipped
    << " skipped, " << failed << " failed\n\n" << describe_run(r) << ".\n\n";
  s << "Per mesh and setting, PSNR (dB) at 3 held-out cameras against the like-for-like truth "
       "(lfm eval's regions, ref/studies/ACCURACY.md): all, interior, band, highlights and the unseen "
       "surface (pixels of triangles no view saw; \"-\": none), the photographs' and the resampling "
       "ceiling's interior, the budget's costliest stage by interior PSNR and its cost, the bundle, "
       "and the bytes of the adaptive bundle that reaches " << fmt("%.0f", kLibraryTargetInteriorDb)
    << " dB of interior (\"What each mesh needs\").\n\n"
       "| mesh | triangles | texels | setting | all | interior | band | highlights | unseen px | unseen | "
       "photographs | ceiling | costliest stage | cost dB | LF error | bundle KiB | needed KiB | notes |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LibraryMesh* m : u) {
    const LibraryAdaptive* need = library_needed(*m, kLibraryTargetInteriorDb);
    std::string notes = md(m->notes);
    auto note = [&notes](const std::string& n) { notes += (notes.empty() ? "" : "; ") + n; };
    if (m->ring_vertices_added) note(std::to_string(m->ring_vertices_added) + " vertices added by the ring split");
    if (m->triangles_unseen) note(std::to_string(m->triangles_unseen) + " triangles seen by no view");
    for (const LibraryRun& run : m->runs)
      s << "| " << md(m->file) << " | " << m->triangles << " | " << m->texels << " | " << run.method
        << " K=" << run.rank << " | " << db(run.like[kAll]) << " | " << db(run.like[kInterior]) << " | "
        << db(run.like[kBand]) << " | " << db(run.like[kHighlights]) << " | " << m->unseen_pixels << " | "
        << db(run.unseen_db) << " | " << db(m->photographs[kInterior]) << " | " << db(m->ceiling[kInterior])
        << " | " << run.costliest << " | " << fmt("%.2f", run.costliest_db) << " | "
        << fmt("%.4f", run.factor_rel_error) << " | " << fmt("%.1f", run.bundle_bytes / 1024.0) << " | "
        << (need ? fmt("%.1f", need->bytes / 1024.0) : "not reached") << " | " << notes << " |\n";
  }
  if (!u.empty()) s << needs_table(r, u) << anomalies(r, u);
  if (skipped + failed) {
    s << "\n## Skipped and failed\n\n| skipped or failed | triangles | reason |\n|---|---|---|\n";
    for (const auto& m : r.results)
      if (m.status != "ok")
        s << "| " << md(m.file) << " | " << m.triangles << " | " << (m.status == "failed" ? "failed: " : "")
          << md(m.reason) << " |\n";
  }
  s << "\n## Growth\n\nGrowth of the bundle with triangles x views (least squares on log-log):\n\n"
    << fits_table(fits(r, byte_measures(r)), "bundle");
  return s.str();
}

std::string times_csv(const LibraryResult& r) {
  std::ostringstream s;
  s << "mesh,triangles,views,triangles_x_views,capture_s,load_s,visibility_s,resample_s";
  for (const auto& st : r.settings)
    s << ",factor_s_" << setting_key(st) << ",tile_s_" << setting_key(st) << ",write_s_" << setting_key(st);
  s << "\n";
  for (const LibraryMesh& m : r.results) {
    if (m.status != "ok") continue;
    s << csv_field(m.file) << "," << m.triangles << "," << m.views << "," << fmt("%.0f", triangles_x_views(m))
      << "," << fmt("%.4f", m.capture_s) << "," << fmt("%.4f", m.load_s) << ","
      << fmt("%.4f", m.visibility_s) << "," << fmt("%.4f", m.resample_s);
    for (const auto& run : m.runs)
      s << "," << fmt("%.4f", run.factor_s) << "," << fmt("%.4f", run.tile_s) << "," << fmt("%.4f", run.write_s);
    s << "\n";
  }
  return s.str();
}

std::string times_md(const LibraryResult& r) {
  std::ostringstream s;
  s << "# lfm library: seconds per stage\n\n" << describe_run(r)
    << ". Wall clock of this run (they vary with the machine and its load; library.md does not "
       "hold them).\n\nGrowth exponent b of each stage, time = a (triangles x views)^b, least squares on "
       "log-log (goal: linear, b <= 1.1):\n\n"
    << fits_table(library_growth(r), "stage") << "\n| mesh | triangles |";
  const auto measures = time_measures(r);
  for (const auto& me : measures) s << " " << me.name << " s |";
  s << "\n|---|---|";
  for (std::size_t k = 0; k < measures.size(); ++k) s << "---|";
  s << "\n";
  for (const LibraryMesh* m : used(r)) {
    s << "| " << md(m->file) << " | " << m->triangles << " |";
    for (const auto& me : measures) s << " " << fmt("%.3f", me.value(*m)) << " |";
    s << "\n";
  }
  return s.str();
}

// One panel of `measures` against triangles x views, one series each, points in x order.
ChartPanel measure_panel(const LibraryResult& r, const std::vector<Measure>& measures,
                         const std::string& title, const std::string& y_label, bool log_y) {
  ChartPanel p{title, "triangles x views (log)", y_label, true, log_y, {}};
  for (const Measure& me : measures) {
    ChartSeries& s = series_named(p, me.name);
    for (const LibraryMesh* m : used(r)) {
      const double y = me.value(*m);
      s.points.push_back({triangles_x_views(*m), log_y ? std::max(y, 1e-6) : y, ""});
    }
    std::stable_sort(s.points.begin(), s.points.end(),
                     [](const ChartPoint& a, const ChartPoint& b) { return a.x < b.x; });
  }
  return p;
}

void write_charts(const LibraryResult& r, const fs::path& out) {
  if (used(r).empty()) return;
  std::vector<Measure> psnr, err;
  for (std::size_t i = 0; i < r.settings.size(); ++i) {
    psnr.push_back({setting_name(r.settings[i]), [i](const LibraryMesh& m) { return m.runs[i].like[kInterior]; }});
    err.push_back({setting_name(r.settings[i]),
                   [i](const LibraryMesh& m) { return m.runs[i].factor_rel_error; }});
  }
  const std::string n = std::to_string(used(r).size()) + " meshes, " + std::to_string(r.views) + " views";
  Chart accuracy{"lfm library: accuracy at 3 held-out cameras (" + n + ")",
                 {measure_panel(r, psnr, "interior PSNR against the like-for-like truth", "PSNR (dB)", false),
                  measure_panel(r, err, "light-field error of the factors", "relative error (log)", true)}};
  Chart bytes{"lfm library: bundle size (" + n + ")",
              {measure_panel(r, byte_measures(r), "bundle bytes (8-bit atlases, manifest)", "bytes (log)", true)}};
  {
    // What each mesh needs: the adaptive bundle's bytes at the common target (meshes that reach it).
    ChartSeries& need = series_named(bytes.panels[0], "needed for " + fmt("%.0f", kLibraryTargetInteriorDb) +
                                                          " dB interior (adaptive)");
    for (const LibraryMesh* m : used(r))
      if (const LibraryAdaptive* a = library_needed(*m, kLibraryTargetInteriorDb))
        need.points.push_back({triangles_x_views(*m), double(a->bytes), ""});
  }
  bytes.key_inside_top_left = true;  // the panel keeps its width for the log axis; bytes grow up and right
  auto m = time_measures(r);
  std::vector<Measure> once(m.begin(), m.begin() + 3), per(m.begin() + 3, m.end());
  Chart times{"lfm library: seconds per stage (" + n + ")",
              {measure_panel(r, once, "once per mesh", "seconds (log)", true),
               measure_panel(r, per, "per setting, and the total", "seconds (log)", true)}};
  // A line of slope 1 through the total's first and last mesh's geometric mean: linear growth.
  {
    ChartPanel& p = times.panels[1];
    const auto& total = p.series.back().points;
    if (total.size() >= 2) {
      double lx = 0, ly = 0;
      for (const ChartPoint& q : total) lx += std::log(q.x), ly += std::log(q.y);
      lx /= total.size(), ly /= total.size();
      auto at = [&](double x) { return ChartPoint{x, std::exp(ly + std::log(x) - lx), ""}; };
      series_named(p, "slope 1 (linear)").points = {at(total.front().x), at(total.back().x)};
    }
  }
  times.panel_width = 640;
  write_chart_svg(accuracy, out / "accuracy.svg");
  write_chart_svg(bytes, out / "bytes.svg");
  write_chart_svg(times, out / "times.svg");
}

}  // namespace

std::vector<GrowthFit> library_growth(const LibraryResult& r) { return fits(r, time_measures(r)); }

json library_run_identity(const LibraryResult& r) {
  json settings = json::array();
  for (const auto& s : r.settings) settings.push_back({{"method", s.method}, {"rank", s.rank}});
  return {{"meshes", r.meshes}, {"views", r.views}, {"size", r.size},
          {"crease_angle_deg", r.crease_angle_deg}, {"ring_share", r.ring_share}, {"material", r.material},
          {"max_triangles", r.max_triangles}, {"settings", settings}, {"shards", r.shards}};
}

json library_result_json(const LibraryResult& r) {
  json j = library_run_identity(r);
  j["format"] = kResultsFormat;
  j["shard"] = r.shard;
  json results = json::array();
  for (const LibraryMesh& m : r.results) {
    json runs = json::array();
    for (const LibraryRun& run : m.runs)
      runs.push_back({{"method", run.method}, {"rank", run.rank}, {"psnr_db", run.psnr_db},
                      {"like", run.like}, {"unseen_db", run.unseen_db},
                      {"factor_interior_db", run.factor_interior_db},
                      {"atlas8_interior_db", run.atlas8_interior_db}, {"costliest", run.costliest},
                      {"costliest_db", run.costliest_db},
                      {"factor_rel_error", run.factor_rel_error}, {"term_passes", run.term_passes},
                      {"fragments_per_frame", run.fragments_per_frame},
                      {"bundle_bytes", run.bundle_bytes}, {"factor_s", run.factor_s},
                      {"tile_s", run.tile_s}, {"write_s", run.write_s}});
    json adaptive = json::array();
    for (const LibraryAdaptive& a : m.adaptive)
      adaptive.push_back({{"target", a.target}, {"mean_rank", a.mean_rank}, {"max_rank", a.max_rank},
                          {"bytes", a.bytes}, {"fragments_per_frame", a.fragments_per_frame},
                          {"like", a.like}});
    results.push_back({{"position", m.position}, {"file", m.file}, {"status", m.status},
                       {"reason", m.reason}, {"notes", m.notes}, {"triangles", m.triangles},
                       {"vertices", m.vertices}, {"views", m.views}, {"size", m.size},
                       {"texels", m.texels}, {"triangles_unseen", m.triangles_unseen},
                       {"ring_vertices_added", m.ring_vertices_added},
                       {"capture_s", m.capture_s}, {"load_s", m.load_s},
                       {"visibility_s", m.visibility_s}, {"resample_s", m.resample_s},
                       {"unseen_pixels", m.unseen_pixels}, {"photographs", m.photographs},
                       {"ceiling", m.ceiling}, {"ceiling_unseen_db", m.ceiling_unseen_db},
                       {"view_maps", m.view_maps}, {"views_per_map_mean", m.views_per_map_mean},
                       {"views_per_map_min", m.views_per_map_min},
                       {"runs", runs}, {"adaptive", adaptive}});
  }
  j["results"] = results;
  return j;
}

LibraryResult library_result_from_json(const json& j, const std::string& file) {
  LibraryResult r;
  try {
    const bool v2 = j.at("format") == kResultsFormat2, v3 = j.at("format") == kResultsFormat3;
    if (j.at("format") != kResultsFormat && !v2 && !v3)
      throw std::runtime_error("format is not \"" + std::string(kResultsFormat) + "\" (or \"" + kResultsFormat3 +
                               "\" or \"" + kResultsFormat2 + "\")");
    r.meshes = j.at("meshes").get<std::vector<std::string>>();
    r.views = j.at("views");
    r.size = j.at("size");
    r.crease_angle_deg = v2 ? 0.0 : j.at("crease_angle_deg").get<double>();
    r.ring_share = v2 || v3 ? 0.0 : j.at("ring_share").get<double>();
    r.material = j.at("material");
    r.max_triangles = j.at("max_triangles");
    for (const auto& s : j.at("settings")) r.settings.push_back({s.at("method"), s.at("rank")});
    r.shard = j.at("shard");
    r.shards = j.at("shards");
    for (const auto& m : j.at("results")) {
      LibraryMesh x;
      x.position = m.at("position");
      x.file = m.at("file");
      x.status = m.at("status");
      x.reason = m.at("reason");
      x.notes = m.at("notes");
      x.triangles = m.at("triangles");
      x.vertices = m.at("vertices");
      x.views = m.at("views");
      x.size = m.at("size");
      x.texels = m.at("texels");
      x.triangles_unseen = m.at("triangles_unseen");
      x.ring_vertices_added = v2 || v3 ? 0 : m.at("ring_vertices_added").get<long long>();
      x.capture_s = m.at("capture_s");
      x.load_s = m.at("load_s");
      x.visibility_s = m.at("visibility_s");
      x.resample_s = m.at("resample_s");
      x.unseen_pixels = m.at("unseen_pixels");
      x.photographs = m.at("photographs");
      x.ceiling = m.at("ceiling");
      x.ceiling_unseen_db = m.at("ceiling_unseen_db");
      x.view_maps = m.at("view_maps");
      x.views_per_map_mean = m.at("views_per_map_mean");
      x.views_per_map_min = m.at("views_per_map_min");
      for (const auto& run : m.at("runs")) {
        LibraryRun y;
        y.method = run.at("method");
        y.rank = run.at("rank");
        y.psnr_db = run.at("psnr_db");
        y.like = run.at("like");
        y.unseen_db = run.at("unseen_db");
        y.factor_interior_db = run.at("factor_interior_db");
        y.atlas8_interior_db = run.at("atlas8_interior_db");
        y.costliest = run.at("costliest");
        y.costliest_db = run.at("costliest_db");
        y.factor_rel_error = run.at("factor_rel_error");
        y.term_passes = run.at("term_passes");
        y.fragments_per_frame = run.at("fragments_per_frame");
        y.bundle_bytes = run.at("bundle_bytes");
        y.factor_s = run.at("factor_s");
        y.tile_s = run.at("tile_s");
        y.write_s = run.at("write_s");
        x.runs.push_back(y);
      }
      for (const auto& a : m.at("adaptive")) {
        LibraryAdaptive y;
        y.target = a.at("target");
        y.mean_rank = a.at("mean_rank");
        y.max_rank = a.at("max_rank");
        y.bytes = a.at("bytes");
        y.fragments_per_frame = a.at("fragments_per_frame");
        y.like = a.at("like");
        x.adaptive.push_back(y);
      }
      if (x.status == "ok" && x.runs.size() != r.settings.size())
        throw std::runtime_error("results[" + std::to_string(x.position) + "]: " +
                                 std::to_string(x.runs.size()) + " runs for " +
                                 std::to_string(r.settings.size()) + " settings");
      r.results.push_back(std::move(x));
    }
  } catch (const json::exception& e) {
    throw std::runtime_error(file + ": not a library results file (" + e.what() +
                             "); give the OUT folder of lfm library");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file + ": " + e.what() + "; give the OUT folder of lfm library");
  }
  if (r.shards < 1 || r.shard < 0 || r.shard >= r.shards)
    throw std::runtime_error(file + ": shard " + std::to_string(r.shard) + "/" + std::to_string(r.shards) +
                             " is no shard");
  return r;
}

void write_library_outputs(const LibraryResult& r, const fs::path& out) {
  fs::create_directories(out);
  write_file_atomic(out / "results.json", lfm::json_text(library_result_json(r), 1) + "\n");
  write_file_atomic(out / "library.csv", library_csv(r));
  write_file_atomic(out / "library.md", library_md(r));
  write_file_atomic(out / "times.csv", times_csv(r));
  write_file_atomic(out / "times.md", times_md(r));
  write_charts(r, out);
}

json library_summary_json(const LibraryResult& r, const fs::path& out) {
  int ok = 0, skipped = 0, failed = 0;
  for (const auto& m : r.results) ok += m.status == "ok", skipped += m.status == "skipped", failed += m.status == "failed";
  json growth = json::array();
  for (const GrowthFit& g : library_growth(r))
    growth.push_back({{"stage", g.stage}, {"points", g.points}, {"exponent", g.exponent}, {"r2", g.r2},
                      {"points_large", g.points_large}, {"exponent_large", g.exponent_large},
                      {"r2_large", g.r2_large}, {"exponent_texels", g.exponent_texels},
                      {"r2_texels", g.r2_texels}});
  return {{"out", out.string()}, {"meshes", r.results.size()}, {"ok", ok}, {"skipped", skipped},
          {"failed", failed}, {"shard", r.shard}, {"shards", r.shards}, {"growth", growth}};
}

}  // namespace lfm
