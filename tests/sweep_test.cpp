// lfm sweep on the cube (ref/studies/sweep.h): the rows, the resume (nothing recomputed, a
// deleted row recomputed to the same values), CSV and JSON agreeing; fragments per frame
// (ref/render/frame_stats.h); the Pareto front and knee; and `lfm chart`'s files being real
// charts (ref/studies/sweep_chart.h: PNGs of the stated size with many colours, SVGs naming
// every series).
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/render/frame_stats.h"
#include "ref/studies/sweep.h"
#include "ref/studies/sweep_chart.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace {

const std::string kCube = std::string(LFM_SOURCE_DIR) + "/cases/cube.json";
// A row cut from a larger factorization (svd, power) against a direct run at its rank: the
// factors agree to the solver's tolerance, far below what an 8-bit atlas resolves.
constexpr double kTruncatedRelError = 1e-6;
constexpr double kTruncatedPsnrDb = 0.01;

lfm::SweepOptions cube_options() {
  lfm::SweepOptions o;
  o.methods = {"svd", "power"};
  o.ranks = {1, 2};
  o.view_resolutions = {8};
  o.threads = 2;
  o.stability = false;
  o.captured = 2;
  return o;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The CSV with the time columns blanked: what must not change between runs.
std::string without_times(const std::string& csv) {
  const std::vector<std::string> cols = lfm::sweep_columns();
  std::set<std::size_t> time;
  for (const std::string& t : lfm::sweep_time_columns())
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == t) time.insert(i);
  std::string out;
  for (const std::string& line : lines_of(csv)) {
    std::istringstream in(line);
    std::size_t i = 0;
    for (std::string f; std::getline(in, f, ','); ++i) out += (time.count(i) ? std::string("T") : f) + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("sweep on the cube: rows, resume, CSV and JSON agree") {
  TempDir dir("sweep");
  const lfm::SweepOptions o = cube_options();
  const lfm::SweepResult r = lfm::run_sweep(kCube, o, dir.path);
  REQUIRE(r.rows.size() == 4);
  CHECK(r.computed == 4);
  CHECK(r.reused == 0);
  const std::vector<std::string> keys = {"svd/fixed/0/1/8/", "svd/fixed/0/2/8/", "power/fixed/0/1/8/",
                                         "power/fixed/0/2/8/"};
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const lfm::SweepRow& row = r.rows[i];
    CHECK(row.setting.key().rfind(keys[i], 0) == 0);
    CHECK(row.bundle_bytes == row.surface_bytes + row.view_bytes + row.manifest_bytes);
    CHECK(row.surface_bytes > 0);
    CHECK(row.view_bytes > 0);
    CHECK(row.manifest_bytes > 0);
    CHECK(row.term_passes > 0);
    // Every covered pixel is drawn by every term pass of a fixed-rank bundle.
    CHECK(row.fragments_per_frame > 0);
    CHECK(row.frame_ms > 0);
    CHECK(row.psnr_interior > 15);  // the cube's held-out view: eval_test.cpp measures 20-24 dB
    CHECK(row.psnr_interior < 999);
    CHECK(row.psnr_captured > 15);
    CHECK(std::isfinite(row.psnr_highlights));
    CHECK(row.rel_error > 0);
    CHECK(row.mean_rank == doctest::Approx(row.setting.rank));
    // The Eckart-Young bound holds (svd from its factors; power shares svd's): rel_error >= bound
    // up to the float factors' rounding.
    REQUIRE(row.ey_bound >= 0);
    CHECK(row.ey_bound <= row.rel_error * (1 + 1e-4) + 1e-6);
    CHECK(row.bound_source == (row.setting.method == "svd" ? "svd factors" : "svd row"));
    // svd and power: K = 1 is cut from the group's K = 2 factorization (sweep.h).
    CHECK(row.factor_source == (row.setting.rank == 2 ? "direct" : "truncated from K=2"));
  }
  // Higher rank, more passes and more fragments, and no worse.
  CHECK(r.rows[1].term_passes > r.rows[0].term_passes);
  CHECK(r.rows[1].fragments_per_frame > r.rows[0].fragments_per_frame);
  CHECK(r.rows[1].rel_error < r.rows[0].rel_error);
  // No scratch left behind, no bundles kept.
  for (const auto& e : fs::directory_iterator(dir.path)) {
    const std::string n = e.path().filename().string();
    CHECK_MESSAGE((n == "sweep.csv" || n == "sweep.json"), n);
  }

  {  // the truncated K = 1 rows score as a direct K = 1 run does
    TempDir direct_dir("sweep-direct");
    lfm::SweepOptions d = o;
    d.ranks = {1};
    d.target_errors = {0.5};  // at most 1 term per owner: cut from the K = 1 factorization
    d.max_rank = 1;
    const lfm::SweepResult dr = lfm::run_sweep(kCube, d, direct_dir.path);
    REQUIRE(dr.rows.size() == 4);  // svd K=1, svd e<=0.5, power K=1, power e<=0.5
    for (int m = 0; m < 2; ++m) {
      const lfm::SweepRow& cut = r.rows[2 * m];
      const lfm::SweepRow& direct = dr.rows[2 * m];
      const lfm::SweepRow& target = dr.rows[2 * m + 1];
      REQUIRE(direct.setting.key() == cut.setting.key());
      CHECK(direct.factor_source == "direct");
      CHECK(std::abs(cut.rel_error - direct.rel_error) <= kTruncatedRelError);
      CHECK(std::abs(cut.psnr_interior - direct.psnr_interior) <= kTruncatedPsnrDb);
      CHECK(std::abs(cut.psnr_all - direct.psnr_all) <= kTruncatedPsnrDb);
      CHECK(std::abs(cut.psnr_captured - direct.psnr_captured) <= kTruncatedPsnrDb);
      CHECK(target.setting.target == "rel_error");
      CHECK(target.factor_source == "truncated from K=1");
      CHECK(target.mean_rank <= 1);
    }
  }

  const std::string csv1 = slurp(dir.path / "sweep.csv");
  // CSV and JSON agree, value by value.
  const nlohmann::json j = nlohmann::json::parse(slurp(dir.path / "sweep.json"));
  const std::vector<lfm::SweepRow> parsed = lfm::read_sweep_csv(dir.path / "sweep.csv");
  REQUIRE(parsed.size() == j["rows"].size());
  for (std::size_t i = 0; i < parsed.size(); ++i) CHECK(lfm::sweep_row_json(parsed[i]) == j["rows"][i]);
  CHECK(j["columns"].size() == lfm::sweep_columns().size());
  CHECK(j["pareto"]["bytes"]["front"].size() >= 1);

  {  // a rerun computes nothing and writes the same file
    const lfm::SweepResult again = lfm::run_sweep(kCube, o, dir.path);
    CHECK(again.computed == 0);
    CHECK(again.reused == 4);
    CHECK(slurp(dir.path / "sweep.csv") == csv1);
  }
  {  // lfm sweep --recommend on the finished folder: nothing recomputed, the cheapest row that
     // reaches the target recommended, and the JSON is sweep.json's plus "recommendation" only
    const std::string grid = "sweep '" + kCube + "' --out '" + dir.path.string() +
                             "' --methods svd,power --ranks 1,2 --view-res 8 --captured 2 --no-stability --threads 2";
    // A target between the cheapest row's interior PSNR and the best: the cheapest is excluded.
    long cheapest = 0, best = 0;
    for (std::size_t i = 0; i < r.rows.size(); ++i) {
      if (r.rows[i].bundle_bytes < r.rows[cheapest].bundle_bytes) cheapest = static_cast<long>(i);
      if (r.rows[i].psnr_interior > r.rows[best].psnr_interior) best = static_cast<long>(i);
    }
    REQUIRE(r.rows[best].psnr_interior > r.rows[cheapest].psnr_interior);
    const double target = (r.rows[best].psnr_interior + r.rows[cheapest].psnr_interior) / 2;
    long expected = -1;
    for (std::size_t i = 0; i < r.rows.size(); ++i)
      if (r.rows[i].psnr_interior >= target && (expected < 0 || r.rows[i].bundle_bytes < r.rows[expected].bundle_bytes))
        expected = static_cast<long>(i);
    REQUIRE(expected >= 0);
    char arg[64];
    std::snprintf(arg, sizeof arg, " --recommend %.6f", target);
    TempDir io("sweep-cli");
    const std::string out = io.file("out.json");
    REQUIRE(std::system((std::string(LFM_EXE) + " " + grid + arg + " --json > '" + out + "'").c_str()) == 0);
    nlohmann::json j = nlohmann::json::parse(slurp(out));
    CHECK(j["computed"] == 0);
    REQUIRE(j.contains("recommendation"));
    const nlohmann::json rec = j["recommendation"];
    CHECK(rec["reached"] == true);
    CHECK(rec["setting"]["key"] == r.rows[expected].setting.key());
    CHECK(rec["setting"]["psnr_interior"].get<double>() >= target);
    j.erase("recommendation");
    CHECK(j == nlohmann::json::parse(slurp(dir.path / "sweep.json")));
    CHECK_FALSE(nlohmann::json::parse(slurp(dir.path / "sweep.json")).contains("recommendation"));
    REQUIRE(std::system((std::string(LFM_EXE) + " " + grid + " --json > '" + out + "'").c_str()) == 0);
    CHECK_FALSE(nlohmann::json::parse(slurp(out)).contains("recommendation"));
    REQUIRE(std::system((std::string(LFM_EXE) + " " + grid + arg + " > '" + out + "'").c_str()) == 0);
    const std::string text = slurp(out);
    CHECK(text.find("Recommended for interior PSNR >= ") != std::string::npos);
    CHECK(text.find(r.rows[expected].setting.label()) != std::string::npos);
    // The options it prints are lfm process's own: they make a bundle.
    const std::string options = rec["process_options"].get<std::string>();
    CHECK(std::system((std::string(LFM_EXE) + " process '" + kCube + "' --out '" + io.file("bundle") + "' " +
                       options + " --threads 2 > /dev/null").c_str()) == 0);
    CHECK(fs::exists(io.path / "bundle" / "manifest.json"));
    CHECK(slurp(dir.path / "sweep.csv") == csv1);
  }
  {  // an interrupted sweep (its last row lost) computes that row again, the same
    std::vector<std::string> lines = lines_of(csv1);
    lines.pop_back();
    std::string cut;
    for (const std::string& l : lines) cut += l + "\n";
    spit(dir.path / "sweep.csv", cut);
    const lfm::SweepResult again = lfm::run_sweep(kCube, o, dir.path);
    CHECK(again.computed == 1);
    CHECK(again.reused == 3);
    CHECK(without_times(slurp(dir.path / "sweep.csv")) == without_times(csv1));
  }
  {  // a larger grid keeps the rows it has
    lfm::SweepOptions more = o;
    more.ranks = {1, 2, 3};
    more.methods = {"svd"};
    const lfm::SweepResult again = lfm::run_sweep(kCube, more, dir.path);
    CHECK(again.computed == 1);
    CHECK(again.rows.size() == 5);  // svd K=1..3, then the power rows outside the grid
  }
  {  // a damaged file is refused, naming it
    spit(dir.path / "sweep.csv", "method,rank\nsvd,1\n");
    CHECK_THROWS_WITH(lfm::run_sweep(kCube, o, dir.path),
                      doctest::Contains("sweep.csv: line 1: not a sweep.csv header"));
  }
}

TEST_CASE("sweep options are checked, naming the option") {
  lfm::SweepOptions o = cube_options();
  o.view_resolutions = {7};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--view-res"));
  o = cube_options();
  o.methods = {"qr"};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--methods"));
  o = cube_options();
  o.ranks = {1, 1};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("twice"));
  o = cube_options();
  o.target_errors = {1.5};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--target-errors"));
  o = cube_options();
  o.view_interpolations = {};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--view-interp"));
  o = cube_options();
  o.view_interpolations = {lfm::ViewInterpolation::delaunay, lfm::ViewInterpolation::mls};
  CHECK_NOTHROW(lfm::check_sweep_options(o));  // two interpolations: distinct settings
}

TEST_CASE("sweep.csv keeps the view interpolation, and reads the version before the column as delaunay") {
  lfm::SweepRow a, b;
  a.setting.method = b.setting.method = "svd";
  a.setting.rank = b.setting.rank = 3;
  a.setting.view_resolution = b.setting.view_resolution = lfm::kViewResolutionAuto;
  a.setting.sizes = b.setting.sizes = {8, 16};
  b.setting.view_interpolation = lfm::ViewInterpolation::mls;
  CHECK(a.setting.key() != b.setting.key());
  CHECK(b.setting.label().find("mls") != std::string::npos);
  const TempDir dir("sweep_interp");
  spit(dir.path / "sweep.csv", lfm::sweep_csv({a, b}));
  const std::vector<lfm::SweepRow> back = lfm::read_sweep_csv(dir.path / "sweep.csv");
  REQUIRE(back.size() == 2);
  CHECK(back[0].setting.view_interpolation == lfm::ViewInterpolation::delaunay);
  CHECK(back[1].setting.view_interpolation == lfm::ViewInterpolation::mls);
  CHECK(back[1].setting.key() == b.setting.key());
  // The same file without the view_interp column (how sweeps before it wrote sweep.csv, also
  // without the compression columns that came after it).
  std::istringstream in(lfm::sweep_csv({a}));
  std::string header, row, old;
  std::getline(in, header);
  std::getline(in, row);
  auto drop_field = [](const std::string& line, std::size_t field) {
    std::vector<std::string> parts;
    std::stringstream ss(line);
    for (std::string p; std::getline(ss, p, ',');) parts.push_back(p);
    parts.erase(parts.begin() + static_cast<std::ptrdiff_t>(field));
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? "," : "") + parts[i];
    return out;
  };
  const std::vector<std::string> cols = lfm::sweep_columns();
  const std::size_t at = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "view_interp") - cols.begin());
  REQUIRE(at < cols.size());
  const std::size_t compression = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "compression") - cols.begin());
  REQUIRE(compression < cols.size());
  auto uncompressed = [&](const std::string& line) {
    std::size_t cut = 0;
    for (std::size_t k = 0; k < compression; ++k) cut = line.find(',', cut) + 1;
    return line.substr(0, cut - 1);
  };
  spit(dir.path / "old.csv", drop_field(uncompressed(header), at) + "\n" + drop_field(uncompressed(row), at) + "\n");
  const std::vector<lfm::SweepRow> legacy = lfm::read_sweep_csv(dir.path / "old.csv");
  REQUIRE(legacy.size() == 1);
  CHECK(legacy[0].setting.view_interpolation == lfm::ViewInterpolation::delaunay);
  CHECK(legacy[0].setting.key() == a.setting.key());
  // A header that is neither version is refused, naming the file.
  spit(dir.path / "bad.csv", "method,rank\n");
  CHECK_THROWS_WITH(lfm::read_sweep_csv(dir.path / "bad.csv"), doctest::Contains("bad.csv"));
}

TEST_CASE("frame_stats counts each pass from its own triangle list") {
  lfm::raster::DrawList L;
  L.width = 4;
  L.height = 1;
  L.triangles = {{0, 1, 2}, {0, 1, 2}, {0, 1, 2}};
  lfm::raster::Pass depth;
  depth.depth = lfm::raster::DepthMode::less_write;
  depth.triangles = {0, 1, 2};
  lfm::raster::Pass all = depth, some = depth;
  all.depth = some.depth = lfm::raster::DepthMode::equal;
  some.triangles = {2};  // an adaptive-rank term drawn for triangle 2 only
  L.passes = {depth, all, all, some};
  const std::vector<std::int32_t> visible = {-1, 0, 2, 2};
  const lfm::FrameStats s = lfm::frame_stats(L, visible);
  CHECK(s.covered_pixels == 3);
  CHECK(s.term_passes == 3);
  CHECK(s.fragments == 3 + 3 + 2);
  CHECK_THROWS_AS(lfm::frame_stats(L, {5}), std::invalid_argument);
}

namespace {
lfm::SweepRow synthetic_row(const std::string& method, int rank, int n, long long bytes, double ms, double psnr) {
  lfm::SweepRow r;
  r.setting.method = method;
  r.setting.rank = rank;
  r.setting.view_resolution = n;
  r.setting.sizes = {8, 16};
  r.bundle_bytes = bytes;
  r.surface_bytes = bytes;
  r.frame_ms = ms;
  r.psnr_interior = r.psnr_all = psnr;
  return r;
}
std::vector<lfm::SweepRow> synthetic_rows() {
  return {synthetic_row("svd", 1, 16, 1000, 1.0, 30), synthetic_row("svd", 2, 16, 2000, 2.0, 34),
          synthetic_row("svd", 3, 16, 3000, 3.0, 35), synthetic_row("svd", 4, 16, 4000, 4.0, 35.5),
          synthetic_row("nmf", 1, 16, 1500, 0.5, 29), synthetic_row("nmf", 2, 16, 2500, 2.5, 33)};
}
}  // namespace

TEST_CASE("Pareto front and knee") {
  const std::vector<lfm::SweepRow> rows = synthetic_rows();
  const lfm::ParetoFront f = lfm::pareto_front(rows, lfm::SweepCost::bytes);
  // nmf K=1 (1500 bytes, 29 dB) and nmf K=2 are beaten by svd K=1 and svd K=2.
  REQUIRE(f.rows == std::vector<std::size_t>{0, 1, 2, 3});
  // Mean slope (35.5 - 30) / 3000 = 1.83 dB per 1000 bytes; the steps gain 4, 1 and 0.5 per
  // 1000: the third is the first below half the mean (0.92), so the knee is svd K=3.
  CHECK(f.knee == 2);
  const lfm::ParetoFront t = lfm::pareto_front(rows, lfm::SweepCost::frame_time);
  CHECK(t.rows.front() == 4);  // nmf K=1 is the fastest
}

TEST_CASE("the recommendation: the cheapest setting reaching the target, else the knee") {
  std::vector<lfm::SweepRow> rows = synthetic_rows();
  {  // 33 dB: svd K=2 (2000 bytes, 34 dB) is the cheapest of the four that reach it; nmf K=2
     // (2500 bytes, 33 dB) reaches it too but costs more.
    const lfm::SweepRecommendation r = lfm::recommend_setting(rows, 33);
    CHECK(r.reached);
    CHECK(r.row == 1);
    CHECK(r.reaching == 4);
    CHECK(r.best == 3);
    const std::string text = lfm::recommendation_text(rows, r);
    CHECK(text.find("Recommended for interior PSNR >= 33.00 dB: svd K=2 N=16") != std::string::npos);
    CHECK(text.find("2000 bundle bytes") != std::string::npos);
    CHECK(text.find("--method svd --rank 2 --view-res 16") != std::string::npos);
    const nlohmann::json j = lfm::recommendation_json(rows, r);
    CHECK(j["reached"] == true);
    CHECK(j["choice"] == "cheapest reaching the target");
    CHECK(j["setting"] == lfm::sweep_row_json(rows[1]));
  }
  {  // exactly a row's PSNR reaches it; at equal bytes the higher PSNR wins
    CHECK(lfm::recommend_setting(rows, 30).row == 0);
    rows.push_back(synthetic_row("power", 1, 16, 1000, 1.0, 31));
    CHECK(lfm::recommend_setting(rows, 30).row == 6);
    rows.pop_back();
  }
  {  // beyond every row: the knee of the bytes front (svd K=3, "Pareto front and knee")
    const lfm::SweepRecommendation r = lfm::recommend_setting(rows, 40);
    CHECK_FALSE(r.reached);
    CHECK(r.reaching == 0);
    CHECK(r.row == 2);
    CHECK(lfm::recommendation_text(rows, r).find("No setting reaches interior PSNR 40.00 dB (the best, svd K=4 N=16 S=8-16, "
                                                 "reaches 35.50 dB); the knee of the bytes front instead: svd K=3 N=16 S=8-16") !=
          std::string::npos);
    CHECK(lfm::recommendation_json(rows, r)["choice"] == "knee of the bytes front");
  }
  {  // no rows: nothing to recommend, said so
    const lfm::SweepRecommendation r = lfm::recommend_setting({}, 30);
    CHECK(r.row == -1);
    CHECK(lfm::recommendation_json({}, r)["setting"].is_null());
  }
}

TEST_CASE("lfm chart writes real charts") {
  TempDir dir("chart");
  std::vector<lfm::SweepRow> rows = synthetic_rows();
  lfm::SweepRow target = synthetic_row("svd", 4, 16, 2600, 2.2, 34.5);
  target.setting.target = "rel_error";
  target.setting.target_value = 0.02;
  rows.push_back(target);
  spit(dir.path / "sweep.csv", lfm::sweep_csv(rows));
  const nlohmann::json stability = {
      {"results",
       {{{"family", "noise"}, {"case", "noise=0"}, {"method", "svd"}, {"solver", "fast"}, {"rank", 1}, {"status", "converges"}},
        {{"family", "noise"}, {"case", "noise=0"}, {"method", "power"}, {"solver", ""}, {"rank", 1}, {"status", "not_converged"}},
        {{"family", "zero"}, {"case", "zero_matrix"}, {"method", "nmf"}, {"solver", "mu"}, {"rank", 4}, {"status", "fails"}}}}};
  spit(dir.path / "stability.json", stability.dump());
  const lfm::ChartFiles f = lfm::write_sweep_charts(dir.path);
  CHECK(f.files.size() == 10);  // five charts, SVG and PNG
  for (const char* name : {"pareto_frame_time", "pareto_bytes", "psnr_rank", "adaptive", "stability"}) {
    const fs::path png = dir.path / (std::string(name) + ".png");
    REQUIRE(fs::exists(png));
    const lfm::Image img = lfm::read_image(png.string());
    const bool stab = std::string(name) == "stability";
    CHECK(img.width == (stab ? 1300 : 900));
    CHECK(img.height == (stab ? 640 : 600));
    std::set<std::uint32_t> colours;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        std::uint32_t c = 0;
        for (int ch = 0; ch < std::min(3, img.channels); ++ch)
          c = c * 256 + static_cast<std::uint32_t>(std::lround(img.at(x, y, ch) * 255));
        colours.insert(c);
      }
    CHECK_MESSAGE(colours.size() > 16, name, ": ", colours.size(), " colours");
    const std::string svg = slurp(dir.path / (std::string(name) + ".svg"));
    CHECK(svg.find("<svg") != std::string::npos);
    if (std::string(name).rfind("pareto", 0) == 0)
      for (const char* series : {"svd", "nmf", "Pareto front", "knee", "svd K=2 N=16"})
        CHECK_MESSAGE(svg.find(series) != std::string::npos, name, " lacks ", series);
    if (std::string(name) == "psnr_rank")
      for (const char* series : {"svd N=16", "nmf N=16"}) CHECK(svg.find(series) != std::string::npos);
    if (std::string(name) == "adaptive")
      for (const char* series : {"svd fixed K N=16", "svd target N=16"}) CHECK(svg.find(series) != std::string::npos);
    if (stab)
      for (const char* series : {"converges", "not_converged", "fails", "zero: zero_matrix", "nmf/mu K=4"})
        CHECK(svg.find(series) != std::string::npos);
  }
}
