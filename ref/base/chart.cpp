#include "ref/base/chart.h"

#include "ref/base/files.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <fcntl.h>
#include <spawn.h>
#include <sstream>
#include <stdexcept>
#include <sys/wait.h>

extern char** environ;

namespace lfm {

namespace {

// Named x tics this long or longer are drawn slanted so that neighbours do not overlap.
constexpr std::size_t kSlantedTicChars = 5;

// Text as gnuplot reads it inside double quotes: printable ASCII only, no quote, backslash or
// '@' (gnuplot's macro character), so no input can end the string or change the script.
std::string clean_text(const std::string& s) {
  std::string out;
  for (const char c : s)
    out += (c >= 32 && c < 127 && c != '"' && c != '\'' && c != '\\' && c != '@') ? c : '_';
  return out;
}

// A path inside gnuplot's single quotes, where '' stands for one quote; a path gnuplot could
// not be given (control characters) is refused.
std::string quoted_path(const std::filesystem::path& p) {
  std::string out = "'";
  for (const char c : p.string()) {
    if (static_cast<unsigned char>(c) < 32)
      throw std::invalid_argument("chart: the output path '" + p.string() +
                                  "' holds a control character; choose another name");
    out += c == '\'' ? std::string("''") : std::string(1, c);
  }
  return out + "'";
}

// Round-trip precision: the chart plots exactly the numbers it was given.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_value(double v, bool log_axis, const ChartPanel& panel, const ChartSeries& s,
                 std::size_t i, const char* axis) {
  const std::string where = "chart panel '" + panel.title + "', series '" + s.name + "', point " +
                            std::to_string(i + 1) + ": " + axis;
  if (!std::isfinite(v)) throw std::invalid_argument(where + " is not a finite number");
  if (log_axis && v <= 0)
    throw std::invalid_argument(where + " = " + number(v) + " is not positive on a logarithmic axis");
}

}  // namespace

ChartSeries& series_named(ChartPanel& panel, const std::string& name) {
  for (ChartSeries& s : panel.series)
    if (s.name == name) return s;
  return panel.series.emplace_back(ChartSeries{name, {}});
}

ChartSeriesLook& ChartStyle::look(std::size_t panel, const std::string& series) {
  for (ChartSeriesLook& l : looks)
    if (l.panel == panel && l.series == series) return l;
  ChartSeriesLook l;
  l.panel = panel;
  l.series = series;
  return looks.emplace_back(std::move(l));
}

std::string gnuplot_script(const Chart& chart, const std::filesystem::path& svg_path, ChartFormat format,
                           const ChartStyle& style) {
  if (chart.panels.empty()) throw std::invalid_argument("chart '" + chart.title + "' has no panels");
  if (chart.panel_width < 100 || chart.panel_width > 4000 || chart.height < 100 || chart.height > 4000)
    throw std::invalid_argument("chart: panel size outside 100..4000 pixels");
  std::ostringstream g;
  const std::size_t n = chart.panels.size();
  for (std::size_t p = 0; p < n; ++p) {
    const ChartPanel& panel = chart.panels[p];
    bool any = false;
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const ChartSeries& series = panel.series[s];
      any = any || !series.points.empty();
      g << "$p" << p << "s" << s << " << EOD\n";
      for (std::size_t i = 0; i < series.points.size(); ++i) {
        const ChartPoint& pt = series.points[i];
        check_value(pt.x, panel.log_x, panel, series, i, "x");
        check_value(pt.y, panel.log_y, panel, series, i, "y");
        g << number(pt.x) << ' ' << number(pt.y) << " \"" << clean_text(pt.label) << "\"\n";
      }
      g << "EOD\n";
    }
    if (!any) throw std::invalid_argument("chart panel '" + panel.title + "' has no points");
  }
  if (format == ChartFormat::png)
    g << "set terminal pngcairo size " << chart.panel_width * static_cast<int>(n) << "," << chart.height
      << " noenhanced font 'sans,10' background rgb 'white'\n";
  else
    g << "set terminal svg size " << chart.panel_width * static_cast<int>(n) << "," << chart.height
      << " dynamic noenhanced font 'sans,11' background rgb 'white'\n";
  g << "set output " << quoted_path(svg_path) << "\n";
  g << "set encoding utf8\nset grid\n"
    << (chart.key_inside_top_left ? "set key inside left top vertical box opaque\n"
                                  : "set key outside right top vertical box\n");
  g << "set multiplot layout 1," << n << " title \"" << clean_text(chart.title) << "\"\n";
  for (std::size_t p = 0; p < n; ++p) {
    const ChartPanel& panel = chart.panels[p];
    g << "set title \"" << clean_text(panel.title) << "\"\n";
    g << "set xlabel \"" << clean_text(panel.x_label) << "\"\n";
    g << "set ylabel \"" << clean_text(panel.y_label) << "\"\n";
    g << (panel.log_x ? "set logscale x\n" : "unset logscale x\n");
    g << (panel.log_y ? "set logscale y\n" : "unset logscale y\n");
    g << "set offsets graph 0.05, graph 0.12, graph 0.08, graph 0.08\n";
    auto tics = [&](const char* axis) {
      const std::vector<std::pair<double, std::string>>* found = nullptr;
      for (const ChartAxisTics& at : style.tics)
        if (at.panel == p && at.axis == axis[0]) found = &at.tics;
      if (!found || found->empty()) {
        g << "set " << axis << "tics autofreq norotate\n";
        return;
      }
      const auto& t = *found;
      g << "set " << axis << "tics (";
      for (std::size_t i = 0; i < t.size(); ++i) {
        if (!std::isfinite(t[i].first))
          throw std::invalid_argument("chart panel '" + panel.title + "': a " + axis + " tic is not finite");
        g << (i ? ", " : "") << '"' << clean_text(t[i].second) << "\" " << number(t[i].first);
      }
      // Long category names on x would collide: slanted (kSlantedTicChars or more characters).
      bool long_names = false;
      for (const auto& [v, text] : t) long_names = long_names || text.size() >= kSlantedTicChars;
      g << ")" << (axis[0] == 'x' && long_names ? " rotate by -40" : " norotate") << "\n";
    };
    tics("x");
    tics("y");
    g << "plot ";
    bool first = true;
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      if (panel.series[s].points.empty()) continue;
      if (!first) g << ", \\\n     ";
      first = false;
      const std::string block = "$p" + std::to_string(p) + "s" + std::to_string(s);
      const ChartSeries& se = panel.series[s];
      ChartSeriesLook look;
      for (const ChartSeriesLook& l : style.looks)
        if (l.panel == p && l.series == se.name) look = l;
      if (!(look.point_size > 0 && look.point_size < 100))
        throw std::invalid_argument("chart panel '" + panel.title + "', series '" + se.name +
                                    "': point size outside (0, 100)");
      const char* with = look.style == ChartSeriesLook::Style::points ? "points"
                         : look.style == ChartSeriesLook::Style::lines ? "lines" : "linespoints";
      g << block << " using 1:2 with " << with << " linestyle " << s + 1;
      if (!look.color.empty()) g << " linecolor rgb \"" << clean_text(look.color) << "\"";
      if (look.point_type > 0) g << " pointtype " << look.point_type;
      if (look.style == ChartSeriesLook::Style::lines) g << " linewidth 2";
      g << " pointsize " << number(look.point_size) << " title \"" << clean_text(se.name) << "\", " << block
        << " using 1:2:3 with labels offset char 1.2,0.6 left notitle";
    }
    g << "\n";
  }
  g << "unset multiplot\nset output\n";
  return g.str();
}

namespace {
void write_chart(const Chart& chart, const std::filesystem::path& svg_path, ChartFormat format,
                 const ChartStyle& style) {
  // The picture, gnuplot's script and its log are temporaries registered for the interrupt
  // cleanup (raster/atomic_file.h), and gnuplot is registered as the child writing them: an
  // interrupt ends it and then removes all three, so none is left beside the chart.
  Temporary picture(svg_path);
  Temporary script_file(svg_path.string() + ".gp");
  Temporary log_file(svg_path.string() + ".log");
  {
    std::ofstream out(script_file.path(), std::ios::binary | std::ios::trunc);
    out << gnuplot_script(chart, picture.path(), format, style);
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + script_file.path().string() + ": " + std::strerror(errno));
  }
  // gnuplot's messages (stdout and stderr) go to a log that an error quotes.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_file.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  const std::string script_arg = script_file.path().string();
  char* argv[] = {const_cast<char*>("gnuplot"), const_cast<char*>(script_arg.c_str()), nullptr};
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw std::runtime_error("cannot run gnuplot to draw " + svg_path.string() + ": " +
                             std::strerror(rc) + " (install gnuplot-nox; build.sh does)");
  const int child = register_child_process(pid);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  unregister_child_process(child);
  std::string log;
  try {
    log = read_file(log_file.path());
  } catch (const std::exception&) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !std::filesystem::exists(picture.path()))
    throw std::runtime_error("gnuplot failed drawing " + svg_path.string() + ": " +
                             (log.empty() ? std::string("no message") : log));
  picture.commit();
}
}  // namespace

void write_chart_svg(const Chart& chart, const std::filesystem::path& svg_path, const ChartStyle& style) {
  write_chart(chart, svg_path, ChartFormat::svg, style);
}

void write_chart_png(const Chart& chart, const std::filesystem::path& png_path, const ChartStyle& style) {
  write_chart(chart, png_path, ChartFormat::png, style);
}

}  // namespace lfm
