// `lfm explain`: drawings of steps 1, 4, 5 and 6 as inline SVG, every coordinate and colour
// taken from the stages' numbers (the frame, the camera, the view map, the matrix, the
// singular values).
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/frames.h"
#include "ref/explain/explain_steps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace lfm {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string f1(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", x);
  return b;
}

std::string rgb(double r, double g, double b) {
  auto c = [](double v) { return std::to_string(static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255))); };
  return "rgb(" + c(r) + "," + c(g) + "," + c(b) + ")";
}

std::string text(double x, double y, const std::string& s, const std::string& cls = "") {
  return "<text x=\"" + f1(x) + "\" y=\"" + f1(y) + "\"" + (cls.empty() ? "" : " class=\"" + cls + "\"") + ">" +
         html_escape(s) + "</text>";
}

std::string line(double x0, double y0, double x1, double y1, const std::string& cls) {
  return "<line x1=\"" + f1(x0) + "\" y1=\"" + f1(y0) + "\" x2=\"" + f1(x1) + "\" y2=\"" + f1(y1) +
         "\" class=\"" + cls + "\"/>";
}

// The value texel `texel` of T takes in view `view` (T sees it: every view of a ring map does).
std::array<double, 3> sample_at(const ExplainData& d, int view) {
  const TriangleTexture& tex = d.texture();
  const int slot = tex.slot_of(view);
  std::array<double, 3> v{0, 0, 0};
  if (slot < 0) return v;
  const float* p = tex.texture(slot) + static_cast<std::size_t>(d.texel) * kLightFieldChannels;
  for (int c = 0; c < 3; ++c) v[c] = p[c];
  return v;
}

// An oblique view of a local frame (x, y in the tangent plane, z up): 2D drawing coordinates.
struct Oblique {
  Eigen::Vector3d right, up;
  // The drawing's direction: azimuth and elevation in the triangle's frame, turned by the keys
  // in steps of kDiagramYawStep and kDiagramPitchStep degrees.
  Oblique(int yaw = 0, int pitch = 0) {
    const double az = (-62 + kDiagramYawStep * yaw) * kPi / 180, el = (34 + kDiagramPitchStep * pitch) * kPi / 180;
    const Eigen::Vector3d e(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    right = Eigen::Vector3d(-e.y(), e.x(), 0).normalized();
    up = e.cross(right);
  }
  Eigen::Vector2d operator()(const Eigen::Vector3d& q) const { return {q.dot(right), -q.dot(up)}; }
};

}  // namespace

LightFieldParameters light_field_parameters(const ExplainData& d) {
  LightFieldParameters p;
  const auto& T = d.in.mesh.triangles[d.triangle];
  const int S = d.texture().size;
  const auto w = texel_hat_weights(d.texel_i, d.texel_j, S);
  for (int k = 0; k < 3; ++k) p.point += w[k] * d.in.mesh.vertices[T[k]];
  p.r = w[1];
  p.s = w[2];
  const Eigen::Vector3d C = d.in.calibration.views[d.camera].center();
  p.distance = (C - p.point).norm();
  p.z = d.in.frames.face_normals[d.triangle];
  p.x = tangent_for_normal(p.z, d.in.frames.reference_axis);
  p.y = p.z.cross(p.x);
  const Eigen::Vector3d dir = (C - p.point).normalized();
  p.local = {dir.dot(p.x), dir.dot(p.y), dir.dot(p.z)};
  p.theta_deg = std::acos(std::clamp(p.local.z(), -1.0, 1.0)) * 180 / kPi;
  p.phi_deg = std::atan2(p.local.y(), p.local.x()) * 180 / kPi;
  p.view_map_xy = view_map_point(d.in.mesh.vertices[d.vertex], C, d.in.frames.tangents[d.vertex],
                                 d.in.frames.bitangents[d.vertex]);
  return p;
}

std::string svg_parameters(const ExplainData& d) {
  std::string s;
  for (int pitch = -kDiagramPitchSteps; pitch <= kDiagramPitchSteps; ++pitch)
    for (int yaw = -kDiagramYawSteps; yaw <= kDiagramYawSteps; ++yaw) s += svg_parameters_at(d, yaw, pitch);
  return s;
}

std::string svg_parameters_at(const ExplainData& d, int yaw, int pitch) {
  const LightFieldParameters lp = light_field_parameters(d);
  const auto& T = d.in.mesh.triangles[d.triangle];
  std::array<Eigen::Vector3d, 3> q;
  double L = 0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = d.in.mesh.vertices[T[k]] - lp.point;
    q[k] = {e.dot(lp.x), e.dot(lp.y), e.dot(lp.z)};
  }
  for (int k = 0; k < 3; ++k) L = std::max(L, (q[k] - q[(k + 1) % 3]).norm());
  const Oblique view(yaw, pitch);
  const std::string marker = "arrow_" + std::to_string(yaw + kDiagramYawSteps) + "_" + std::to_string(pitch + kDiagramPitchSteps);
  const Eigen::Vector3d cam3 = 1.3 * L * lp.local;
  const Eigen::Vector3d ax[3] = {{0.75 * L, 0, 0}, {0, 0.75 * L, 0}, {0, 0, 0.8 * L}};
  std::vector<Eigen::Vector2d> pts = {view(Eigen::Vector3d::Zero()), view(cam3)};
  for (const auto& p : q) pts.push_back(view(p));
  for (const auto& a : ax) pts.push_back(view(a));
  Eigen::Vector2d lo = pts[0], hi = pts[0];
  for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double W = 600, H = 420, margin = 70;
  const double mx = margin + 50;  // corner labels run sideways
  const double scale = std::min((W - 2 * mx) / std::max(hi.x() - lo.x(), 1e-12),
                                (H - 2 * margin) / std::max(hi.y() - lo.y(), 1e-12));
  const double ox = (W - (hi.x() - lo.x()) * scale) / 2, oy = (H - (hi.y() - lo.y()) * scale) / 2;
  auto P = [&](const Eigen::Vector3d& v) -> Eigen::Vector2d {
    const Eigen::Vector2d s = view(v);
    return {ox + (s.x() - lo.x()) * scale, oy + (s.y() - lo.y()) * scale};
  };
  auto group = [](int i, const std::string& body) {
    return "<g class=\"appear\" style=\"--i:" + std::to_string(i) + "\">" + body + "</g>";
  };
  auto arrow = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const std::string& cls) {
    const Eigen::Vector2d A = P(a), B = P(b);
    return "<line x1=\"" + f1(A.x()) + "\" y1=\"" + f1(A.y()) + "\" x2=\"" + f1(B.x()) + "\" y2=\"" + f1(B.y()) +
           "\" class=\"" + cls + "\" marker-end=\"url(#" + marker + ")\"/>";
  };
  const bool shown = yaw == 0 && pitch == 0;
  std::string s = "<svg class=\"diagram" + std::string(shown ? "" : " off") + "\" data-yaw=\"" + std::to_string(yaw) +
                  "\" data-pitch=\"" + std::to_string(pitch) + "\" viewBox=\"0 0 600 420\" width=\"600\" height=\"420\" "
                  "role=\"img\" aria-label=\"the light field's parameters at one texel\"><defs><marker id=\"" + marker + "\" "
                  "viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" "
                  "orient=\"auto-start-reverse\"><path d=\"M0,0L10,5L0,10z\" fill=\"context-stroke\"/></marker></defs>";
  // 1 the surface
  std::string tri = "<polygon class=\"surface\" points=\"";
  for (const auto& p : q) tri += f1(P(p).x()) + "," + f1(P(p).y()) + " ";
  tri += "\"/>";
  const Eigen::Vector2d mid = (P(q[0]) + P(q[1]) + P(q[2])) / 3;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d c = P(q[k]), out = (c - mid).normalized();
    tri += text(c.x() + 14 * out.x(), c.y() + 14 * out.y() + 4, "corner " + std::to_string(k) + " (vertex " +
                std::to_string(T[k]) + ")", out.x() < 0 ? "small end" : "small");
  }
  s += group(0, tri);
  // 2 the point
  const Eigen::Vector2d O = P(Eigen::Vector3d::Zero());
  s += group(1, "<circle cx=\"" + f1(O.x()) + "\" cy=\"" + f1(O.y()) + "\" r=\"5\" class=\"point\"/>" +
                    text(O.x() + 10, O.y() + 26, "P = texel (" + std::to_string(d.texel_i) + ", " +
                                                     std::to_string(d.texel_j) + ")"));
  // 3 the camera
  const Eigen::Vector2d Cm = P(cam3);
  const double ang = std::atan2(O.y() - Cm.y(), O.x() - Cm.x()) * 180 / kPi;
  s += group(2, "<g transform=\"translate(" + f1(Cm.x()) + "," + f1(Cm.y()) + ") rotate(" + f1(ang) +
                    ")\"><rect x=\"-16\" y=\"-10\" width=\"22\" height=\"20\" rx=\"3\" class=\"camera\"/>"
                    "<polygon points=\"6,-5 16,-11 16,11 6,5\" class=\"camera\"/></g>" +
                    text(Cm.x() + 20, Cm.y() - 14, "camera " + std::to_string(d.camera) + " (" +
                                                        num(lp.distance, 3) + " units away)"));
  // 4 coordinates on the surface: the vertex frame, drawn at P
  const char* names[3] = {"x (tangent)", "y", "z (normal)"};
  std::string axes;
  for (int k = 0; k < 3; ++k) {
    axes += arrow(Eigen::Vector3d::Zero(), ax[k], "axis");
    const Eigen::Vector2d e = P(ax[k] * 1.08);
    axes += text(e.x() + 4, e.y() + 4, names[k], "axislabel");
  }
  s += group(3, axes);
  // 5 the vector to the camera
  s += group(4, arrow(Eigen::Vector3d::Zero(), cam3 * 0.93, "view") +
                    text(P(cam3 * 0.55).x() + 8, P(cam3 * 0.55).y(), "d", "viewlabel"));
  // 6 r, s: P = corner0 + r (corner1 - corner0) + s (corner2 - corner0)
  const Eigen::Vector3d a = q[0] + lp.r * (q[1] - q[0]), b = q[0] + lp.s * (q[2] - q[0]);
  auto seg = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    return line(P(u).x(), P(u).y(), P(v).x(), P(v).y(), "param");
  };
  s += group(5, seg(q[0], a) + seg(a, Eigen::Vector3d::Zero()) + seg(q[0], b) + seg(b, Eigen::Vector3d::Zero()) +
                    text(P(a).x(), P(a).y() + 18, "r = " + num(lp.r, 3), "param") +
                    text(P(b).x() - 8, P(b).y() - 8, "s = " + num(lp.s, 3), "param end"));
  // 7 theta and phi
  const double rho = 0.38 * L;
  std::string arcs = "<polyline class=\"angle\" points=\"";
  for (int k = 0; k <= 24; ++k) {
    const double t = k / 24.0;
    const Eigen::Vector3d v = ((1 - t) * Eigen::Vector3d::UnitZ() + t * lp.local).normalized() * rho;
    arcs += f1(P(v).x()) + "," + f1(P(v).y()) + " ";
  }
  arcs += "\"/><polyline class=\"angle\" points=\"";
  const double phi = lp.phi_deg * kPi / 180;
  for (int k = 0; k <= 24; ++k) {
    const double t = phi * k / 24.0;
    const Eigen::Vector3d v(rho * 1.3 * std::cos(t), rho * 1.3 * std::sin(t), 0);
    arcs += f1(P(v).x()) + "," + f1(P(v).y()) + " ";
  }
  arcs += "\"/>";
  const Eigen::Vector3d foot(lp.local.x(), lp.local.y(), 0);
  arcs += seg(Eigen::Vector3d::Zero(), foot * 1.3 * L) + seg(foot * 1.3 * L, cam3);
  const Eigen::Vector3d mid_t = (Eigen::Vector3d::UnitZ() + lp.local).normalized() * rho * 1.25;
  const Eigen::Vector3d mid_p(rho * 1.55 * std::cos(phi / 2), rho * 1.55 * std::sin(phi / 2), 0);
  arcs += text(P(mid_t).x() + 6, P(mid_t).y(), "\xce\xb8 = " + num(lp.theta_deg, 3) + "\xc2\xb0", "angle") +
          text(P(mid_p).x() + 6, P(mid_p).y() + 12, "\xcf\x86 = " + num(lp.phi_deg, 4) + "\xc2\xb0", "angle");
  s += group(6, arcs);
  return s + "</svg>";
}

std::string svg_view_map(const ExplainData& d, int stage) {
  const ViewMap& m = d.lf.view_maps[d.vertex];
  const int N = d.map_resolution();
  const double R = 125, c0 = 140;
  auto X = [&](double x) { return c0 + R * x; };
  auto Y = [&](double y) { return c0 - R * y; };
  std::string s = "<svg class=\"viewmap\" viewBox=\"0 0 280 280\" width=\"280\" height=\"280\" role=\"img\">";
  s += "<circle cx=\"140\" cy=\"140\" r=\"125\" class=\"disk\"/>" + line(10, 140, 270, 140, "faint") +
       line(140, 10, 140, 270, "faint") + text(272, 136, "x", "small end") + text(146, 20, "y", "small");
  int page_slot = -1;
  for (std::size_t k = 0; k < m.views.size(); ++k)
    if (m.views[k] == d.camera) page_slot = static_cast<int>(k);
  if (stage == 2) {
    const double side = 2 * R / N;
    const std::vector<std::array<int, 3>> tris = view_map_delaunay(m.points);
    auto inside_hull = [&](const Eigen::Vector2d& p) {
      for (const auto& t : tris) {
        const Eigen::Vector2d a = m.points[t[0]], b = m.points[t[1]], c = m.points[t[2]];
        auto cr = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v, const Eigen::Vector2d& w) {
          return (v.x() - u.x()) * (w.y() - u.y()) - (v.y() - u.y()) * (w.x() - u.x());
        };
        const double d0 = cr(a, b, p), d1 = cr(b, c, p), d2 = cr(c, a, p);
        if ((d0 >= -1e-12 && d1 >= -1e-12 && d2 >= -1e-12) || (d0 <= 1e-12 && d1 <= 1e-12 && d2 <= 1e-12)) return true;
      }
      return false;
    };
    for (std::size_t k = 0; k < m.cells.size(); ++k) {
      const CellBlend& b = m.blends[k];
      std::array<double, 3> v{0, 0, 0};
      for (int w = 0; w < b.size(); ++w) {
        const auto sv = sample_at(d, m.views[b.slot[w]]);
        for (int c = 0; c < 3; ++c) v[c] += b.weight[w] * sv[c];
      }
      const Eigen::Vector2d cc = view_cell_center(m.cells[k], N);
      const bool picked = static_cast<int>(k) == d.column;
      s += "<rect x=\"" + f1(X(cc.x()) - side / 2) + "\" y=\"" + f1(Y(cc.y()) - side / 2) + "\" width=\"" +
           f1(side) + "\" height=\"" + f1(side) + "\" fill=\"" + rgb(v[0], v[1], v[2]) + "\"" +
           (picked ? " class=\"picked\"" : "") + "/>";
      if (m.fallback == ViewMapFallback::delaunay && !inside_hull(cc))
        s += "<circle cx=\"" + f1(X(cc.x())) + "\" cy=\"" + f1(Y(cc.y())) + "\" r=\"1.6\" class=\"outside\"/>";
    }
  }
  if (stage == 1) {
    if (m.fallback == ViewMapFallback::delaunay) {
      std::set<std::pair<int, int>> edges;
      for (const auto& t : view_map_delaunay(m.points))
        for (int e = 0; e < 3; ++e) edges.insert({std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])});
      for (const auto& [a, b] : edges)
        s += line(X(m.points[a].x()), Y(m.points[a].y()), X(m.points[b].x()), Y(m.points[b].y()), "edge");
    } else if (m.points.size() >= 2) {
      // The segment rule's line through the extreme points.
      std::size_t a = 0, b = 0;
      for (std::size_t k = 0; k < m.points.size(); ++k)
        if ((m.points[k] - m.points[0]).norm() > (m.points[b] - m.points[0]).norm()) b = k;
      for (std::size_t k = 0; k < m.points.size(); ++k)
        if ((m.points[k] - m.points[b]).norm() > (m.points[a] - m.points[b]).norm()) a = k;
      s += line(X(m.points[a].x()), Y(m.points[a].y()), X(m.points[b].x()), Y(m.points[b].y()), "edge");
    }
  }
  for (std::size_t k = 0; k < m.points.size(); ++k) {
    const auto v = sample_at(d, m.views[k]);
    const double r = stage == 2 ? 1.6 : 4;
    s += "<circle cx=\"" + f1(X(m.points[k].x())) + "\" cy=\"" + f1(Y(m.points[k].y())) + "\" r=\"" + f1(r) +
         "\" fill=\"" + (stage == 2 ? std::string("#111") : rgb(v[0], v[1], v[2])) + "\" class=\"viewpoint\"><title>view " +
         std::to_string(m.views[k]) + "</title></circle>";
  }
  if (page_slot >= 0 && stage < 2)
    s += "<circle cx=\"" + f1(X(m.points[page_slot].x())) + "\" cy=\"" + f1(Y(m.points[page_slot].y())) +
         "\" r=\"8\" class=\"pagecam\"/>";
  if (m.fallback != ViewMapFallback::delaunay)
    s += text(4, 16, "fallback: " + std::string(to_string(m.fallback)), "fallback");
  return s + "</svg>";
}

std::string svg_cell_picker(const ExplainData& d) {
  const int N = d.map_resolution();
  const double R = 100, c0 = 104, side = 2 * R / N;
  std::string s = "<svg id=\"cell-picker\" class=\"picker\" viewBox=\"0 0 208 208\" width=\"208\" height=\"208\" role=\"img\">";
  s += "<circle cx=\"104\" cy=\"104\" r=\"100\" class=\"disk\"/>";
  for (std::size_t k = 0; k < d.matrix.columns.size(); ++k) {
    const Eigen::Vector2d cc = view_cell_center(d.matrix.columns[k], N);
    const double hat = std::max(1e-6f, d.matrix.rows[d.row].hat);
    s += "<rect data-col=\"" + std::to_string(k) + "\" x=\"" + f1(c0 + R * cc.x() - side / 2) + "\" y=\"" +
         f1(c0 - R * cc.y() - side / 2) + "\" width=\"" + f1(side) + "\" height=\"" + f1(side) + "\" fill=\"" +
         rgb(d.matrix.channel[0](d.row, k) / hat, d.matrix.channel[1](d.row, k) / hat,
             d.matrix.channel[2](d.row, k) / hat) + "\"" + (static_cast<int>(k) == d.column ? " class=\"picked\"" : "") + "/>";
  }
  return s + "</svg>";
}

std::string svg_matrix_overlay(const ExplainData& d) {
  const int R = static_cast<int>(d.matrix.row_count()), C = static_cast<int>(d.matrix.column_count());
  std::string s = "<svg id=\"matrix-overlay\" class=\"overlay\" viewBox=\"0 0 " + std::to_string(C) + " " +
                  std::to_string(R) + "\" preserveAspectRatio=\"none\" aria-hidden=\"true\">";
  for (int r = 1; r < R; ++r)
    if (d.matrix.rows[r].triangle != d.matrix.rows[r - 1].triangle)
      s += "<line x1=\"0\" x2=\"" + std::to_string(C) + "\" y1=\"" + std::to_string(r) + "\" y2=\"" +
           std::to_string(r) + "\" class=\"block\"/>";
  s += "<rect id=\"mx-row\" class=\"band\" data-row=\"" + std::to_string(d.row) + "\" x=\"0\" y=\"" +
       std::to_string(d.row) + "\" width=\"" + std::to_string(C) + "\" height=\"1\"/>";
  s += "<rect id=\"mx-col\" class=\"band\" data-col=\"" + std::to_string(d.column) + "\" x=\"" +
       std::to_string(d.column) + "\" y=\"0\" width=\"1\" height=\"" + std::to_string(R) + "\"/>";
  s += "<rect id=\"mx-cross\" class=\"cross\" x=\"" + std::to_string(d.column) + "\" y=\"" + std::to_string(d.row) +
       "\" width=\"1\" height=\"1\"/>";
  return s + "</svg>";
}

namespace {

// A small line chart: series of (x, y) points, y on a log scale when `log_y`.
struct Series {
  std::string name, colour;
  std::vector<std::pair<double, double>> points;
};
std::string chart(const std::vector<Series>& series, const std::string& xlabel, const std::string& ylabel,
                  bool log_y, double shade_to_x) {
  const double W = 480, H = 270, l = 64, r = 16, t = 14, b = 40;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Series& s : series)
    for (auto [x, y] : s.points) {
      if (log_y && !(y > 0)) continue;
      const double yy = log_y ? std::log10(y) : y;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, yy), y1 = std::max(y1, yy);
    }
  if (x0 > x1) return "";
  if (x1 == x0) x1 = x0 + 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  auto X = [&](double x) { return l + (x - x0) / (x1 - x0) * (W - l - r); };
  auto Y = [&](double y) { return t + (1 - ((log_y ? std::log10(y) : y) - y0) / (y1 - y0)) * (H - t - b); };
  std::string s = "<svg class=\"chart\" viewBox=\"0 0 480 270\" width=\"480\" height=\"270\" role=\"img\">";
  if (shade_to_x >= x0)
    s += "<rect x=\"" + f1(X(x0) - 4) + "\" y=\"" + f1(t) + "\" width=\"" + f1(X(std::min(shade_to_x, x1)) - X(x0) + 8) +
         "\" height=\"" + f1(H - t - b) + "\" class=\"kept\"/>";
  s += line(l, H - b, W - r, H - b, "axisline") + line(l, t, l, H - b, "axisline");
  std::vector<double> ticks;
  if (log_y) {
    const int e0 = static_cast<int>(std::ceil(y0 - 1e-9)), e1 = static_cast<int>(std::floor(y1 + 1e-9));
    const int step = std::max(1, (e1 - e0 + 5) / 6);
    for (int e = e0; e <= e1; e += step) ticks.push_back(std::pow(10.0, e));
    if (ticks.size() < 2) ticks = {std::pow(10.0, y0), std::pow(10.0, y1)};
  } else {
    for (int k = 0; k <= 4; ++k) ticks.push_back(y0 + (y1 - y0) * k / 4);
  }
  for (double v : ticks) {
    std::string label = num(v, 3);
    const double e = std::log10(v);
    if (log_y && std::abs(e - std::round(e)) < 1e-9) label = "1e" + std::to_string(static_cast<int>(std::round(e)));
    s += text(l - 6, Y(v) + 4, label, "tick end") + line(l, Y(v), W - r, Y(v), "grid");
  }
  double last = -1e300;
  for (int k = 0; k <= 4; ++k) {
    const double xx = std::round(x0 + (x1 - x0) * k / 4);
    if (xx == last) continue;  // integer ticks only (indices, iterations)
    last = xx;
    s += text(X(xx), H - b + 16, num(xx, 4), "tick middle");
  }
  s += text((l + W - r) / 2, H - 6, xlabel, "small middle") +
       "<text transform=\"translate(14," + f1((t + H - b) / 2) + ") rotate(-90)\" class=\"small middle\">" +
       html_escape(ylabel) + "</text>";
  double ly = t + 12;
  for (const Series& sr : series) {
    std::string pts;
    for (auto [x, y] : sr.points)
      if (!log_y || y > 0) pts += f1(X(x)) + "," + f1(Y(y)) + " ";
    s += "<polyline fill=\"none\" stroke=\"" + sr.colour + "\" stroke-width=\"1.6\" points=\"" + pts + "\"/>";
    if (sr.points.size() <= 40)
      for (auto [x, y] : sr.points)
        if (!log_y || y > 0) s += "<circle cx=\"" + f1(X(x)) + "\" cy=\"" + f1(Y(y)) + "\" r=\"2.2\" fill=\"" + sr.colour + "\"/>";
    s += "<rect x=\"" + f1(W - r - 120) + "\" y=\"" + f1(ly - 8) + "\" width=\"10\" height=\"10\" fill=\"" + sr.colour +
         "\"/>" + text(W - r - 106, ly + 1, sr.name, "small");
    ly += 15;
  }
  return s + "</svg>";
}

const char* kChannelColour[3] = {"#d33", "#2a2", "#36d"};
const char* kChannelName[3] = {"R channel", "G channel", "B channel"};

}  // namespace

std::string svg_spectrum(const ExplainData& d) {
  std::vector<Series> series;
  for (int c = 0; c < 3; ++c) {
    Series s{kChannelName[c], kChannelColour[c], {}};
    for (Eigen::Index k = 0; k < d.spectrum[c].size(); ++k) s.points.push_back({double(k + 1), d.spectrum[c](k)});
    series.push_back(std::move(s));
  }
  return chart(series, "index k of the singular value", "singular value (log scale)", true, d.rank);
}

std::string svg_trace(const ExplainData& d) {
  std::vector<Series> series;
  if (d.method == "nmf") {
    for (int c = 0; c < 3; ++c) {
      Series s{kChannelName[c], kChannelColour[c], {}};
      for (const factor::TraceStep& t : d.trace[c])
        if (t.kind == factor::TraceStep::Kind::nmf_init || t.kind == factor::TraceStep::Kind::nmf_step)
          s.points.push_back({double(t.iteration), t.rel_error});
      series.push_back(std::move(s));
    }
    return chart(series, "NMF sweep (HALS)", "relative error", true, -1);
  }
  if (d.method == "power") {
    // Green channel: every term's Rayleigh quotient (the sigma estimate) by iteration.
    const char* colours[] = {"#c60", "#08a", "#a0a", "#580", "#555", "#a50"};
    int term = -1;
    for (const factor::TraceStep& t : d.trace[1]) {
      if (t.kind != factor::TraceStep::Kind::power_step) continue;
      if (t.term != term) {
        term = t.term;
        series.push_back({"term " + std::to_string(term + 1), colours[term % 6], {}});
      }
      series.back().points.push_back({double(t.iteration), t.rayleigh});
    }
    return chart(series, "power iteration (G channel)", "Rayleigh quotient u^T R v", false, -1);
  }
  return "";
}

}  // namespace lfm
