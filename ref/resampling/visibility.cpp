#include "ref/resampling/visibility.h"

#include "raster/parallel.h"
#include "ref/base/progress.h"
#include "ref/scene/surface_ids.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace lfm {

std::vector<int> Visibility::triangles_per_view() const {
  std::vector<int> c(views, 0);
  for (int v = 0; v < views; ++v)
    for (int t = 0; t < triangles; ++t) c[v] += (*this)(v, t);
  return c;
}

std::vector<int> Visibility::views_per_triangle() const {
  std::vector<int> c(triangles, 0);
  for (int v = 0; v < views; ++v)
    for (int t = 0; t < triangles; ++t) c[t] += (*this)(v, t);
  return c;
}

std::vector<int> Visibility::visible_triangles(int view) const {
  std::vector<int> out;
  for (int t = 0; t < triangles; ++t)
    if ((*this)(view, t)) out.push_back(t);
  return out;
}

std::vector<int> Visibility::views_of_triangle(int triangle) const {
  std::vector<int> out;
  for (int v = 0; v < views; ++v)
    if ((*this)(v, triangle)) out.push_back(v);
  return out;
}

namespace {

// Rule 5 (visibility.h): a triangle that covers no depth sample, tested at the sample nearest
// to each of its points.
bool footprint_unoccluded(const SurfaceIdBuffer& ids, const CameraView& pinhole,
                          const Eigen::Vector3d* pts, int count) {
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d c = pinhole.to_camera(pts[k]);
    if (!(c.z() > kNearPlaneZ)) return false;
    const Eigen::Vector2d uv = pinhole.pixel_from_normalized({c.x() / c.z(), c.y() / c.z()});
    const double u = uv.x(), v = uv.y();
    const int x = std::clamp(static_cast<int>(std::lround(u)), 0, ids.width - 1);
    const int y = std::clamp(static_cast<int>(std::lround(v)), 0, ids.height - 1);
    int best = 0;
    double best_d2 = 0;
    for (int s = 0; s < ids.samples; ++s) {  // ties keep the lower sample index
      const double du = x + kVisibilitySamples[s][0] - u, dv = y + kVisibilitySamples[s][1] - v;
      const double d2 = du * du + dv * dv;
      if (s == 0 || d2 < best_d2) best = s, best_d2 = d2;
    }
    const std::size_t i = ids.index(x, y, best);
    if (ids.triangle[i] >= 0 && ids.depth[i] < c.z() - kSubSampleDepthPixels * c.z() / pinhole.fx)
      return false;
  }
  return true;
}

// The longest of a projected triangle's three edges, in pixels.
double longest_edge(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c) {
  const auto length = [](const ScreenVertex& p, const ScreenVertex& q) { return std::hypot(p.u - q.u, p.v - q.v); };
  return std::max({length(a, b), length(b, c), length(c, a)});
}

// Rule 5's size test (visibility.h): every projected edge shorter than `max_edge` pixels
// (kFootprintMaxEdgePixels unless the options change it).
bool footprint_small(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c, double max_edge) {
  const auto shorter = [max_edge](const ScreenVertex& p, const ScreenVertex& q) {
    const double du = p.u - q.u, dv = p.v - q.v;
    return du * du + dv * dv < max_edge * max_edge;
  };
  return shorter(a, b) && shorter(b, c) && shorter(c, a);
}

// One view's visibility row (rules 1-4 of visibility.h).
void view_visibility(const Mesh& mesh, const VertexFrames& frames, const CameraView& view,
                     const OcclusionTester* rays, double ray_offset, bool footprint,
                     double footprint_max_edge, std::uint8_t* row) {
  const std::size_t nt = mesh.triangles.size();
  const Eigen::Vector3d C = view.center();
  const std::vector<ScreenVertex> sv = project_vertices(mesh, view);
  const double umax = view.width - 1, vmax = view.height - 1;
  // Rules 1-3 first: they are cheap and decide most triangles.
  std::vector<std::uint8_t> candidate(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    if (!sv[tri[0]].in_front || !sv[tri[1]].in_front || !sv[tri[2]].in_front) continue;
    const Eigen::Vector3d centroid =
        (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
    if (!((C - centroid).dot(frames.face_normals[t]) > 0)) continue;
    bool inside = true;
    for (int k = 0; k < 3 && inside; ++k) {
      const auto p = view.project(mesh.vertices[tri[k]]);
      inside = p && p->x() >= 0 && p->x() <= umax && p->y() >= 0 && p->y() <= vmax;
    }
    candidate[t] = inside;
  }
  // Rule 4a: the depth buffer of the undistorted view.
  CameraView pinhole = view;
  pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = pinhole.k3 = 0;
  thread_local SurfaceIdBuffer ids;  // scratch only: fully rewritten for every view
  render_surface_ids(mesh, pinhole, kVisibilitySamples, ids);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!candidate[t]) continue;
    const auto& tri = mesh.triangles[t];
    bool covered = false, occluded = false;
    rasterize_triangle(sv[tri[0]], sv[tri[1]], sv[tri[2]], ids.width, ids.height,
                       kVisibilitySamples, [&](int x, int y, int s, double z) {
                         covered = true;
                         const std::size_t i = ids.index(x, y, s);
                         if (ids.triangle[i] != static_cast<std::int32_t>(t) &&
                             ids.depth[i] < z * (1 - kOcclusionDepthTolerance))
                           occluded = true;
                       });
    if (occluded) continue;
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices[tri[2]];
    const Eigen::Vector3d g = (a + b + c) / 3.0;
    const Eigen::Vector3d pts[4] = {a + kCornerInset * (g - a), b + kCornerInset * (g - b),
                                    c + kCornerInset * (g - c), g};
    if (!covered && !(footprint && footprint_small(sv[tri[0]], sv[tri[1]], sv[tri[2]], footprint_max_edge) &&
                      footprint_unoccluded(ids, pinhole, pts, 4)))
      continue;  // rule 5
    // Rule 4b: exact rays from the inset corners and the centroid.
    if (rays) {
      for (const auto& p : pts) {
        const Eigen::Vector3d d = (C - p).normalized();
        if (rays->segment_blocked(p + ray_offset * d, C)) {
          occluded = true;
          break;
        }
      }
      if (occluded) continue;
    }
    row[t] = 1;
  }
}

}  // namespace

Visibility CalcVisibility(const Mesh& mesh, const VertexFrames& frames, const Calibration& calib,
                          const VisibilityOptions& options) {
  Visibility vis;
  vis.views = static_cast<int>(calib.views.size());
  vis.triangles = static_cast<int>(mesh.triangles.size());
  vis.visible.assign(static_cast<std::size_t>(vis.views) * vis.triangles, 0);
  std::unique_ptr<OcclusionTester> rays;
  if (options.exact_rays) rays = std::make_unique<OcclusionTester>(mesh);
  const double offset = kRayStartOffset * bounds(mesh).diagonal();
  Progress bar("visibility", vis.views, "views", options.progress);
  parallel_for(vis.views, options.threads, [&](int v) {
    view_visibility(mesh, frames, calib.views[v], rays.get(), offset, options.footprint,
                    options.footprint_max_edge_pixels,
                    vis.visible.data() + static_cast<std::size_t>(v) * vis.triangles);
  }, [&](int done) { bar.update(done); });
  return vis;
}

FootprintAdmitted footprint_admitted(const Mesh& mesh, const VertexFrames& frames, const Calibration& calib,
                                     const Visibility& with_rule, const Visibility& without_rule) {
  if (with_rule.views != without_rule.views || with_rule.triangles != without_rule.triangles ||
      with_rule.views != static_cast<int>(calib.views.size()) ||
      with_rule.triangles != static_cast<int>(mesh.triangles.size()))
    throw std::invalid_argument("footprint_admitted: the two visibilities are not of this mesh and calibration");
  FootprintAdmitted out;
  std::vector<double> edges;
  constexpr double kDegrees = 180.0 / std::numbers::pi;
  for (int v = 0; v < with_rule.views; ++v) {
    const CameraView& view = calib.views[v];
    const Eigen::Vector3d C = view.center();
    std::vector<ScreenVertex> sv;  // projected only for views that add a pair
    for (int t = 0; t < with_rule.triangles; ++t) {
      if (!with_rule(v, t) || without_rule(v, t)) continue;
      if (sv.empty()) sv = project_vertices(mesh, view);
      const auto& tri = mesh.triangles[t];
      const Eigen::Vector3d centroid = (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
      const Eigen::Vector3d n = frames.face_normals[t].normalized(), d = (C - centroid).normalized();
      const double angle = std::acos(std::clamp(n.dot(d), -1.0, 1.0)) * kDegrees;
      const int bin = std::clamp(static_cast<int>(angle / kFootprintTraceBinDegrees), 0, kFootprintTraceBins - 1);
      ++out.angle_histogram[bin];
      ++out.pairs;
      edges.push_back(longest_edge(sv[tri[0]], sv[tri[1]], sv[tri[2]]));
    }
  }
  if (!edges.empty()) {
    std::sort(edges.begin(), edges.end());
    const std::size_t m = edges.size() / 2;
    out.median_longest_edge = edges.size() % 2 ? edges[m] : (edges[m - 1] + edges[m]) / 2;
  }
  return out;
}

VisibilityStats visibility_stats(const Visibility& vis) {
  VisibilityStats s;
  const std::vector<int> pv = vis.triangles_per_view(), pt = vis.views_per_triangle();
  if (!pv.empty()) {
    s.min_per_view = *std::min_element(pv.begin(), pv.end());
    s.max_per_view = *std::max_element(pv.begin(), pv.end());
    s.mean_per_view = std::accumulate(pv.begin(), pv.end(), 0.0) / pv.size();
  }
  if (!pt.empty()) {
    s.min_per_triangle = *std::min_element(pt.begin(), pt.end());
    s.max_per_triangle = *std::max_element(pt.begin(), pt.end());
    s.mean_per_triangle = std::accumulate(pt.begin(), pt.end(), 0.0) / pt.size();
    s.triangles_unseen = static_cast<int>(std::count(pt.begin(), pt.end(), 0));
  }
  // Bins: 0, 1-2, 3-4, 5-9, 10-19, 20-49, 50-99, 100+ (up to the view count).
  const int base[] = {0, 1, 3, 5, 10, 20, 50, 100, 200, 500, 1000};
  for (int e : base)
    if (e <= vis.views) s.histogram_edges.push_back(e);
  s.histogram_edges.push_back(vis.views + 1);
  s.histogram_counts.assign(s.histogram_edges.size() - 1, 0);
  for (int c : pt)
    for (std::size_t i = 0; i + 1 < s.histogram_edges.size(); ++i)
      if (c >= s.histogram_edges[i] && c < s.histogram_edges[i + 1]) {
        ++s.histogram_counts[i];
        break;
      }
  return s;
}

nlohmann::json visibility_stats_json(const Visibility& vis) {
  const VisibilityStats s = visibility_stats(vis);
  nlohmann::json j;
  j["views"] = vis.views;
  j["triangles"] = vis.triangles;
  j["triangles_per_view"] = {{"min", s.min_per_view}, {"max", s.max_per_view},
                             {"mean", s.mean_per_view}, {"counts", vis.triangles_per_view()}};
  nlohmann::json hist = nlohmann::json::array();
  for (std::size_t i = 0; i < s.histogram_counts.size(); ++i)
    hist.push_back({{"views_from", s.histogram_edges[i]},
                    {"views_to", s.histogram_edges[i + 1] - 1},
                    {"triangles", s.histogram_counts[i]}});
  j["views_per_triangle"] = {{"min", s.min_per_triangle},   {"max", s.max_per_triangle},
                             {"mean", s.mean_per_triangle}, {"unseen", s.triangles_unseen},
                             {"histogram", hist},           {"counts", vis.views_per_triangle()}};
  return j;
}

}  // namespace lfm
