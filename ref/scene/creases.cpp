#include "ref/scene/creases.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <utility>
#include <vector>

namespace lfm {

namespace {

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Whether triangle a runs the directed edge (p, q) (rather than (q, p)).
bool runs(const std::array<int, 3>& t, int p, int q) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == p && t[(k + 1) % 3] == q) return true;
  return false;
}

// Unit face normals (zero for a degenerate triangle).
std::vector<Eigen::Vector3d> unit_normals(const Mesh& mesh) {
  std::vector<Eigen::Vector3d> normal(mesh.triangles.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    const Eigen::Vector3d c = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    if (c.norm() > 0) normal[i] = c.normalized();  // a zero normal never makes a crease
  }
  return normal;
}

// Edges as (lower vertex, higher vertex, triangle), sorted: the triangles of each edge.
std::vector<std::array<int, 3>> sorted_edges(const Mesh& mesh) {
  std::vector<std::array<int, 3>> edges;
  edges.reserve(mesh.triangles.size() * 3);
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const int p = mesh.triangles[i][k], q = mesh.triangles[i][(k + 1) % 3];
      edges.push_back({std::min(p, q), std::max(p, q), static_cast<int>(i)});
    }
  std::sort(edges.begin(), edges.end());
  return edges;
}

// The cosine of the angle between triangles a's and b's normals across edge (p, q), with b's
// flipped where both run the edge the same way.
double edge_cosine(const Mesh& mesh, const std::vector<Eigen::Vector3d>& normal, int a, int b, int p, int q) {
  const double sign = runs(mesh.triangles[a], p, q) == runs(mesh.triangles[b], p, q) ? -1.0 : 1.0;
  return sign * normal[a].dot(normal[b]);
}

double cos_deg(double deg) { return std::cos(deg * std::numbers::pi / 180.0); }

}  // namespace

EdgeAngleCount count_edges_between(const Mesh& mesh, double lo_deg, double hi_deg) {
  const std::vector<Eigen::Vector3d> normal = unit_normals(mesh);
  const std::vector<std::array<int, 3>> edges = sorted_edges(mesh);
  const double cos_lo = cos_deg(lo_deg), cos_hi = cos_deg(hi_deg);
  EdgeAngleCount r;
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t f = e;
    while (f < edges.size() && edges[f][0] == edges[e][0] && edges[f][1] == edges[e][1]) ++f;
    ++r.edges;
    const int a = edges[e][2], b = edges[e + 1 < f ? e + 1 : e][2];
    if (f - e == 2 && !normal[a].isZero() && !normal[b].isZero()) {
      ++r.two_faced;
      // split_creases' test: a crease above angle A when the cosine is below cos(A).
      const double c = edge_cosine(mesh, normal, a, b, edges[e][0], edges[e][1]);
      if (c < cos_lo && !(c < cos_hi)) ++r.between;
    }
    e = f;
  }
  return r;
}

Mesh split_sheets(const Mesh& mesh, const SheetLabeller& sheets, CreaseReport* report) {
  const std::size_t nt = mesh.triangles.size(), nv = mesh.vertices.size();
  std::vector<std::vector<int>> ring(nv);
  for (std::size_t i = 0; i < nt; ++i)
    for (int v : mesh.triangles[i])
      if (ring[v].empty() || ring[v].back() != static_cast<int>(i)) ring[v].push_back(static_cast<int>(i));
  CreaseReport r = report ? *report : CreaseReport{};
  r.vertices_split = r.vertices_added = 0;
  Mesh out = mesh;
  int next = static_cast<int>(nv);
  std::vector<int> label;
  for (std::size_t v = 0; v < nv; ++v) {
    const std::vector<int>& ts = ring[v];
    if (ts.size() < 2) continue;
    label.assign(ts.size(), 0);
    sheets(static_cast<int>(v), ts, label);
    // Sheets in order of their lowest triangle (ts is ascending): the first keeps v.
    std::vector<std::pair<int, int>> sheet_vertex;  // (label, vertex index)
    for (std::size_t i = 0; i < ts.size(); ++i) {
      auto it = std::find_if(sheet_vertex.begin(), sheet_vertex.end(), [&](const auto& p) { return p.first == label[i]; });
      if (it == sheet_vertex.end()) {
        sheet_vertex.emplace_back(label[i], sheet_vertex.empty() ? static_cast<int>(v) : next++);
        if (sheet_vertex.size() > 1) out.vertices.push_back(mesh.vertices[v]);
        it = sheet_vertex.end() - 1;
      }
      for (int& c : out.triangles[ts[i]])
        if (c == static_cast<int>(v)) c = it->second;
    }
    if (sheet_vertex.size() > 1) {
      ++r.vertices_split;
      r.vertices_added += sheet_vertex.size() - 1;
    }
  }
  if (report) *report = r;
  return out;
}

Mesh split_creases(const Mesh& mesh, double angle_deg, CreaseReport* report) {
  const std::size_t nt = mesh.triangles.size();
  const double cos_limit = cos_deg(angle_deg);
  const std::vector<Eigen::Vector3d> normal = unit_normals(mesh);
  const std::vector<std::array<int, 3>> edges = sorted_edges(mesh);
  auto crease = [&](int a, int b, int p, int q) {
    if (normal[a].isZero() || normal[b].isZero()) return false;
    return edge_cosine(mesh, normal, a, b, p, q) < cos_limit;
  };
  CreaseReport r;
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t f = e;
    while (f < edges.size() && edges[f][0] == edges[e][0] && edges[f][1] == edges[e][1]) ++f;
    for (std::size_t a = e; a < f; ++a)
      for (std::size_t b = a + 1; b < f; ++b)
        if (crease(edges[a][2], edges[b][2], edges[e][0], edges[e][1])) ++r.crease_edges;
    e = f;
  }
  // Per vertex: its ring's triangles joined across its non-crease edges (union-find).
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  const SheetLabeller sheets = [&](int v, const std::vector<int>& ts, std::vector<int>& label) {
    for (int t : ts) parent[t] = t;
    for (int t : ts)
      for (int w : mesh.triangles[t]) {
        if (w == v) continue;
        const std::array<int, 3> lo{std::min(v, w), std::max(v, w), -1};
        for (auto it = std::lower_bound(edges.begin(), edges.end(), lo);
             it != edges.end() && (*it)[0] == lo[0] && (*it)[1] == lo[1]; ++it) {
          const int u = (*it)[2];
          if (u <= t || !std::binary_search(ts.begin(), ts.end(), u)) continue;
          if (!crease(t, u, lo[0], lo[1])) parent[find(parent, t)] = find(parent, u);
        }
      }
    for (std::size_t i = 0; i < ts.size(); ++i) label[i] = find(parent, ts[i]);
  };
  return split_sheets(mesh, sheets, report ? (*report = r, report) : nullptr);
}

}  // namespace lfm
