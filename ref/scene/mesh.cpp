// ParseSDF: OBJ through tinyobjloader, OFF/PLY/STL through CGAL's polygon-soup IO, then one
// cleaning routine (rules in mesh.h) for every format.
#include "ref/scene/mesh.h"

#include "ref/base/files.h"
#include "ref/scene/mesh_scan.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace lfm {
namespace {

// At most this many concrete examples per report: enough to find the element, short to read.
constexpr std::size_t kMaxNotes = 8;

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw std::runtime_error(file + ": " + what);
}

void note(MeshReport* r, const std::string& s) {
  if (r && r->notes.size() < kMaxNotes) r->notes.push_back(s);
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// OBJ statements lfm knows (the OBJ spec's keywords); any other line is counted and noted,
// never skipped silently. Only v and f matter to a mesh; the others are read and ignored.
bool known_obj_statement(std::string_view t) {
  static const char* const known[] = {
      "v", "vt", "vn", "vp", "f", "fo", "l", "p", "g", "o", "s", "mg", "mtllib", "usemtl",
      "usemap", "maplib", "lod", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj",
      "ctech", "stech", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm",
      "trim", "hole", "scrv", "sp", "end", "con", "call", "csh"};
  for (const char* k : known)
    if (t == k) return true;
  return false;
}

// What the line scan of an OBJ file finds before tinyobjloader parses it.
struct ObjScan {
  std::vector<Eigen::Vector3d> vertices;  // exactly parsed `v` lines
  std::vector<std::size_t> face_lines;     // line number of every `f` line, in file order
  std::size_t faces_too_few_corners = 0;
  std::vector<std::string> face_notes;     // "line 4: face 1 has 2 corners: dropped"
  std::size_t lines_not_understood = 0;
  std::string first_not_understood;        // "line 7: 'foo bar'"
};

// tinyobjloader turns an unparsable coordinate ("nan", "1e999") into 0 without a warning, so
// the `v` lines are checked here first: the error then names the line and the vertex.
// It also rounds some 17-digit coordinates differently from the nearest double, so these
// exactly parsed (std::from_chars) values replace its own: write_obj -> ParseSDF is exact.
// Face corners are checked here too, so an error names the line and the file's own index
// (OBJ counts vertices from 1; a negative index counts back from the last vertex so far).
ObjScan scan_obj(const std::string& path) {
  ObjScan scan;
  std::ifstream in(path);
  if (!in) fail(path, "cannot open the file (does it exist and is it readable?)");
  std::string line;
  std::size_t line_no = 0;
  struct Pending {
    std::size_t line;
    long long index;
    std::string token;
    std::size_t face, corner;
  };
  std::vector<Pending> positive;  // checked once the vertex count is known
  while (std::getline(in, line)) {
    ++line_no;
    auto toks = split_whitespace(line);
    if (toks.empty() || toks[0][0] == '#') continue;
    if (toks[0] == "v") {
      const std::size_t vertex = scan.vertices.size();
      if (toks.size() < 4)
        fail(path, "line " + std::to_string(line_no) + ": vertex " + std::to_string(vertex + 1) +
                       " has fewer than 3 coordinates");
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        double v;
        if (!parse_mesh_number(toks[1 + k], v) || !std::isfinite(v))
          fail(path, "line " + std::to_string(line_no) + ": vertex " + std::to_string(vertex + 1) +
                         " coordinate " + "xyz"[k] + " = '" + std::string(toks[1 + k]) +
                         "' is not a finite number");
        p[k] = v;
      }
      scan.vertices.push_back(p);
    } else if (toks[0] == "f") {
      const std::size_t face = scan.face_lines.size();
      scan.face_lines.push_back(line_no);
      const std::size_t corners = toks.size() - 1;
      if (corners > kMaxObjFaceCorners)
        fail(path, "line " + std::to_string(line_no) + ": face " + std::to_string(face + 1) + " has " +
                       std::to_string(corners) + " corners; tinyobjloader keeps at most " +
                       std::to_string(kMaxObjFaceCorners) +
                       " (kMaxObjFaceCorners): split the polygon, or write the mesh as OFF or PLY");
      if (corners < 3) {
        ++scan.faces_too_few_corners;
        if (scan.face_notes.size() < kMaxNotes)
          scan.face_notes.push_back("line " + std::to_string(line_no) + ": face " +
                                    std::to_string(face + 1) + " has " + std::to_string(corners) +
                                    " corner" + (corners == 1 ? "" : "s") + ": dropped");
      }
      for (std::size_t k = 0; k < corners; ++k) {
        const std::string_view tok = toks[1 + k];
        const std::string_view num = tok.substr(0, tok.find('/'));
        long long idx = 0;
        const auto [end, ec] = std::from_chars(num.data(), num.data() + num.size(), idx);
        const std::string where = "line " + std::to_string(line_no) + ": face " +
                                  std::to_string(face + 1) + " corner " + std::to_string(k + 1) +
                                  " ('" + std::string(tok) + "')";
        if (ec != std::errc() || end != num.data() + num.size() || idx == 0)
          fail(path, where + " is not a vertex index (OBJ indices are 1, 2, ... or -1, -2, ...)");
        if (idx < 0 && -idx > static_cast<long long>(scan.vertices.size()))
          fail(path, where + " counts back " + std::to_string(-idx) + " vertices, but only " +
                         std::to_string(scan.vertices.size()) + " come before this line");
        if (idx > 0) positive.push_back({line_no, idx, std::string(tok), face, k});
      }
    } else if (!known_obj_statement(toks[0])) {
      if (scan.lines_not_understood++ == 0) {
        std::string text = line.substr(0, 60);
        scan.first_not_understood = "line " + std::to_string(line_no) + ": '" + text + "'";
      }
    }
  }
  for (const Pending& p : positive)
    if (p.index > static_cast<long long>(scan.vertices.size()))
      fail(path, "line " + std::to_string(p.line) + ": face " + std::to_string(p.face + 1) +
                     " corner " + std::to_string(p.corner + 1) + " refers to vertex " +
                     std::to_string(p.index) + ", but the file has " +
                     std::to_string(scan.vertices.size()) + " vertices (OBJ counts from 1)");
  return scan;
}

ObjScan read_obj(const std::string& path, std::vector<Eigen::Vector3d>& points,
                 std::vector<std::vector<long long>>& polygons) {
  ObjScan scan = scan_obj(path);
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // one triangulation rule for all formats (mesh.h rule 2)
  config.vertex_color = false;
  config.mtl_search_path = "";
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string err = reader.Error();
    while (!err.empty() && err.back() == '\n') err.pop_back();
    fail(path, "not a readable OBJ file: " + (err.empty() ? std::string("unknown error") : err));
  }
  if (reader.GetAttrib().vertices.size() != 3 * scan.vertices.size())
    fail(path, "tinyobjloader found " + std::to_string(reader.GetAttrib().vertices.size() / 3) +
                   " vertices, the line scan " + std::to_string(scan.vertices.size()) +
                   " (a 'v' line continued with '\\'?)");
  points = scan.vertices;
  for (const auto& shape : reader.GetShapes()) {
    std::size_t offset = 0;
    for (unsigned char n : shape.mesh.num_face_vertices) {
      std::vector<long long> poly(n);
      for (unsigned k = 0; k < n; ++k) poly[k] = shape.mesh.indices[offset + k].vertex_index;
      offset += n;
      if (n >= 3) polygons.push_back(std::move(poly));  // shorter faces: counted by the scan
    }
  }
  return scan;
}

// Why CGAL rejected an OFF file: the scan's finding, or a note that the scan found nothing.
std::string diagnose_off(const std::string& path, const std::string& bytes) {
  return (is_binary_off(bytes) ? binary_off_problem(bytes) : text_off_problem(path))
      .value_or("CGAL's OFF reader rejected the file (no malformed line found by lfm's scan; "
                "is it an unusual variant?)");
}

void read_with_cgal(const std::string& path, std::vector<Eigen::Vector3d>& points,
                    std::vector<std::vector<long long>>& polygons) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  std::vector<Point> pts;
  std::vector<std::vector<std::size_t>> polys;
  if (!std::filesystem::exists(path)) fail(path, "file does not exist");
  // CGAL's OFF and PLY readers size arrays from the counts a file claims before they read what
  // those count: a 30-byte file claiming 10^8 vertices would allocate gigabytes. The scans of
  // mesh_scan.h check every count against the named maxima and the bytes that back it first.
  const std::string ext = lower_extension(path);
  std::string bytes;
  if (ext == ".off" || ext == ".ply") {
    bytes = read_file(path);
    const std::optional<std::string> problem =
        ext == ".ply" ? ply_problem(bytes) : is_binary_off(bytes) ? binary_off_problem(bytes) : text_off_problem(path);
    if (problem) fail(path, *problem);
  }
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, pts, polys);
  } catch (const std::exception& e) {
    fail(path, std::string("CGAL could not read it: ") + e.what());
  }
  if (!ok) {
    if (ext == ".off") fail(path, diagnose_off(path, bytes));
    fail(path, "CGAL could not read it as " + lower_extension(path).substr(1) +
                   " (malformed header, truncated data or unsupported property layout)");
  }
  points.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    points[i] = Eigen::Vector3d(pts[i].x(), pts[i].y(), pts[i].z());
  polygons.reserve(polys.size());
  for (const auto& p : polys) polygons.emplace_back(p.begin(), p.end());
}

struct Vec3Hash {
  std::size_t operator()(const Eigen::Vector3d& v) const {
    std::size_t h = 0;
    for (int k = 0; k < 3; ++k) {
      double c = v[k] == 0.0 ? 0.0 : v[k];  // +0 and -0 are the same position
      std::uint64_t bits;
      std::memcpy(&bits, &c, sizeof bits);
      h ^= std::hash<std::uint64_t>{}(bits) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    }
    return h;
  }
};
struct Vec3Eq {
  bool operator()(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
  }
};

}  // namespace

std::string MeshReport::warnings() const {
  if (!faces_dropped_too_few_corners && !lines_not_understood) return "";
  std::ostringstream s;
  s << file << ":";
  if (faces_dropped_too_few_corners) s << " " << faces_dropped_too_few_corners << " faces with < 3 corners dropped;";
  if (lines_not_understood) s << " " << lines_not_understood << " lines not understood, ignored;";
  for (const std::string& n : notes) s << " " << n << ";";
  std::string out = s.str();
  out.pop_back();
  return out;
}

std::string MeshReport::summary() const {
  std::ostringstream s;
  s << file << ": " << input_vertices << " vertices, " << input_faces << " faces read; "
    << vertices << " vertices, " << triangles << " triangles kept.";
  if (faces_triangulated) s << " " << faces_triangulated << " polygons fan-triangulated.";
  if (faces_dropped_too_few_corners)
    s << " " << faces_dropped_too_few_corners << " faces with < 3 corners dropped.";
  if (lines_not_understood) s << " " << lines_not_understood << " lines not understood, ignored.";
  if (duplicate_vertices_merged) s << " " << duplicate_vertices_merged << " duplicate vertices merged.";
  if (degenerate_triangles_removed)
    s << " " << degenerate_triangles_removed << " degenerate triangles removed.";
  if (duplicate_triangles_removed)
    s << " " << duplicate_triangles_removed << " duplicate triangles removed.";
  if (unreferenced_vertices_removed)
    s << " " << unreferenced_vertices_removed << " unreferenced vertices removed.";
  if (boundary_edges) s << " Open: " << boundary_edges << " boundary edges.";
  if (non_manifold_edges) s << " " << non_manifold_edges << " non-manifold edges.";
  if (inconsistent_orientation_edges)
    s << " " << inconsistent_orientation_edges << " inconsistently oriented edges.";
  return s.str();
}

Bounds bounds(const Mesh& mesh) {
  Bounds b{Eigen::Vector3d::Constant(0.0), Eigen::Vector3d::Constant(0.0)};
  if (mesh.vertices.empty()) return b;
  b.lo = b.hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    b.lo = b.lo.cwiseMin(v);
    b.hi = b.hi.cwiseMax(v);
  }
  return b;
}

EdgeStats edge_stats(const Mesh& mesh) {
  // key: (min, max) vertex; value: (uses, uses in the min->max direction)
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      ++e.first;
      if (a < b) ++e.second;
    }
  EdgeStats s;
  for (const auto& [key, e] : edges) {
    if (e.first == 1) ++s.boundary;
    if (e.first > 2) ++s.non_manifold;
    if (e.first == 2 && e.second != 1) ++s.inconsistent;
  }
  return s;
}

Mesh clean_polygon_soup(const std::vector<Eigen::Vector3d>& points,
                        const std::vector<std::vector<long long>>& polygons,
                        const std::string& file, MeshReport* report) {
  MeshReport local;
  MeshReport& r = report ? *report : local;
  r = MeshReport{};
  r.file = file;
  r.input_vertices = points.size();
  r.input_faces = polygons.size();
  const long long nv = static_cast<long long>(points.size());

  // Rules 1-3.
  std::vector<std::array<int, 3>> tris;
  std::vector<char> used(points.size(), 0);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const auto& p = polygons[f];
    for (std::size_t k = 0; k < p.size(); ++k)
      if (p[k] < 0 || p[k] >= nv)
        fail(file, "face " + std::to_string(f) + " corner " + std::to_string(k) +
                       " refers to vertex " + std::to_string(p[k]) + ", but the file has " +
                       std::to_string(nv) + " vertices (index out of range)");
    if (p.size() < 3) {
      ++r.faces_dropped_too_few_corners;
      note(&r, "face " + std::to_string(f) + " has " + std::to_string(p.size()) +
                   " corners: dropped");
      continue;
    }
    if (p.size() > 3) ++r.faces_triangulated;
    for (std::size_t k = 1; k + 1 < p.size(); ++k)
      tris.push_back({static_cast<int>(p[0]), static_cast<int>(p[k]), static_cast<int>(p[k + 1])});
    for (long long i : p) used[static_cast<std::size_t>(i)] = 1;
  }
  for (std::size_t i = 0; i < points.size(); ++i)
    if (used[i])
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(points[i][k]))
          fail(file, "vertex " + std::to_string(i) + " coordinate " + "xyz"[k] +
                         " is not a finite number (NaN or Inf) and a face uses it");

  // Rule 4: merge bit-identical positions (first occurrence wins, so the result is
  // independent of hashing order).
  std::vector<int> remap(points.size());
  {
    std::unordered_map<Eigen::Vector3d, int, Vec3Hash, Vec3Eq> first;
    first.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!used[i]) {
        remap[i] = static_cast<int>(i);
        continue;
      }
      auto [it, inserted] = first.emplace(points[i], static_cast<int>(i));
      remap[i] = it->second;
      if (!inserted) {
        ++r.duplicate_vertices_merged;
        if (r.duplicate_vertices_merged <= 2)
          note(&r, "vertex " + std::to_string(i) + " duplicates vertex " +
                       std::to_string(it->second) + ": merged");
      }
    }
  }
  for (auto& t : tris)
    for (int& v : t) v = remap[static_cast<std::size_t>(v)];

  // Rule 5.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (used[i]) {
      lo = lo.cwiseMin(points[i]);
      hi = hi.cwiseMax(points[i]);
    }
  const double diag2 = tris.empty() ? 0.0 : (hi - lo).squaredNorm();
  const double min_area = kDegenerateAreaRelative * diag2;
  std::vector<std::array<int, 3>> kept;
  kept.reserve(tris.size());
  std::map<std::array<int, 3>, std::size_t> seen;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const auto& t = tris[i];
    const double area = 0.5 * (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]).norm();
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area > min_area)) {
      ++r.degenerate_triangles_removed;
      if (r.degenerate_triangles_removed <= 2)
        note(&r, "triangle " + std::to_string(i) + " (vertices " + std::to_string(t[0]) + " " +
                     std::to_string(t[1]) + " " + std::to_string(t[2]) +
                     ") has zero area: removed");
      continue;
    }
    std::array<int, 3> key = t;
    std::sort(key.begin(), key.end());
    if (!seen.emplace(key, i).second) {
      ++r.duplicate_triangles_removed;
      if (r.duplicate_triangles_removed <= 2)
        note(&r, "triangle " + std::to_string(i) + " repeats triangle " +
                     std::to_string(seen[key]) + ": removed");
      continue;
    }
    kept.push_back(t);
  }
  if (kept.empty())
    fail(file, "no usable triangle: " + std::to_string(polygons.size()) + " faces, " +
                   std::to_string(r.degenerate_triangles_removed) +
                   " of the triangles are degenerate (zero area or repeated corners)");

  // Rule 6.
  Mesh mesh;
  std::vector<int> new_index(points.size(), -1);
  for (const auto& t : kept)
    for (int v : t) new_index[static_cast<std::size_t>(v)] = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (new_index[i] == 0) {
      new_index[i] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.push_back(points[i]);
    }
  r.unreferenced_vertices_removed =
      points.size() - mesh.vertices.size() - r.duplicate_vertices_merged;
  mesh.triangles.reserve(kept.size());
  for (const auto& t : kept)
    mesh.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});

  // Rule 7.
  const EdgeStats es = edge_stats(mesh);
  r.boundary_edges = es.boundary;
  r.non_manifold_edges = es.non_manifold;
  r.inconsistent_orientation_edges = es.inconsistent;
  r.vertices = mesh.vertices.size();
  r.triangles = mesh.triangles.size();
  return mesh;
}

Mesh ParseSDF(const std::string& path, MeshReport* report) {
  const std::string ext = lower_extension(path);
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<long long>> polygons;
  std::optional<ObjScan> obj;
  if (ext == ".obj") {
    obj = read_obj(path, points, polygons);
  } else if (ext == ".off" || ext == ".ply" || ext == ".stl") {
    read_with_cgal(path, points, polygons);
  } else {
    fail(path, "unknown mesh format '" + ext + "' (use .obj, .off, .ply or .stl)");
  }
  if (polygons.empty()) fail(path, "the file has no faces (a mesh needs triangles)");
  Mesh mesh = clean_polygon_soup(points, polygons, path, report);
  if (obj && report) {
    // Faces tinyobjloader kept with < 3 corners were never passed on: the scan counted them.
    report->input_faces = obj->face_lines.size();
    report->faces_dropped_too_few_corners += obj->faces_too_few_corners;
    for (const std::string& n : obj->face_notes) note(report, n);
    report->lines_not_understood = obj->lines_not_understood;
    if (obj->lines_not_understood) note(report, obj->first_not_understood + " is not an OBJ statement: ignored");
  }
  return mesh;
}

void write_obj(const Mesh& mesh, const std::string& path) {
  std::string out;
  out.reserve(mesh.vertices.size() * 64 + mesh.triangles.size() * 24);
  out += "# lfm mesh: " + std::to_string(mesh.vertices.size()) + " vertices, " +
         std::to_string(mesh.triangles.size()) + " triangles\n";
  char buf[128];
  for (const auto& v : mesh.vertices) {
    std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", v[0], v[1], v[2]);
    out += buf;
  }
  for (const auto& t : mesh.triangles) {
    std::snprintf(buf, sizeof buf, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    out += buf;
  }
  write_file_atomic(path, out);
}

Mesh subdivide_midpoint(const Mesh& mesh) {
  Mesh out;
  out.vertices = mesh.vertices;
  std::map<std::pair<int, int>, int> midpoint;
  auto mid = [&](int a, int b) {
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const int idx = static_cast<int>(out.vertices.size());
    out.vertices.push_back(0.5 * (mesh.vertices[a] + mesh.vertices[b]));
    midpoint.emplace(key, idx);
    return idx;
  };
  for (const auto& t : mesh.triangles) {
    const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
    out.triangles.push_back({t[0], ab, ca});
    out.triangles.push_back({ab, t[1], bc});
    out.triangles.push_back({ca, bc, t[2]});
    out.triangles.push_back({ab, bc, ca});
  }
  return out;
}

}  // namespace lfm
