#include "ref/studies/sweep_chart.h"

#include "ref/base/files.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace {

// Pixels of every sweep chart: room for a label per front point at 10-point type.
constexpr int kChartWidth = 900, kChartHeight = 600;
// The stability map: one column per matrix, so wider.
constexpr int kStabilityWidth = 1300, kStabilityHeight = 640;
constexpr const char* kFrontColor = "#000000";
constexpr const char* kKneeColor = "#e377c2";
// gnuplot point types: 7 filled circle, 5 filled square, 9 filled triangle, 13 filled diamond,
// 6 open circle (the knee's ring, drawn large around its point).
constexpr int kPointTypes[] = {7, 5, 9, 13};
constexpr int kKneePoint = 6;
// Label spacing on a front with a log x axis: a point within this many decades and this many
// dB of a labelled point is drawn unlabelled, its label would overlap that one (a label
// runs to the right of its point: up to 35 characters of 10-point type, 240 pixels, 0.9 of a
// decade on a 900-pixel chart of about three and a half decades; 0.6 dB is a label's height
// and a half on a 14 dB axis of 450 pixels).
constexpr double kLabelMinDecades = 0.9;
constexpr double kLabelMinDb = 0.6;
constexpr double kKneePointSize = 3.5;  // a ring around the front's point

int point_type_for(int view_resolution) {
  if (view_resolution == kViewResolutionAuto) return kPointTypes[2];
  return view_resolution <= 8 ? kPointTypes[0] : view_resolution <= 16 ? kPointTypes[1] : kPointTypes[2];
}

// Filled marks per method in the Pareto charts, large enough to show under the front's line.
constexpr double kMethodPointSize = 1.6;
int method_point_type(const std::string& method) {
  return method == "svd" ? kPointTypes[0] : method == "nmf" ? kPointTypes[1] : kPointTypes[2];
}

double bytes_mb(const SweepRow& r) { return static_cast<double>(r.bundle_bytes) / 1e6; }

// One Pareto panel: every row as a point coloured by its method, the front joined and labelled.
using Style = ChartSeriesLook::Style;

// The Pareto front of `rows` by `cost` on panel `p` (style panel `panel`): the front joined and
// labelled, its knee marked. x_of: a row's x coordinate on this panel.
template <class XOf>
void add_front(ChartPanel& p, ChartStyle& st, int panel, const std::vector<SweepRow>& rows, SweepCost cost,
               const XOf& x_of) {
  const ParetoFront f = pareto_front(rows, cost);
  ChartSeries& front = series_named(p, "Pareto front");
  st.look(panel, front.name).color = kFrontColor;
  st.look(panel, front.name).style = Style::lines;
  // The knee is labelled, then each front point in cost order unless it sits close to a
  // point labelled before it (its label would overlap that one's): a crowded stretch of the
  // front keeps labels that can be read. `lfm chart` prints every front setting (pareto_text).
  std::vector<std::array<double, 2>> labelled;
  auto near = [&](double x, double y) {
    if (!p.log_x) return false;  // a linear axis (frame time): every point labelled
    for (const auto& [lx, ly] : labelled)
      if (x > 0 && lx > 0 && std::abs(std::log10(x / lx)) < kLabelMinDecades && std::abs(y - ly) < kLabelMinDb)
        return true;
    return false;
  };
  if (f.knee >= 0) labelled.push_back({x_of(rows[f.rows[f.knee]]), rows[f.rows[f.knee]].psnr_interior});
  for (std::size_t n = 0; n < f.rows.size(); ++n) {
    const SweepRow& r = rows[f.rows[n]];
    const double x = x_of(r), y = r.psnr_interior;
    const bool knee = static_cast<long>(n) == f.knee;
    const bool label = knee || !near(x, y);
    front.points.push_back({x, y, label ? r.setting.label() : ""});
    if (label && !knee) labelled.push_back({x, y});
  }
  if (f.knee >= 0) {
    ChartSeries& knee = series_named(p, "knee");
    ChartSeriesLook& l = st.look(panel, knee.name);
    l.style = Style::points;
    l.color = kKneeColor;
    l.point_type = kKneePoint;
    l.point_size = kKneePointSize;
    const SweepRow& r = rows[f.rows[f.knee]];
    knee.points.push_back({x_of(r), r.psnr_interior, ""});
  }
}

ChartPanel pareto_panel(const std::vector<SweepRow>& rows, SweepCost cost, ChartStyle& st) {
  ChartPanel p;
  const bool bytes = cost == SweepCost::bytes;
  p.title = bytes ? "bundle size against interior PSNR" : "frame time against interior PSNR";
  p.x_label = bytes ? "bundle size (MB, 8-bit atlases + manifest; log scale)"
                    : "frame time (ms per held-out camera, exact rasterizer)";
  p.y_label = "interior PSNR against the like-for-like truth (dB)";
  p.log_x = bytes;
  auto x_of = [&](const SweepRow& r) { return bytes ? bytes_mb(r) : r.frame_ms; };
  for (const SweepRow& r : rows) {
    ChartSeries& s = series_named(p, r.setting.method);
    ChartSeriesLook& l = st.look(0, s.name);
    l.style = Style::points;
    l.color = method_color(r.setting.method);
    l.point_type = method_point_type(r.setting.method);
    l.point_size = kMethodPointSize;
    s.points.push_back({x_of(r), r.psnr_interior, ""});
  }
  add_front(p, st, 0, rows, cost, x_of);
  return p;
}

// One panel of the compression chart: file bytes or GPU texture bytes (MB, log scale) against
// interior PSNR, a series per compression setting, the front over every row joined and
// labelled, its knee ringed. Rows without the cost (GPU bytes of a sweep.csv written before
// the column) are left out.
ChartPanel compression_panel(const std::vector<SweepRow>& rows, SweepCost cost, std::size_t panel, ChartStyle& st) {
  ChartPanel p;
  const bool gpu = cost == SweepCost::gpu_bytes;
  p.title = gpu ? "GPU texture bytes against interior PSNR" : "bundle file bytes against interior PSNR";
  p.x_label = gpu ? "texture memory (MB: RGBA8 atlases, or BC1 blocks; log scale)"
                  : "bundle size (MB on disk: atlas files + manifest; log scale)";
  p.y_label = "interior PSNR against the like-for-like truth (dB)";
  p.log_x = true;
  auto x_of = [&](const SweepRow& r) { return sweep_cost(r, cost) / 1e6; };
  for (const SweepRow& r : rows) {
    if (sweep_cost(r, cost) <= 0) continue;
    ChartSeries& s = series_named(p, r.setting.compression);
    ChartSeriesLook& l = st.look(panel, s.name);
    l.style = Style::points;
    l.color = compression_color(r.setting.compression);
    // Settings of one kind (vq4x256, vq2x1024) share a colour and differ in shape.
    l.point_type = kPointTypes[static_cast<std::size_t>(&s - p.series.data()) % 4];
    l.point_size = kMethodPointSize;
    s.points.push_back({x_of(r), r.psnr_interior, ""});
  }
  add_front(p, st, panel, rows, cost, x_of);
  return p;
}

}  // namespace

std::string compression_color(const std::string& compression) {
  const bool vq = compression.rfind("vq", 0) == 0;
  const bool bc1 = compression.size() >= 3 && compression.compare(compression.size() - 3, 3, "bc1") == 0;
  if (vq && bc1) return "#9467bd";
  if (vq) return "#2ca02c";
  if (bc1) return "#d62728";
  if (compression.rfind("quant", 0) == 0) return "#ff7f0e";
  if (compression.rfind("pack", 0) == 0) return "#8c564b";
  return "#1f77b4";
}

std::string method_color(const std::string& method) {
  if (method == "svd") return "#1f77b4";
  if (method == "nmf") return "#ff7f0e";
  if (method == "power") return "#2ca02c";
  return "#7f7f7f";
}

std::vector<NamedChart> sweep_charts(const std::vector<SweepRow>& rows, const std::string& case_name) {
  std::vector<NamedChart> out;
  if (rows.empty()) return out;
  auto chart = [&](const std::string& title, ChartPanel panel) {
    Chart c;
    c.title = case_name + ": " + title;
    c.panels = {std::move(panel)};
    c.panel_width = kChartWidth;
    c.height = kChartHeight;
    return c;
  };
  for (const SweepCost cost : {SweepCost::frame_time, SweepCost::bytes}) {
    NamedChart nc;
    const bool bytes = cost == SweepCost::bytes;
    nc.name = bytes ? "pareto_bytes" : "pareto_frame_time";
    ChartPanel p = pareto_panel(rows, cost, nc.style);
    nc.chart = chart(bytes ? "which settings are worth their bytes" : "which settings are worth their frame time",
                     std::move(p));
    out.push_back(std::move(nc));
  }

  NamedChart rank_chart;
  rank_chart.name = "psnr_rank";
  ChartPanel pr;
  pr.title = "interior PSNR against rank (fixed-rank rows)";
  pr.x_label = "rank K (terms per owner)";
  pr.y_label = "interior PSNR against the like-for-like truth (dB)";
  std::set<double> ranks;
  for (const SweepRow& r : rows) {
    if (r.setting.target != "fixed") continue;
    ChartSeries& s = series_named(pr, r.setting.method + " N=" + view_resolution_name(r.setting.view_resolution));
    ChartSeriesLook& l = rank_chart.style.look(0, s.name);
    l.color = method_color(r.setting.method);
    l.point_type = point_type_for(r.setting.view_resolution);
    s.points.push_back({static_cast<double>(r.setting.rank), r.psnr_interior, ""});
    ranks.insert(r.setting.rank);
  }
  ChartAxisTics rank_tics;
  for (const double k : ranks) rank_tics.tics.push_back({k, std::to_string(static_cast<int>(k))});
  rank_chart.style.tics.push_back(rank_tics);
  if (!pr.series.empty()) {
    rank_chart.chart = chart("what each term buys", std::move(pr));
    out.push_back(std::move(rank_chart));
  }

  bool any_target = false;
  for (const SweepRow& r : rows) any_target = any_target || r.setting.target != "fixed";
  if (any_target) {
    NamedChart nc;
    nc.name = "adaptive";
    ChartPanel ad;
    ad.title = "adaptive rank (targets) against fixed rank";
    ad.x_label = "bundle size (MB, log scale)";
    ad.y_label = "interior PSNR against the like-for-like truth (dB)";
    ad.log_x = true;
    for (const SweepRow& r : rows) {
      const bool fixed = r.setting.target == "fixed";
      ChartSeries& s = series_named(ad, r.setting.method + (fixed ? " fixed K" : " target") + " N=" +
                                            std::to_string(r.setting.view_resolution));
      ChartSeriesLook& l = nc.style.look(0, s.name);
      l.color = method_color(r.setting.method);
      l.style = fixed ? Style::linespoints : Style::points;
      l.point_type = fixed ? point_type_for(r.setting.view_resolution) : kPointTypes[3];
      // One label per target (on the svd point; the methods' points of one target cluster,
      // and the legend tells them apart): the target alone, so that labels do not overlap.
      std::string label;
      if (!fixed && r.setting.method == "svd") {
        std::ostringstream t;
        t << (r.setting.target == "psnr" ? ">=" : "e<=") << r.setting.target_value
          << (r.setting.target == "psnr" ? " dB" : "");
        label = t.str();
      }
      s.points.push_back({bytes_mb(r), r.psnr_interior, label});
    }
    nc.chart = chart("bytes for PSNR, adaptive and fixed rank", std::move(ad));
    out.push_back(std::move(nc));
  }

  bool any_compressed = false;
  for (const SweepRow& r : rows) any_compressed = any_compressed || r.setting.compression != "none";
  if (any_compressed) {
    NamedChart nc;
    nc.name = "compression";
    nc.chart.title = case_name + ": compressed atlases, bytes for PSNR (every setting on one front)";
    nc.chart.panels.push_back(compression_panel(rows, SweepCost::bytes, 0, nc.style));
    nc.chart.panels.push_back(compression_panel(rows, SweepCost::gpu_bytes, 1, nc.style));
    nc.chart.panel_width = kChartWidth;
    nc.chart.height = kChartHeight;
    out.push_back(std::move(nc));
  }
  return out;
}

NamedChart stability_chart(const nlohmann::json& stability) {
  NamedChart nc;
  nc.name = "stability";
  if (!stability.contains("results") || !stability["results"].is_array())
    throw std::runtime_error("stability.json: no \"results\" array");
  ChartPanel p;
  p.title = "status per matrix (columns) and method, rank (rows)";
  p.x_label = "test matrix (family: case)";
  p.y_label = "method / solver, rank";
  std::map<std::string, int> col, row;
  std::vector<std::string> cols, rows;
  const std::map<std::string, std::string> colors = {
      {"converges", "#2ca02c"}, {"not_converged", "#ff7f0e"}, {"degrades", "#9467bd"}, {"fails", "#d62728"}};
  for (const char* st : {"converges", "not_converged", "degrades", "fails"}) {
    series_named(p, st);
    ChartSeriesLook& l = nc.style.look(0, st);
    l.style = Style::points;
    l.color = colors.at(st);
    l.point_type = kPointTypes[1];
  }
  for (const auto& r : stability["results"]) {
    const std::string c = r.value("family", std::string()) + ": " + r.value("case", std::string());
    const std::string m = r.value("method", std::string()) + "/" + r.value("solver", std::string()) +
                          " K=" + std::to_string(r.value("rank", 0));
    if (!col.count(c)) {
      col[c] = static_cast<int>(cols.size());
      cols.push_back(c);
    }
    if (!row.count(m)) {
      row[m] = static_cast<int>(rows.size());
      rows.push_back(m);
    }
    const std::string st = r.value("status", std::string("fails"));
    series_named(p, colors.count(st) ? st : "fails").points.push_back({static_cast<double>(col[c]), static_cast<double>(row[m]), ""});
  }
  ChartAxisTics xt, yt;
  xt.axis = 'x';
  yt.axis = 'y';
  for (std::size_t i = 0; i < cols.size(); ++i) xt.tics.push_back({static_cast<double>(i), cols[i]});
  for (std::size_t i = 0; i < rows.size(); ++i) yt.tics.push_back({static_cast<double>(i), rows[i]});
  nc.style.tics = {xt, yt};
  std::vector<ChartSeries> kept;
  for (ChartSeries& s : p.series)
    if (!s.points.empty()) kept.push_back(std::move(s));
  p.series = std::move(kept);
  Chart& c = nc.chart;
  c.title = "factorization stability map (lfm stability; degrades: error above 1.01 x the Eckart-Young bound)";
  c.panels = {std::move(p)};
  c.panel_width = kStabilityWidth;
  c.height = kStabilityHeight;
  return nc;
}

ChartFiles write_sweep_charts(const std::filesystem::path& dir) {
  ChartFiles out;
  const std::filesystem::path csv = dir / "sweep.csv";
  if (!std::filesystem::exists(csv))
    throw std::runtime_error(csv.string() + ": no such file (run lfm sweep CASE --out " + dir.string() + " first)");
  out.rows = read_sweep_csv(csv);
  if (out.rows.empty()) throw std::runtime_error(csv.string() + ": no rows to chart");
  std::string case_name = "sweep";
  const std::filesystem::path json = dir / "sweep.json";
  if (std::filesystem::exists(json)) {
    try {
      case_name = nlohmann::json::parse(read_file(json)).value("case", case_name);
    } catch (const std::exception& e) {
      throw std::runtime_error(json.string() + ": " + e.what());
    }
  }
  std::vector<NamedChart> charts = sweep_charts(out.rows, case_name);
  const std::filesystem::path stab = dir / "stability.json";
  if (std::filesystem::exists(stab)) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_file(stab));
    } catch (const std::exception& e) {
      throw std::runtime_error(stab.string() + ": " + e.what());
    }
    charts.push_back(stability_chart(j));
  }
  for (const NamedChart& c : charts) {
    const std::filesystem::path svg = dir / (c.name + ".svg"), png = dir / (c.name + ".png");
    write_chart_svg(c.chart, svg, c.style);
    write_chart_png(c.chart, png, c.style);
    out.files.push_back(svg);
    out.files.push_back(png);
  }
  return out;
}

}  // namespace lfm
