// `lfm explain`, step 2: the model as a wireframe seen by the page camera (the real camera's
// projection, calibration.h), the chosen triangle blinking, its vertex rings filled, and the
// rig seen from beside the triangle with the cameras that see it. The page's script redraws
// both with the same arithmetic when W, S, A, D rotate the model or = and - zoom; without the
// script these static drawings are the picture.
#include "ref/base/json_text.h"
#include "ref/explain/explain_steps.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace lfm {

namespace {

std::string f1(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", x);
  return b;
}

std::string polygon(const std::array<Eigen::Vector2d, 3>& p, const std::string& cls) {
  std::string s = "<polygon class=\"" + cls + "\" points=\"";
  for (const auto& q : p) s += f1(q.x()) + "," + f1(q.y()) + " ";
  return s + "\"/>";
}

// The wireframe's view box: the crop around D, widened for context.
// The wireframe's overview of the whole model (its corner): its size in CSS pixels, and the
// margin around the model's extent, relative to it (the script uses the same 0.04).
constexpr int kOverviewPx = 110;
constexpr double kOverviewMargin = 0.04;

std::array<double, 3> wire_view(const ExplainData& d) {
  const double side = d.crop[2] * 3.5;
  return {d.crop[0] + d.crop[2] / 2.0 - side / 2, d.crop[1] + d.crop[3] / 2.0 - side / 2, side};
}

// The rig drawing's axes: the triangle's normal up, its vertex's tangent to the right.
struct RigAxes {
  Eigen::Vector3d origin, right, up, toward;
  double scale = 1;
};
RigAxes rig_axes(const ExplainData& d) {
  RigAxes a;
  const auto& T = d.in.mesh.triangles[d.triangle];
  a.origin = (d.in.mesh.vertices[T[0]] + d.in.mesh.vertices[T[1]] + d.in.mesh.vertices[T[2]]) / 3.0;
  a.up = d.in.frames.face_normals[d.triangle];
  const Eigen::Vector3d x = d.in.frames.tangents[d.vertex];
  a.right = (x - x.dot(a.up) * a.up).normalized();
  a.toward = a.right.cross(a.up);
  double far = 1e-9;
  for (const CameraView& c : d.in.calibration.views) far = std::max(far, (c.center() - a.origin).norm());
  a.scale = 190 / far;
  return a;
}

}  // namespace

std::string svg_wireframe(const ExplainData& d) {
  const CameraView& cam = d.in.calibration.views[d.camera];
  const Mesh& mesh = d.in.mesh;
  std::vector<Eigen::Vector2d> px(mesh.vertices.size());
  std::vector<char> ok(mesh.vertices.size(), 0);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto p = cam.project(mesh.vertices[v]);
    if (p) px[v] = *p, ok[v] = 1;
  }
  const Eigen::Vector3d C = cam.center();
  auto facing = [&](int t) {
    const auto& tri = mesh.triangles[t];
    if (!ok[tri[0]] || !ok[tri[1]] || !ok[tri[2]]) return false;
    const Eigen::Vector3d c = (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
    return (C - c).dot(d.in.frames.face_normals[t]) > 0;
  };
  std::set<std::pair<int, int>> edges;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t)
    if (facing(t))
      for (int e = 0; e < 3; ++e) {
        const int a = mesh.triangles[t][e], b = mesh.triangles[t][(e + 1) % 3];
        edges.insert({std::min(a, b), std::max(a, b)});
      }
  const auto vb = wire_view(d);
  // The whole model, for the overview in the panel's corner: the facing triangles' corners.
  double x0 = vb[0], y0 = vb[1], x1 = vb[0] + vb[2], y1 = vb[1] + vb[2];
  for (const auto& [a, b] : edges)
    for (int v : {a, b})
      x0 = std::min(x0, px[v].x()), y0 = std::min(y0, px[v].y()), x1 = std::max(x1, px[v].x()), y1 = std::max(y1, px[v].y());
  const double side = std::max(x1 - x0, y1 - y0) * (1 + 2 * kOverviewMargin);
  const double ox = (x0 + x1) / 2 - side / 2, oy = (y0 + y1) / 2 - side / 2;
  std::string s = "<div class=\"wirebox\"><svg id=\"wireframe\" class=\"wire\" viewBox=\"" + f1(vb[0]) + " " + f1(vb[1]) + " " + f1(vb[2]) +
                  " " + f1(vb[2]) + "\" width=\"440\" height=\"440\" role=\"img\" aria-label=\"wireframe\">";
  s += "<rect x=\"" + f1(vb[0]) + "\" y=\"" + f1(vb[1]) + "\" width=\"" + f1(vb[2]) + "\" height=\"" + f1(vb[2]) +
       "\" class=\"wirebg\"/><g id=\"wf-ring\">";
  for (int t : d.neighbourhood)
    if (facing(t) && t != d.triangle)
      s += polygon({px[mesh.triangles[t][0]], px[mesh.triangles[t][1]], px[mesh.triangles[t][2]]}, "ring");
  s += "</g><path id=\"wf-edges\" class=\"wireedges\" d=\"";
  for (const auto& [a, b] : edges) s += "M" + f1(px[a].x()) + " " + f1(px[a].y()) + "L" + f1(px[b].x()) + " " + f1(px[b].y());
  const auto& T = mesh.triangles[d.triangle];
  s += "\"/>" + polygon({px[T[0]], px[T[1]], px[T[2]]}, "chosen blink") ;
  s += "<circle id=\"wf-vertex\" cx=\"" + f1(px[d.vertex].x()) + "\" cy=\"" + f1(px[d.vertex].y()) + "\" r=\"" +
       f1(vb[2] / 110) + "\" class=\"vertexdot\"/>";
  s += "</svg>";
  // The overview: the same drawing (<use>), the whole model, the panel's view framed; the script
  // keeps both in step when the keys turn or zoom. It takes no clicks (the wireframe does).
  const Eigen::Vector2d c = (px[T[0]] + px[T[1]] + px[T[2]]) / 3.0;
  s += "<svg id=\"wf-overview\" class=\"overview\" viewBox=\"" + f1(ox) + " " + f1(oy) + " " + f1(side) + " " + f1(side) +
       "\" width=\"" + std::to_string(kOverviewPx) + "\" height=\"" + std::to_string(kOverviewPx) +
       "\" aria-label=\"the whole model\"><rect id=\"wf-overview-bg\" x=\"" + f1(ox) + "\" y=\"" + f1(oy) + "\" width=\"" +
       f1(side) + "\" height=\"" + f1(side) + "\" class=\"obg\"/><use id=\"wf-overview-edges\" href=\"#wf-edges\" fill=\"none\" stroke=\"#777\" stroke-width=\"" +
       f1(side / kOverviewPx) + "\"/><circle id=\"wf-overview-dot\" cx=\"" +
       f1(c.x()) + "\" cy=\"" + f1(c.y()) + "\" r=\"" + f1(side / 40) + "\" class=\"dot\"/><rect id=\"wf-overview-frame\" x=\"" +
       f1(vb[0]) + "\" y=\"" + f1(vb[1]) + "\" width=\"" + f1(vb[2]) + "\" height=\"" + f1(vb[2]) + "\" class=\"frame\"/></svg>";
  return s + "</div><p id=\"wf-pick\" class=\"pick\"></p>";
}

std::string svg_rig(const ExplainData& d) {
  const RigAxes a = rig_axes(d);
  auto P = [&](const Eigen::Vector3d& X) -> Eigen::Vector2d {
    const Eigen::Vector3d q = X - a.origin;
    return {220 + a.scale * q.dot(a.right), 220 - a.scale * q.dot(a.up)};
  };
  const Mesh& mesh = d.in.mesh;
  std::string s = "<svg id=\"rig\" class=\"rig\" viewBox=\"0 0 440 440\" width=\"440\" height=\"440\" role=\"img\" "
                  "aria-label=\"cameras\"><rect x=\"0\" y=\"0\" width=\"440\" height=\"440\" class=\"wirebg\"/>";
  s += "<line x1=\"10\" y1=\"220\" x2=\"430\" y2=\"220\" class=\"horizon\" id=\"rig-horizon\"/>";
  std::set<std::pair<int, int>> edges;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t)
    if (d.in.frames.face_normals[t].dot(a.toward) > 0)
      for (int e = 0; e < 3; ++e) {
        const int u = mesh.triangles[t][e], v = mesh.triangles[t][(e + 1) % 3];
        edges.insert({std::min(u, v), std::max(u, v)});
      }
  s += "<path id=\"rig-mesh\" class=\"rigmesh\" d=\"";
  for (const auto& [u, v] : edges) {
    const Eigen::Vector2d p = P(mesh.vertices[u]), q = P(mesh.vertices[v]);
    s += "M" + f1(p.x()) + " " + f1(p.y()) + "L" + f1(q.x()) + " " + f1(q.y());
  }
  s += "\"/><g id=\"rig-cams\">";
  const Eigen::Vector2d O = P(a.origin);
  for (int u = 0; u < d.vis.views; ++u) {
    const Eigen::Vector3d Cc = d.in.calibration.views[u].center();
    const Eigen::Vector2d c = P(Cc);
    const bool seen = d.vis(u, d.triangle);
    const bool behind = (Cc - a.origin).dot(a.toward) < 0;
    if (seen)
      s += "<line x1=\"" + f1(O.x()) + "\" y1=\"" + f1(O.y()) + "\" x2=\"" + f1(c.x()) + "\" y2=\"" + f1(c.y()) +
           "\" class=\"ray\"/>";
    s += "<circle cx=\"" + f1(c.x()) + "\" cy=\"" + f1(c.y()) + "\" r=\"" + (seen ? "4" : "3") + "\" class=\"" +
         (seen ? "cam seen" : "cam") + (behind ? " behind" : "") + (u == d.camera ? " page" : "") +
         "\"><title>view " + std::to_string(u) + (seen ? ": sees the triangle" : "") + "</title></circle>";
  }
  s += "</g><circle cx=\"" + f1(O.x()) + "\" cy=\"" + f1(O.y()) + "\" r=\"4\" class=\"tri-dot\" id=\"rig-tri\"/>";
  return s + "</svg>";
}

std::string mesh_json(const ExplainData& d) {
  using nlohmann::json;
  const CameraView& cam = d.in.calibration.views[d.camera];
  auto r6 = [](double x) { return std::round(x * 1e6) / 1e6; };
  json v = json::array(), t = json::array(), n = json::array();
  for (const auto& p : d.in.mesh.vertices) v.push_back({r6(p.x()), r6(p.y()), r6(p.z())});
  for (const auto& tri : d.in.mesh.triangles) t.push_back({tri[0], tri[1], tri[2]});
  json R = json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.push_back(cam.R(i, j));
  const RigAxes a = rig_axes(d);
  auto vec = [](const Eigen::Vector3d& x) { return json{x.x(), x.y(), x.z()}; };
  json cams = json::array();
  for (int u = 0; u < d.vis.views; ++u) {
    const Eigen::Vector3d c = d.in.calibration.views[u].center();
    cams.push_back({r6(c.x()), r6(c.y()), r6(c.z()), d.vis(u, d.triangle) ? 1 : 0});
  }
  const auto& T = d.in.mesh.triangles[d.triangle];
  const Eigen::Vector3d centroid = (d.in.mesh.vertices[T[0]] + d.in.mesh.vertices[T[1]] + d.in.mesh.vertices[T[2]]) / 3.0;
  const auto vb = wire_view(d);
  json j = {{"v", v}, {"t", t}, {"D", d.neighbourhood}, {"T", d.triangle}, {"vertex", d.vertex},
            {"centroid", vec(centroid)},
            {"cam", {{"R", R}, {"t", vec(cam.t)}, {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy},
                     {"skew", cam.skew}, {"C", vec(cam.center())}}},
            {"view", {vb[0], vb[1], vb[2]}},
            {"rig", {{"o", vec(a.origin)}, {"right", vec(a.right)}, {"up", vec(a.up)}, {"scale", a.scale},
                     {"cams", cams}, {"page", d.camera}}}};
  // Step 2's click: the other pages of this run, and the command that makes any other triangle's.
  json pages = nullptr;
  for (const auto& [tri, file] : d.pages)
    if (tri != d.triangle) {
      if (pages.is_null()) pages = json::object();
      pages[std::to_string(tri)] = file;
    }
  j["pages"] = pages;
  j["remake"] = "make its page with lfm explain " + d.input + " --triangle TRIANGLE --out DIR, or name it in --triangles";
  std::string s = lfm::json_text(j);
  // Inside <script type="application/json">: a "</" would end the element.
  for (std::size_t p = s.find("</"); p != std::string::npos; p = s.find("</", p)) s.replace(p, 2, "<\\/");
  return s;
}

}  // namespace lfm
