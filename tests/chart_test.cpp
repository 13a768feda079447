// ref/base/chart.h: the gnuplot script holds exactly the given numbers, refuses what it cannot
// draw, cannot be broken by text, and write_chart_svg writes a complete SVG or nothing.
#include "ref/base/chart.h"
#include "ref/base/files.h"

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

namespace fs = std::filesystem;

namespace {

lfm::Chart two_panel_chart() {
  lfm::Chart c;
  c.title = "accuracy against cost";
  lfm::ChartPanel a{"left", "seconds", "PSNR (dB)", true, false, {}};
  a.series.push_back({"svd", {{0.25, 28.5, "K=1"}, {0.5, 30.125, "K=2"}}});
  a.series.push_back({"nmf", {{1.0 / 3.0, 28.0, "K=1"}}});
  lfm::ChartPanel b{"right", "passes", "PSNR (dB)", false, false, {}};
  b.series.push_back({"svd", {{6, 28.5, "K=1"}, {18, 30.125, "K=2"}}});
  c.panels = {a, b};
  return c;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

fs::path scratch_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string("lfm_chart_test_") + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("gnuplot_script: every point at round-trip precision, one block per series, one plot per panel") {
  const std::string g = lfm::gnuplot_script(two_panel_chart(), "/tmp/x.svg");
  CHECK(count(g, " << EOD\n") == 3);
  CHECK(count(g, "\nplot ") + (g.rfind("plot ", 0) == 0) == 2);
  CHECK(g.find("0.25 28.5 \"K=1\"\n") != std::string::npos);
  CHECK(g.find("0.5 30.125 \"K=2\"\n") != std::string::npos);
  CHECK(g.find("0.33333333333333331 28 \"K=1\"\n") != std::string::npos);  // 1/3 to 17 digits
  CHECK(g.find("set multiplot layout 1,2") != std::string::npos);
  CHECK(count(g, "\nset logscale x\n") == 1);
  CHECK(count(g, "\nunset logscale x\n") == 1);
  CHECK(g.find("set output '/tmp/x.svg'") != std::string::npos);
}

TEST_CASE("gnuplot_script: NaN, infinity, non-positive values on log axes and empty charts are refused by name") {
  lfm::Chart c = two_panel_chart();
  c.panels[0].series[1].points[0].y = std::numeric_limits<double>::quiet_NaN();
  try {
    lfm::gnuplot_script(c, "x.svg");
    FAIL("NaN accepted");
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    CHECK(m.find("panel 'left'") != std::string::npos);
    CHECK(m.find("series 'nmf'") != std::string::npos);
    CHECK(m.find("point 1: y") != std::string::npos);
  }
  c = two_panel_chart();
  c.panels[1].series[0].points[1].x = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(lfm::gnuplot_script(c, "x.svg"), std::invalid_argument);
  c = two_panel_chart();
  c.panels[0].series[0].points[0].x = 0;  // log x
  CHECK_THROWS_WITH_AS(lfm::gnuplot_script(c, "x.svg"), doctest::Contains("logarithmic"), std::invalid_argument);
  c = two_panel_chart();
  c.panels[1].series[0].points[0].x = 0;  // linear x: zero is fine
  CHECK_NOTHROW(lfm::gnuplot_script(c, "x.svg"));
  CHECK_THROWS_AS(lfm::gnuplot_script(lfm::Chart{}, "x.svg"), std::invalid_argument);
  c = two_panel_chart();
  c.panels[1].series[0].points.clear();
  CHECK_THROWS_WITH_AS(lfm::gnuplot_script(c, "x.svg"), doctest::Contains("no points"), std::invalid_argument);
  CHECK_THROWS_AS(lfm::gnuplot_script(two_panel_chart(), "bad\nname.svg"), std::invalid_argument);
}

TEST_CASE("gnuplot_script: quotes, backslashes, macros and newlines in text cannot reach the script") {
  lfm::Chart c = two_panel_chart();
  c.title = "a\" ; system('rm -rf /') ; \"";
  c.panels[0].series[0].name = "x\\\"@y\n";
  c.panels[0].series[0].points[0].label = "\"\nplot sin(x)";
  const std::string g = lfm::gnuplot_script(c, "/tmp/it's.svg");
  CHECK(g.find("system(") != std::string::npos);  // kept as text inside quotes ...
  CHECK(g.find("system('") == std::string::npos);  // ... with its quote replaced
  CHECK(g.find("\nplot sin") == std::string::npos);
  CHECK(g.find('\\') == g.find("\\\n"));  // the only backslashes end plot lines
  CHECK(g.find('@') == std::string::npos);
  CHECK(g.find("set output '/tmp/it''s.svg'") != std::string::npos);
}

TEST_CASE("write_chart_svg: gnuplot draws a complete SVG with every legend entry, a failure leaves nothing") {
  const fs::path dir = scratch_dir("svg");
  const fs::path out = dir / "chart.svg";
  lfm::write_chart_svg(two_panel_chart(), out);
  const std::string svg = lfm::read_file(out);
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(svg.find("</svg>") != std::string::npos);
  CHECK(svg.find("svd") != std::string::npos);
  CHECK(svg.find("nmf") != std::string::npos);
  CHECK(svg.find("accuracy against cost") != std::string::npos);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 1);  // the script, the log and the temporary SVG are gone

  // gnuplot missing: a clear error, and no output file.
  const char* old_path = std::getenv("PATH");
  const std::string saved = old_path ? old_path : "";
  setenv("PATH", (dir / "nothing-here").c_str(), 1);
  const fs::path missing = dir / "missing.svg";
  CHECK_THROWS_WITH_AS(lfm::write_chart_svg(two_panel_chart(), missing), doctest::Contains("gnuplot"),
                       std::runtime_error);
  setenv("PATH", saved.c_str(), 1);
  CHECK(!fs::exists(missing));
  fs::remove_all(dir);
}

TEST_CASE("series_named: one series per name, in first-seen order") {
  lfm::ChartPanel p;
  lfm::series_named(p, "svd").points.push_back({1, 2, "K=1"});
  lfm::series_named(p, "nmf").points.push_back({1, 3, "K=1"});
  lfm::series_named(p, "svd").points.push_back({2, 4, "K=2"});
  REQUIRE(p.series.size() == 2);
  CHECK(p.series[0].name == "svd");
  CHECK(p.series[0].points.size() == 2);
  CHECK(p.series[0].points[1].label == "K=2");
  CHECK(p.series[1].name == "nmf");
  CHECK(p.series[1].points.size() == 1);
}
