// View interpolation inside the hull (view_resampling.h ViewInterpolation): the quadratic
// moving least-squares fit (`mls`) against the paper's linear Delaunay blend: what it
// reproduces exactly, how much closer it follows a specular lobe, where it leaves the Delaunay
// blend in place, and the resampled light field it makes (file version 2, checked, the same
// bytes whatever the thread count).
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/check.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/case.h"
#include "temp_dir.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <set>

namespace {

namespace fs = std::filesystem;

// n view-map points: the (x, y) of Fibonacci-sphere directions with z > zmin (a camera rig
// seen from a surface point), optionally with some dropped at random (occluded views).
std::vector<Eigen::Vector2d> rig_points(int n, double zmin, int drop_percent, std::uint64_t seed) {
  std::vector<Eigen::Vector2d> p;
  std::mt19937_64 g(seed);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
    const bool dropped = static_cast<int>(g() % 100) < drop_percent;
    if (z > zmin && !dropped) p.push_back({r * std::cos(golden * i), r * std::sin(golden * i)});
  }
  return p;
}

std::vector<int> slots(std::size_t n) {
  std::vector<int> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<int>(i);
  return v;
}

// A Blinn-Phong lobe in the view direction (x, y, sqrt(1 - x^2 - y^2)), light fixed.
double lobe(const Eigen::Vector2d& p, double shininess) {
  const Eigen::Vector3d l = Eigen::Vector3d(0.5, 0.2, 0.85).normalized();
  const Eigen::Vector3d v(p.x(), p.y(), std::sqrt(std::max(0.0, 1 - p.squaredNorm())));
  return std::pow(std::max(0.0, (l + v).normalized().z()), shininess);
}

// RMS over the cells inside the hull of (blend value - f at the cell centre).
template <class F>
double rms_inside(const lfm::ViewMap& m, F&& f) {
  std::vector<double> values;
  for (const auto& p : m.points) values.push_back(f(p));
  double se = 0;
  int n = 0;
  for (std::size_t c = 0; c < m.cells.size(); ++c) {
    const Eigen::Vector2d centre = lfm::view_cell_center(m.cells[c], m.resolution);
    if (m.blends[c].size() == 3 && m.blends[c].weight[2] == 0 && m.blends[c].slot[2] == m.blends[c].slot[0])
      continue;  // the outside-hull rule's segment blend
    const double d = lfm::blend_value(m.blends[c], values) - f(centre);
    se += d * d;
    ++n;
  }
  REQUIRE(n > 0);
  return std::sqrt(se / n);
}

}  // namespace

TEST_CASE("mls reproduces quadratics exactly inside the hull, with weights summing to 1") {
  const std::vector<Eigen::Vector2d> pts = rig_points(300, 0.15, 0, 1);
  REQUIRE(pts.size() > 100);
  const lfm::ViewMap m = lfm::build_view_map(slots(pts.size()), pts, 16, lfm::ViewInterpolation::mls);
  const lfm::ViewMap d = lfm::build_view_map(slots(pts.size()), pts, 16, lfm::ViewInterpolation::delaunay);
  CHECK(m.fallback == lfm::ViewMapFallback::delaunay);
  CHECK(m.cells_inside_hull == d.cells_inside_hull);
  CHECK(m.cells_mls > 0.9 * m.cells_inside_hull);
  CHECK(d.cells_mls == 0);
  auto quad = [](const Eigen::Vector2d& p) {
    return 0.3 - 0.7 * p.x() + 0.2 * p.y() + 1.1 * p.x() * p.x() - 0.4 * p.x() * p.y() + 0.9 * p.y() * p.y();
  };
  std::vector<double> values;
  for (const auto& p : pts) values.push_back(quad(p));
  int mls_cells = 0;
  for (std::size_t c = 0; c < m.cells.size(); ++c) {
    const lfm::CellBlend& b = m.blends[c];
    double sum = 0;
    for (double w : b.weight) sum += w;
    CHECK(sum == doctest::Approx(1).epsilon(1e-13));
    if (b.size() != lfm::kMlsNeighbours) {
      // Not fitted: exactly the Delaunay (or outside-hull) blend of the same cell.
      CHECK(b.slot == d.blends[c].slot);
      CHECK(b.weight == d.blends[c].weight);
      continue;
    }
    ++mls_cells;
    CHECK(std::set<int>(b.slot.begin(), b.slot.end()).size() == b.slot.size());
    const Eigen::Vector2d centre = lfm::view_cell_center(m.cells[c], 16);
    CHECK(lfm::blend_value(b, values) == doctest::Approx(quad(centre)).epsilon(1e-9));
    // A Delaunay blend is exact only for linear functions: the quadratic shows the difference.
  }
  CHECK(mls_cells == m.cells_mls);
  // The outside-hull cells keep the outside-hull rule.
  CHECK(m.cells_outside_hull == d.cells_outside_hull);
}

TEST_CASE("mls follows a specular lobe between views far closer than the linear blend") {
  // 300 cameras on a sphere, a Blinn-Phong lobe of exponent 40 (the bunny's), with and without
  // a third of the views occluded (then about half the error; a third with every view). The
  // README measures +7 dB of highlights on the bunny.
  for (int drop : {0, 33}) {
    CAPTURE(drop);
    const std::vector<Eigen::Vector2d> pts = rig_points(300, 0.15, drop, 7);
    for (int n : {16, 32}) {
      CAPTURE(n);
      const lfm::ViewMap m = lfm::build_view_map(slots(pts.size()), pts, n, lfm::ViewInterpolation::mls);
      const lfm::ViewMap d = lfm::build_view_map(slots(pts.size()), pts, n, lfm::ViewInterpolation::delaunay);
      const auto f = [](const Eigen::Vector2d& p) { return lobe(p, 40); };
      const double e_mls = rms_inside(m, f), e_lin = rms_inside(d, f);
      CHECK(e_mls < 0.6 * e_lin);
      MESSAGE("lobe rms: mls " << e_mls << ", delaunay " << e_lin);
    }
  }
}

TEST_CASE("mls keeps the Delaunay blend where a fit is ill-posed or has too few views") {
  SUBCASE("fewer distinct views than kMlsNeighbours: the Delaunay map, blend for blend") {
    std::vector<Eigen::Vector2d> pts = rig_points(24, 0.15, 0, 3);
    REQUIRE(pts.size() < static_cast<std::size_t>(lfm::kMlsNeighbours));
    REQUIRE(pts.size() >= 3);
    const lfm::ViewMap m = lfm::build_view_map(slots(pts.size()), pts, 16, lfm::ViewInterpolation::mls);
    const lfm::ViewMap d = lfm::build_view_map(slots(pts.size()), pts, 16);
    CHECK(m.cells_mls == 0);
    REQUIRE(m.blends.size() == d.blends.size());
    for (std::size_t c = 0; c < m.blends.size(); ++c) CHECK(m.blends[c].weight == d.blends[c].weight);
  }
  SUBCASE("views on a line and two beside it: cells near the line cannot fit a quadratic") {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 14; ++i) pts.push_back({-0.65 + 0.1 * i, 0.0});
    pts.push_back({0.0, 0.5});
    pts.push_back({0.05, -0.5});
    const lfm::ViewMap m = lfm::build_view_map(slots(pts.size()), pts, 16, lfm::ViewInterpolation::mls);
    CHECK(m.fallback == lfm::ViewMapFallback::delaunay);
    CHECK(m.cells_mls < m.cells_inside_hull);
    // Every blend, fitted or not, is bounded: constants stay exact, and data in [0, 1] gives
    // values within kMlsMaxWeightSum.
    std::mt19937_64 g(5);
    std::vector<double> ones(pts.size(), 1.0), noise(pts.size());
    for (double& x : noise) x = static_cast<double>(g() >> 11) * 0x1.0p-53;
    for (const lfm::CellBlend& b : m.blends) {
      CHECK(lfm::blend_value(b, ones) == doctest::Approx(1).epsilon(1e-12));
      CHECK(std::abs(lfm::blend_value(b, noise)) <= lfm::kMlsMaxWeightSum);
      double l1 = 0;
      for (double w : b.weight) l1 += std::abs(w);
      CHECK(l1 <= lfm::kMlsMaxWeightSum * (1 + 1e-12));
    }
  }
  CHECK(lfm::view_interpolation_from_string("mls") == lfm::ViewInterpolation::mls);
  CHECK(lfm::to_string(lfm::ViewInterpolation::delaunay) == "delaunay");
  CHECK_THROWS_WITH(lfm::view_interpolation_from_string("cubic"), doctest::Contains("delaunay or mls"));
}

TEST_CASE("a resampled light field with mls: version 2 on file, read back, checked, the same whatever the threads") {
  // The single triangle with 48 cameras on its hemisphere (8 in the case: too few views per
  // map for a fit).
  lfm::Case c = lfm::read_case(std::string(LFM_SOURCE_DIR) + "/cases/single-triangle.json");
  c.rig.count = 48;
  const TempDir dir("view_interpolation");
  const lfm::PipelineInput in = lfm::capture_case(c, dir.path / "capture", 2, false);
  lfm::ResampleOptions o;
  o.view_resolution = 8;
  o.view_interpolation = lfm::ViewInterpolation::mls;
  std::vector<std::string> bytes;
  for (int threads : {1, 2}) {
    o.threads = threads;
    const lfm::ResampledLightField lf = lfm::resample_input(in, o);
    int fitted = 0;
    for (const lfm::ViewMap& m : lf.view_maps) fitted += m.cells_mls;
    CHECK(fitted > 0);
    const fs::path out = dir.path / ("out" + std::to_string(threads));
    lfm::write_resample_outputs(lf, out, false, threads);
    bytes.push_back(slurp((out / lfm::kResampledFile).string()));
    const lfm::CheckReport r = lfm::CheckResampling(out);
    CHECK_MESSAGE(r.ok, r.summary());
  }
  CHECK(bytes[0] == bytes[1]);
  CHECK(bytes[0].rfind("lfm-resampled 2\n", 0) == 0);
  CHECK(bytes[0].find("\nview_interpolation mls\n") != std::string::npos);
  const lfm::ResampledLightField back = lfm::read_resampled(dir.path / "out1" / lfm::kResampledFile);
  CHECK(back.view_interpolation == lfm::ViewInterpolation::mls);
  lfm::write_resampled(back, dir.path / "again.lfr");
  CHECK(slurp((dir.path / "again.lfr").string()) == bytes[0]);
  // A damaged header or blend is refused, naming what is wrong.
  std::string bad_header = bytes[0];
  bad_header.replace(bad_header.find("view_interpolation mls"), 22, "view_interpolation cub");
  spit(dir.path / "bad_header.lfr", bad_header);
  CHECK_THROWS_WITH(lfm::read_resampled(dir.path / "bad_header.lfr"), doctest::Contains("delaunay or mls"));
  std::string cut = bytes[0].substr(0, bytes[0].size() - 100);
  spit(dir.path / "cut.lfr", cut);
  CHECK_THROWS_WITH(lfm::read_resampled(dir.path / "cut.lfr"), doctest::Contains("view map 2"));
  // Delaunay writes version 1, byte for byte the format before interpolation was a choice.
  o.view_interpolation = lfm::ViewInterpolation::delaunay;
  const lfm::ResampledLightField lin = lfm::resample_input(in, o);
  lfm::write_resampled(lin, dir.path / "lin.lfr");
  const std::string lin_bytes = slurp((dir.path / "lin.lfr").string());
  CHECK(lin_bytes.rfind("lfm-resampled 1\n", 0) == 0);
  CHECK(lin_bytes.find("view_interpolation") == std::string::npos);
  // The checker refuses MLS blends in a light field that says delaunay, and a fitted blend
  // whose weights no longer sum to 1.
  lfm::ResampledLightField mixed = back;
  mixed.view_interpolation = lfm::ViewInterpolation::delaunay;
  CHECK(lfm::check_light_field(back).ok);
  CHECK_FALSE(lfm::check_light_field(mixed).ok);
  lfm::ResampledLightField off = back;
  bool damaged = false;
  for (lfm::ViewMap& m : off.view_maps)
    for (lfm::CellBlend& b : m.blends)
      if (!damaged && b.size() == lfm::kMlsNeighbours) {
        b.weight[3] += 0.01;
        damaged = true;
      }
  REQUIRE(damaged);
  CHECK_FALSE(lfm::check_light_field(off).ok);
}
