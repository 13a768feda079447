// The only translation unit of the resampling stage that includes CGAL (slow to compile).
#include "ref/resampling/view_resampling.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace lfm {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using Point = Kernel::Point_2;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Weights of the closest point of segment a-b to c (slots sa, sb), and its squared distance.
struct SegmentHit {
  CellBlend blend;
  double dist2 = 0;
};
SegmentHit nearest_on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int sa, int sb,
                              const Eigen::Vector2d& c) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  double s = len2 > 0 ? (c - a).dot(ab) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  SegmentHit h;
  h.blend.slot = {sa, sb, sa};
  h.blend.weight = {1 - s, s, 0};
  h.dist2 = (c - (a + s * ab)).squaredNorm();
  return h;
}

// Barycentric weights of c in triangle (a, b, d): each the ratio of a sub-area to the whole,
// clamped at 0 (c may sit on an edge by the exact predicate yet a rounding below it) and
// renormalized so that they sum to 1.
std::array<double, 3> barycentric(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                  const Eigen::Vector2d& d, const Eigen::Vector2d& c) {
  const double area = cross(b - a, d - a);
  std::array<double, 3> w = {cross(b - c, d - c) / area, cross(d - c, a - c) / area,
                             cross(a - c, b - c) / area};
  for (double& x : w) x = std::max(0.0, x);
  const double sum = w[0] + w[1] + w[2];
  for (double& x : w) x /= sum;
  return w;
}

// The kMlsNeighbours nearest distinct points of c, nearest first, ties by lower slot: the
// smallest (squared distance, slot) pairs in ascending order. The pairs are distinct, so this
// order is unique: an insertion into a short sorted list gives exactly what a partial sort of
// all the pairs gives, without touching the far points more than once (most of a map's
// points are beyond the current 12th and cost one comparison).
struct Nearest {
  std::array<std::pair<double, int>, kMlsNeighbours> pair;
  std::size_t count = 0;
};
void nearest_points(const std::vector<Eigen::Vector2d>& points, const std::vector<int>& distinct,
                    const Eigen::Vector2d& c, Nearest& near) {
  near.count = 0;
  for (int s : distinct) {
    const std::pair<double, int> p{(points[s] - c).squaredNorm(), s};
    if (near.count == near.pair.size()) {
      if (!(p < near.pair.back())) continue;
      --near.count;  // the last one drops out
    }
    std::size_t k = near.count++;
    for (; k > 0 && p < near.pair[k - 1]; --k) near.pair[k] = near.pair[k - 1];
    near.pair[k] = p;
  }
}

// The MLS rule (header): the blend of cell centre c from the distinct points `distinct`, or
// false when the fit is ill-posed (the caller keeps the Delaunay blend).
bool mls_blend(const std::vector<Eigen::Vector2d>& points, const std::vector<int>& distinct,
               const Eigen::Vector2d& c, Nearest& near, CellBlend& out) {
  nearest_points(points, distinct, c, near);
  const std::size_t m = near.count;
  const double R = kMlsSupportScale * std::sqrt(near.pair[m - 1].first);
  if (!(R > 0)) return false;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  std::array<Vec6, kMlsNeighbours> basis;
  std::array<double, kMlsNeighbours> w{};
  Mat6 M = Mat6::Zero();
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Vector2d q = (points[near.pair[i].second] - c) / R;
    const double r = q.norm();
    const double t = 1 - r, t2 = t * t;  // products, not pow: the same bits with any libm
    w[i] = r < 1 ? t2 * t2 * (4 * r + 1) : 0.0;
    basis[i] << 1, q.x(), q.y(), q.x() * q.x(), q.x() * q.y(), q.y() * q.y();
    M.noalias() += w[i] * basis[i] * basis[i].transpose();
  }
  const Eigen::LLT<Mat6> llt(M);
  if (llt.info() != Eigen::Success || !(llt.rcond() >= kMlsMinRcond)) return false;
  const Vec6 g = llt.solve(Vec6::Unit(0));  // a_i = w_i b_i^T M^-1 e_1
  std::array<double, kMlsNeighbours> a{};
  double l1 = 0, sum = 0;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < m; ++i) {
    a[i] = w[i] * basis[i].dot(g);
    kept += w[i] != 0;
    l1 += std::abs(a[i]);
    sum += a[i];
  }
  if (kept != m || !std::isfinite(l1) || l1 > kMlsMaxWeightSum) return false;
  // The weights sum to 1 up to the solve's rounding; dividing by their sum makes constants
  // exact to double rounding (the blend rule every map follows). Built at their size: one
  // allocation per vector, not a 3-slot blend grown to 12.
  std::vector<int> slot(m);
  std::vector<double> weight(m);
  for (std::size_t i = 0; i < m; ++i) {
    slot[i] = near.pair[i].second;
    weight[i] = a[i] / sum;
  }
  out.slot = std::move(slot);
  out.weight = std::move(weight);
  return true;
}

// Segment rule (header): the distinct points in `slots` are collinear (or just two).
void fill_segment_rule(ViewMap& m, const std::vector<int>& slots) {
  const Eigen::Vector2d p0 = m.points[slots[0]];
  int far = slots[1];
  for (int s : slots)
    if ((m.points[s] - p0).squaredNorm() > (m.points[far] - p0).squaredNorm()) far = s;
  const Eigen::Vector2d dir = (m.points[far] - p0).normalized();
  std::vector<std::pair<double, int>> order;
  for (int s : slots) order.push_back({(m.points[s] - p0).dot(dir), s});
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (int cell : m.cells) {
    const double t = (view_cell_center(cell, m.resolution) - p0).dot(dir);
    CellBlend b;
    if (t <= order.front().first) {
      b.slot = {order.front().second, order.front().second, order.front().second};
      b.weight = {1, 0, 0};
    } else if (t >= order.back().first) {
      b.slot = {order.back().second, order.back().second, order.back().second};
      b.weight = {1, 0, 0};
    } else {
      std::size_t k = 0;
      while (k + 2 < order.size() && t > order[k + 1].first) ++k;
      const double s = (t - order[k].first) / (order[k + 1].first - order[k].first);
      b.slot = {order[k].second, order[k + 1].second, order[k].second};
      b.weight = {1 - s, s, 0};
    }
    m.blends.push_back(b);
    ++m.cells_outside_hull;
  }
}

}  // namespace

std::string_view to_string(ViewInterpolation v) {
  return v == ViewInterpolation::mls ? "mls" : "delaunay";
}

ViewInterpolation view_interpolation_from_string(std::string_view s) {
  if (s == "delaunay") return ViewInterpolation::delaunay;
  if (s == "mls") return ViewInterpolation::mls;
  throw std::invalid_argument("unknown view interpolation '" + std::string(s) +
                              "' (expected delaunay or mls)");
}

std::string_view to_string(ViewMapFallback f) {
  switch (f) {
    case ViewMapFallback::delaunay: return "delaunay";
    case ViewMapFallback::no_views: return "no_views";
    case ViewMapFallback::single_view: return "single_view";
    case ViewMapFallback::two_views: return "two_views";
    case ViewMapFallback::collinear: return "collinear";
  }
  return "?";
}

ViewMapFallback view_map_fallback_from_string(std::string_view s) {
  for (ViewMapFallback f : {ViewMapFallback::delaunay, ViewMapFallback::no_views,
                            ViewMapFallback::single_view, ViewMapFallback::two_views,
                            ViewMapFallback::collinear})
    if (to_string(f) == s) return f;
  throw std::invalid_argument("unknown view-map fallback '" + std::string(s) +
                              "' (expected delaunay, no_views, single_view, two_views, collinear)");
}

Eigen::Vector2d view_cell_center(int cell, int resolution) {
  const int i = cell % resolution, j = cell / resolution;
  return {-1.0 + (2.0 * i + 1.0) / resolution, -1.0 + (2.0 * j + 1.0) / resolution};
}

bool view_cell_used(int cell, int resolution) {
  return view_cell_center(cell, resolution).squaredNorm() <= 1.0;
}

std::vector<int> used_view_cells(int resolution) {
  std::vector<int> cells;
  for (int c = 0; c < resolution * resolution; ++c)
    if (view_cell_used(c, resolution)) cells.push_back(c);
  return cells;
}

void check_view_resolution(int resolution) {
  if (std::find(kViewResolutions.begin(), kViewResolutions.end(), resolution) ==
      kViewResolutions.end())
    throw std::invalid_argument("view-map resolution " + std::to_string(resolution) +
                                " is not supported (use 8, 16 or 32)");
}

void check_view_resolution_option(int resolution) {
  if (resolution != kViewResolutionAuto) check_view_resolution(resolution);
}

void check_map_resolution(int resolution) {
  if (resolution != kSingleViewResolution) check_view_resolution(resolution);
}

std::string view_resolution_name(int resolution) {
  return resolution == kViewResolutionAuto ? std::string("auto") : std::to_string(resolution);
}

std::string view_resolution_label(int resolution) {
  if (resolution == kViewResolutionAuto) return "per vertex";
  return std::to_string(resolution) + "x" + std::to_string(resolution);
}

int view_resolution_from_string(std::string_view s) {
  if (s == "auto") return kViewResolutionAuto;
  for (int n : kViewResolutions)
    if (s == std::to_string(n)) return n;
  throw std::invalid_argument("view-map resolution '" + std::string(s) +
                              "' is not supported (use 8, 16, 32 or auto)");
}

double view_spacing(const std::vector<Eigen::Vector2d>& points) {
  // Distinct points, ordered by coordinates (the result does not depend on the order given).
  std::vector<std::pair<double, double>> p;
  p.reserve(points.size());
  for (const Eigen::Vector2d& q : points) p.emplace_back(q.x(), q.y());
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  const std::size_t n = p.size();
  if (n < 2) return 0;
  // Each point's squared distance to its nearest other point (n is at most the number of
  // photographs: the quadratic loop is cheaper than a spatial index at these sizes).
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const double dx = p[a].first - p[b].first, dy = p[a].second - p[b].second;
      const double d2 = dx * dx + dy * dy;
      nearest[a] = std::min(nearest[a], d2);
      nearest[b] = std::min(nearest[b], d2);
    }
  for (double& d : nearest) d = std::sqrt(d);
  std::sort(nearest.begin(), nearest.end());
  return n % 2 ? nearest[n / 2] : 0.5 * (nearest[n / 2 - 1] + nearest[n / 2]);
}

int choose_view_resolution(const std::vector<Eigen::Vector2d>& points) {
  const double d = view_spacing(points);
  if (d == 0) return kSingleViewResolution;  // no view, or one distinct view: a constant map
  for (int n : kViewResolutions)
    if (2.0 / n <= d / kViewCellsPerSpacing) return n;
  return kViewResolutions.back();
}

ViewMap build_view_map(const std::vector<int>& views, const std::vector<Eigen::Vector2d>& points,
                       int resolution, ViewInterpolation interpolation) {
  if (resolution != kViewResolutionAuto) check_map_resolution(resolution);
  if (views.size() != points.size())
    throw std::invalid_argument("build_view_map: " + std::to_string(views.size()) + " views but " +
                                std::to_string(points.size()) + " points");
  for (std::size_t k = 0; k < points.size(); ++k)
    if (!std::isfinite(points[k].x()) || !std::isfinite(points[k].y()))
      throw std::invalid_argument("build_view_map: view " + std::to_string(views[k]) +
                                  " has a non-finite view-map point");
  if (resolution == kViewResolutionAuto) resolution = choose_view_resolution(points);
  ViewMap m;
  m.resolution = resolution;
  m.views = views;
  m.points = points;
  if (views.empty()) {
    m.fallback = ViewMapFallback::no_views;
    return m;
  }
  // Distinct points, in slot order (exact duplicates keep the first slot).
  std::vector<int> by_coord(points.size());
  std::iota(by_coord.begin(), by_coord.end(), 0);
  std::stable_sort(by_coord.begin(), by_coord.end(), [&](int a, int b) {
    return std::make_pair(points[a].x(), points[a].y()) <
           std::make_pair(points[b].x(), points[b].y());
  });
  std::vector<char> keep(points.size(), 1);
  for (std::size_t k = 1; k < by_coord.size(); ++k)
    if (points[by_coord[k]] == points[by_coord[k - 1]]) keep[by_coord[k]] = 0;
  std::vector<int> distinct;
  for (std::size_t k = 0; k < points.size(); ++k)
    if (keep[k]) distinct.push_back(static_cast<int>(k));
  m.duplicate_views = static_cast<int>(points.size() - distinct.size());
  m.cells = used_view_cells(resolution);
  m.blends.reserve(m.cells.size());

  if (distinct.size() == 1) {
    m.fallback = ViewMapFallback::single_view;
    CellBlend b;
    b.slot = {distinct[0], distinct[0], distinct[0]};
    b.weight = {1, 0, 0};
    m.blends.assign(m.cells.size(), b);
    m.cells_outside_hull = static_cast<int>(m.cells.size());
    return m;
  }
  Delaunay dt;
  if (distinct.size() >= 3) {
    for (int s : distinct) {
      auto vh = dt.insert(Point(points[s].x(), points[s].y()));
      vh->info() = s;
    }
  }
  if (distinct.size() == 2 || dt.dimension() < 2) {
    m.fallback = distinct.size() == 2 ? ViewMapFallback::two_views : ViewMapFallback::collinear;
    fill_segment_rule(m, distinct);
    return m;
  }
  m.fallback = ViewMapFallback::delaunay;
  // Hull edges, sorted by their slots so the tie rule does not depend on circulator start.
  std::vector<std::pair<int, int>> hull;
  {
    auto fc = dt.incident_faces(dt.infinite_vertex()), done = fc;
    do {
      const int i = fc->index(dt.infinite_vertex());
      hull.push_back({fc->vertex(Delaunay::cw(i))->info(), fc->vertex(Delaunay::ccw(i))->info()});
    } while (++fc != done);
    std::sort(hull.begin(), hull.end());
  }
  const bool fit = interpolation == ViewInterpolation::mls &&
                   distinct.size() >= static_cast<std::size_t>(kMlsNeighbours);
  Nearest near;  // the MLS rule's scratch
  Delaunay::Face_handle hint;
  for (int cell : m.cells) {
    const Eigen::Vector2d c = view_cell_center(cell, resolution);
    Delaunay::Locate_type lt;
    int li = 0;
    const Delaunay::Face_handle f = dt.locate(Point(c.x(), c.y()), lt, li, hint);
    if (lt != Delaunay::OUTSIDE_CONVEX_HULL && lt != Delaunay::OUTSIDE_AFFINE_HULL &&
        !dt.is_infinite(f)) {
      hint = f;
      CellBlend b{{}, {}};  // no default 3-slot vectors: each rule below sets both
      if (fit && mls_blend(points, distinct, c, near, b)) {
        ++m.cells_mls;
      } else {
        b.slot = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
        const auto bw = barycentric(points[b.slot[0]], points[b.slot[1]], points[b.slot[2]], c);
        b.weight.assign(bw.begin(), bw.end());
      }
      m.blends.push_back(std::move(b));
      ++m.cells_inside_hull;
      continue;
    }
    SegmentHit best;
    best.dist2 = INFINITY;
    for (const auto& [sa, sb] : hull) {
      const SegmentHit h = nearest_on_segment(points[sa], points[sb], sa, sb, c);
      if (h.dist2 < best.dist2) best = h;
    }
    m.blends.push_back(best.blend);
    ++m.cells_outside_hull;
  }
  return m;
}

std::vector<std::array<int, 3>> view_map_delaunay(const std::vector<Eigen::Vector2d>& points) {
  std::vector<int> by_coord(points.size());
  std::iota(by_coord.begin(), by_coord.end(), 0);
  std::stable_sort(by_coord.begin(), by_coord.end(), [&](int a, int b) {
    return std::make_pair(points[a].x(), points[a].y()) < std::make_pair(points[b].x(), points[b].y());
  });
  std::vector<char> keep(points.size(), 1);
  for (std::size_t k = 1; k < by_coord.size(); ++k)
    if (points[by_coord[k]] == points[by_coord[k - 1]]) keep[by_coord[k]] = 0;
  std::vector<std::array<int, 3>> out;
  if (std::count(keep.begin(), keep.end(), 1) < 3) return out;
  Delaunay dt;
  for (std::size_t s = 0; s < points.size(); ++s)
    if (keep[s]) dt.insert(Point(points[s].x(), points[s].y()))->info() = static_cast<int>(s);
  if (dt.dimension() < 2) return out;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f)
    out.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace lfm
