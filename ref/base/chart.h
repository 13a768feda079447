// Charts of accuracy against cost (`lfm eval --chart`, `lfm bench factor --chart`): a plain
// description of panels of labelled points, drawn by gnuplot (installed by build.sh) into an
// SVG file (or a PNG, through gnuplot's pngcairo terminal). Drawing is the one thing done outside this program: the chart's numbers are
// exactly those of the command's --json output.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lfm {

struct ChartPoint {
  double x = 0, y = 0;
  std::string label;  // written beside the point ("K=2"), may be empty
};

struct ChartSeries {
  std::string name;  // the legend entry
  std::vector<ChartPoint> points;  // joined by lines in this order
};

struct ChartPanel {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;  // logarithmic axes need every value > 0
  std::vector<ChartSeries> series;
};

// The panel's series called `name`, appended (empty) the first time: series keep the order
// in which their names were first seen.
ChartSeries& series_named(ChartPanel& panel, const std::string& name);

struct Chart {
  std::string title;
  std::vector<ChartPanel> panels;  // side by side, left to right
  int panel_width = 560, height = 440;  // pixels of the SVG canvas per panel / in all
  // The legend right of each panel (the default), or inside it at the top left, which leaves
  // the panel its whole width: for long series names beside a log axis whose labels would
  // otherwise collide, where the data leave that corner empty.
  bool key_inside_top_left = false;
};

// How some series and axes are drawn, beside the chart (a chart without it draws every series
// as lines and points in its position's colour, with numbered axes).
struct ChartSeriesLook {
  std::size_t panel = 0;
  std::string series;  // the series' name in that panel
  enum class Style { linespoints, points, lines } style = Style::linespoints;
  std::string color;   // "#rrggbb"; empty: gnuplot's colour for the series' position
  int point_type = 0;  // gnuplot point type (0: the position's)
  double point_size = 1.2;
};
struct ChartAxisTics {
  std::size_t panel = 0;
  char axis = 'x';  // 'x' or 'y'
  std::vector<std::pair<double, std::string>> tics;  // (value, text): a map's categories
};
struct ChartStyle {
  std::vector<ChartSeriesLook> looks;
  std::vector<ChartAxisTics> tics;
  ChartSeriesLook& look(std::size_t panel, const std::string& series);  // appended when new
};

enum class ChartFormat { svg, png };

// The gnuplot script that draws `chart` into `svg_path` (data inline), as SVG or PNG
// (pngcairo, the same pixel size), styled by `style`. Throws
// std::invalid_argument naming the panel, series and point for a NaN or infinite value, a
// value <= 0 on a logarithmic axis, or an empty chart; text is reduced to printable ASCII
// without quotes or backslashes so that it cannot break the script.
std::string gnuplot_script(const Chart& chart, const std::filesystem::path& svg_path,
                           ChartFormat format = ChartFormat::svg, const ChartStyle& style = {});

// Draws `chart` into `svg_path` atomically (a temporary SVG beside it, renamed when gnuplot
// succeeded). Throws std::runtime_error when gnuplot cannot be started ("install gnuplot-nox")
// or fails (with its message), std::invalid_argument as gnuplot_script does.
void write_chart_svg(const Chart& chart, const std::filesystem::path& svg_path,
                     const ChartStyle& style = {});
// The same into a PNG of chart.panel_width * panels x chart.height pixels.
void write_chart_png(const Chart& chart, const std::filesystem::path& png_path,
                     const ChartStyle& style = {});

}  // namespace lfm
