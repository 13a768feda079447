// View resampling (view_resampling.h): grid, Delaunay blend, outside-hull rule and fallbacks.
#include "ref/resampling/view_resampling.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace {

// Uniform double in [0, 1) from the top 53 bits of a raw draw (no std::uniform_*).
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// Random points in the unit disk (rejection), as view-map points of views 0..n-1.
std::vector<Eigen::Vector2d> disk_points(std::mt19937_64& g, int n, double radius) {
  std::vector<Eigen::Vector2d> p;
  while (static_cast<int>(p.size()) < n) {
    const Eigen::Vector2d q(2 * unit(g) - 1, 2 * unit(g) - 1);
    if (q.norm() <= 1) p.push_back(radius * q);
  }
  return p;
}

std::vector<int> iota_views(int n) {
  std::vector<int> v(n);
  for (int i = 0; i < n; ++i) v[i] = 3 * i + 1;  // any ascending view indices
  return v;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Convex hull, counter-clockwise, by the monotone chain (Andrew 1979), written independently of
// the code under test.
std::vector<Eigen::Vector2d> hull_of(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// Signed distance-like test: inside (or on) the CCW hull with margin `eps`.
bool strictly_inside(const std::vector<Eigen::Vector2d>& h, const Eigen::Vector2d& c, double eps) {
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Eigen::Vector2d e = h[(i + 1) % h.size()] - h[i];
    if (cross(e, c - h[i]) / e.norm() < eps) return false;
  }
  return true;
}

Eigen::Vector2d nearest_on_hull(const std::vector<Eigen::Vector2d>& h, const Eigen::Vector2d& c) {
  Eigen::Vector2d best = h[0];
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Eigen::Vector2d a = h[i], b = h[(i + 1) % h.size()];
    const double s = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d q = a + s * (b - a);
    if ((q - c).norm() < (best - c).norm()) best = q;
  }
  return best;
}

std::vector<double> values_at(const std::vector<Eigen::Vector2d>& p, double a, double b, double c) {
  std::vector<double> v;
  for (const auto& q : p) v.push_back(a + b * q.x() + c * q.y());
  return v;
}

// Barycentric interpolation reproduces linear functions exactly; 1e-6 is the brief's bound,
// double rounding of the weights gives ~1e-15.
constexpr double kLinearTolerance = 1e-6;

}  // namespace

TEST_CASE("grid: cell centres, disk cells and their order") {
  CHECK(lfm::view_cell_center(0, 8).isApprox(Eigen::Vector2d(-7.0 / 8, -7.0 / 8)));
  CHECK(lfm::view_cell_center(8 * 8 - 1, 8).isApprox(Eigen::Vector2d(7.0 / 8, 7.0 / 8)));
  CHECK(lfm::view_cell_center(1 * 16 + 3, 16).isApprox(Eigen::Vector2d(-1 + 7.0 / 16, -1 + 3.0 / 16)));
  for (int n : lfm::kViewResolutions) {
    const auto cells = lfm::used_view_cells(n);
    CHECK(std::is_sorted(cells.begin(), cells.end()));
    int count = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = -1 + (2 * i + 1.0) / n, y = -1 + (2 * j + 1.0) / n;
        const bool in = x * x + y * y <= 1;
        count += in;
        CHECK(lfm::view_cell_used(j * n + i, n) == in);
      }
    CHECK(static_cast<int>(cells.size()) == count);
  }
  CHECK(lfm::used_view_cells(32).size() == 812);
  CHECK_THROWS_AS(lfm::check_view_resolution(12), std::invalid_argument);
}

TEST_CASE("a light field linear in the view direction is reproduced at every cell inside the hull") {
  std::mt19937_64 g(20240611);
  for (int n : lfm::kViewResolutions)
    for (int trial = 0; trial < 20; ++trial) {
      const int count = 3 + static_cast<int>(g() % 120);
      const double radius = trial % 2 ? 1.0 : 0.6;  // half the maps leave many cells outside
      const auto pts = disk_points(g, count, radius);
      const auto views = iota_views(count);
      const lfm::ViewMap m = lfm::build_view_map(views, pts, n);
      REQUIRE(m.fallback == lfm::ViewMapFallback::delaunay);
      REQUIRE(m.cells == lfm::used_view_cells(n));
      REQUIRE(m.blends.size() == m.cells.size());
      const double a = 2 * unit(g) - 1, b = 2 * unit(g) - 1, c = 2 * unit(g) - 1;
      const auto vals = values_at(pts, a, b, c);
      const auto hull = hull_of(pts);
      int inside = 0;
      for (std::size_t k = 0; k < m.cells.size(); ++k) {
        const lfm::CellBlend& bl = m.blends[k];
        CHECK(bl.weight[0] + bl.weight[1] + bl.weight[2] == doctest::Approx(1).epsilon(1e-12));
        for (double w : bl.weight) CHECK(w >= 0);
        const Eigen::Vector2d ctr = lfm::view_cell_center(m.cells[k], n);
        const double got = lfm::blend_value(bl, vals);
        if (strictly_inside(hull, ctr, 1e-9)) {
          ++inside;
          CHECK(std::abs(got - (a + b * ctr.x() + c * ctr.y())) <= kLinearTolerance);
        } else {
          // Outside: the documented rule, the value at the nearest hull point (also linear
          // there, so the reproduction holds at that point).
          const Eigen::Vector2d q = nearest_on_hull(hull, ctr);
          CHECK(std::abs(got - (a + b * q.x() + c * q.y())) <= kLinearTolerance);
        }
      }
      CHECK(inside <= m.cells_inside_hull);
      CHECK(m.cells_inside_hull + m.cells_outside_hull == static_cast<int>(m.cells.size()));
    }
}

TEST_CASE("fallbacks: no view, one view, two views, collinear views, duplicates") {
  const int n = 16;
  SUBCASE("no views") {
    const lfm::ViewMap m = lfm::build_view_map({}, {}, n);
    CHECK(m.fallback == lfm::ViewMapFallback::no_views);
    CHECK(m.cells.empty());
    CHECK(m.blends.empty());
  }
  SUBCASE("one view: every used cell takes it") {
    const lfm::ViewMap m = lfm::build_view_map({7}, {{0.2, -0.1}}, n);
    CHECK(m.fallback == lfm::ViewMapFallback::single_view);
    CHECK(m.cells == lfm::used_view_cells(n));
    for (const auto& b : m.blends) {
      CHECK(b.slot[0] == 0);
      CHECK(b.weight[0] == 1.0);
    }
  }
  SUBCASE("two views and collinear views: the segment rule") {
    // Dyadic points exactly on the line y = 0.5 x - 0.125, so CGAL's exact predicates see them
    // collinear; the rule projects onto the line through the first and the farthest point.
    for (int count : {2, 3, 5}) {
      std::vector<Eigen::Vector2d> pts;
      const double xs[] = {-0.5, 0.375, -0.125, 0.25, 0.0};
      for (int k = 0; k < count; ++k) pts.push_back({xs[k], 0.5 * xs[k] - 0.125});
      const lfm::ViewMap m = lfm::build_view_map(iota_views(count), pts, n);
      CHECK(m.fallback == (count == 2 ? lfm::ViewMapFallback::two_views : lfm::ViewMapFallback::collinear));
      // A function linear along the line is reproduced at each cell's projection, clamped to the
      // extreme points.
      const auto vals = values_at(pts, 0.3, 1.7, 0.0);
      const Eigen::Vector2d dir = Eigen::Vector2d(1, 0.5).normalized();
      double tmin = INFINITY, tmax = -INFINITY;
      for (const auto& p : pts) {
        tmin = std::min(tmin, (p - pts[0]).dot(dir));
        tmax = std::max(tmax, (p - pts[0]).dot(dir));
      }
      for (std::size_t k = 0; k < m.cells.size(); ++k) {
        const Eigen::Vector2d c = lfm::view_cell_center(m.cells[k], n);
        const double t = std::clamp((c - pts[0]).dot(dir), tmin, tmax);
        const Eigen::Vector2d q = pts[0] + t * dir;
        CHECK(lfm::blend_value(m.blends[k], vals) == doctest::Approx(0.3 + 1.7 * q.x()).epsilon(1e-12));
      }
    }
  }
  SUBCASE("exact duplicates are dropped, the lower slot kept") {
    const std::vector<Eigen::Vector2d> two = {{0.1, 0.1}, {0.1, 0.1}, {-0.3, 0.2}};
    const lfm::ViewMap m2 = lfm::build_view_map({0, 4, 9}, two, n);
    CHECK(m2.fallback == lfm::ViewMapFallback::two_views);
    CHECK(m2.duplicate_views == 1);
    const std::vector<Eigen::Vector2d> four = {{0.1, 0.1}, {-0.3, 0.2}, {0.1, 0.1}, {0.0, -0.4}};
    const lfm::ViewMap m4 = lfm::build_view_map({0, 1, 2, 3}, four, n);
    CHECK(m4.fallback == lfm::ViewMapFallback::delaunay);
    CHECK(m4.duplicate_views == 1);
    for (const auto& b : m4.blends)
      for (int k = 0; k < 3; ++k) CHECK((b.slot[k] != 2 || b.weight[k] == 0));
  }
  SUBCASE("bad input") {
    CHECK_THROWS_AS(lfm::build_view_map({0, 1}, {{0, 0}}, n), std::invalid_argument);
    CHECK_THROWS_AS(lfm::build_view_map({0}, {{NAN, 0}}, n), std::invalid_argument);
  }
}
