#include "ref/scene/auto_case.h"

#include "raster/atomic_file.h"
#include "ref/base/files.h"
#include "ref/base/json_text.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// Messages name the mesh by its file name, not the folder it was read from, so that a table
// made on one machine equals the table made from the same meshes elsewhere.
std::string without_folder(std::string text, const fs::path& path) {
  const std::string full = path.string(), name = path.filename().string();
  if (full == name || full.empty()) return text;
  for (std::size_t at = text.find(full); at != std::string::npos; at = text.find(full, at + name.size()))
    text.replace(at, full.size(), name);
  return text;
}

void add_note(std::string& notes, const std::string& note) {
  notes += (notes.empty() ? "" : "; ") + note;
}

// Six times the signed volume enclosed by a closed, consistently oriented mesh (positive when
// the front sides face outward), about the bounding box's centre for accuracy.
double signed_volume6(const Mesh& m) {
  const Eigen::Vector3d c = bounds(m).center();
  double v = 0;
  for (const auto& t : m.triangles)
    v += (m.vertices[t[0]] - c).dot((m.vertices[t[1]] - c).cross(m.vertices[t[2]] - c));
  return v;
}

nlohmann::json vec(double x, double y, double z) { return nlohmann::json::array({x, y, z}); }

}  // namespace

MeshVerdict mesh_verdict(const fs::path& path, std::size_t max_triangles) {
  MeshVerdict v;
  try {
    v.mesh = ParseSDF(path.string(), &v.report);
  } catch (const std::exception& e) {
    v.reason = "unreadable: " + without_folder(e.what(), path);
    return v;
  }
  const MeshReport& r = v.report;
  auto n = [](std::size_t k) { return std::to_string(k); };
  if (!r.warnings().empty())
    v.reason = "dropped parts: " + without_folder(r.warnings(), path);
  else if (r.boundary_edges)
    v.reason = "open: " + n(r.boundary_edges) + " boundary edges";
  else if (r.non_manifold_edges)
    v.reason = "non-manifold: " + n(r.non_manifold_edges) + " edges used by more than 2 triangles";
  else if (r.inconsistent_orientation_edges)
    v.reason = "inconsistently oriented: " + n(r.inconsistent_orientation_edges) + " edges";
  else if (r.degenerate_triangles_removed || r.duplicate_triangles_removed)
    v.reason = "degenerate: " + n(r.degenerate_triangles_removed) + " zero-area and " +
               n(r.duplicate_triangles_removed) + " duplicate triangles removed";
  else if (r.triangles > max_triangles)
    v.reason = "too large: " + n(r.triangles) + " triangles, more than " + n(max_triangles);
  if (r.faces_triangulated) add_note(v.notes, n(r.faces_triangulated) + " polygons fan-triangulated");
  if (r.duplicate_vertices_merged) add_note(v.notes, n(r.duplicate_vertices_merged) + " duplicate vertices merged");
  if (r.unreferenced_vertices_removed)
    add_note(v.notes, n(r.unreferenced_vertices_removed) + " unreferenced vertices removed");
  if (!v.reason.empty()) return v;
  if (signed_volume6(v.mesh) < 0) {
    for (auto& t : v.mesh.triangles) std::swap(t[1], t[2]);
    add_note(v.notes, "inside out: every triangle turned around");
  }
  v.usable = true;
  return v;
}

Mesh normalize_mesh(const Mesh& mesh) {
  const Eigen::Vector3d c = bounds(mesh).center();
  double radius = 0;
  for (const auto& p : mesh.vertices) radius = std::max(radius, (p - c).norm());
  if (!(radius > 0)) throw std::runtime_error("the mesh has no extent (every vertex at one point)");
  Mesh out = mesh;
  for (auto& p : out.vertices) p = (p - c) / radius;
  return out;
}

std::string auto_case_material(const AutoCaseOptions& options) {
  using nlohmann::json;
  if (options.material_file.empty()) return lfm::json_text(json::parse(kAutoMaterialJson));
  const std::string text = read_file(options.material_file);
  json material;
  try {
    material = json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(options.material_file.string() + " (--material): not JSON: " + e.what() +
                             "; give an object in the case file's \"material\" format");
  }
  if (!material.is_object())
    throw std::runtime_error(options.material_file.string() + " (--material): expected a JSON object "
                             "in the case file's \"material\" format (ref/scene/README.md \"Cases\")");
  return lfm::json_text(material);
}

Case auto_case(const Mesh& mesh, const std::string& name, const fs::path& dir,
               const AutoCaseOptions& options) {
  using nlohmann::json;
  const json material = json::parse(auto_case_material(options));
  const double distance =
      1.0 / (kAutoFrameFill * std::sin(kAutoFovDeg / 2 * std::numbers::pi / 180));
  // Held-out directions: the bunny case's render cameras relative to its centre (0, 4.85, 0).
  auto at = [&](double x, double y, double z, double scale) {
    const double n = std::sqrt(x * x + y * y + z * z);
    return vec(x / n * distance * scale, y / n * distance * scale, z / n * distance * scale);
  };
  const json c = {
      {"name", name},
      {"description", "derived from the mesh by lfm library (ref/scene/auto_case.h)"},
      {"mesh", "mesh.obj"},
      {"background", vec(0, 0, 0)},
      {"material", material},
      {"rig", {{"layout", "sphere"}, {"count", options.views}, {"distance", distance},
               {"target", vec(0, 0, 0)}, {"up", vec(0, 1, 0)}, {"fov_deg", kAutoFovDeg},
               {"width", options.size}, {"height", options.size}}},
      {"render_cameras", json::array({
           {{"name", "front"}, {"position", at(0, 0.6, 30, 1)}},
           {{"name", "high-left"}, {"position", at(-18, 15.15, 14, 1)}},
           {{"name", "close-side"}, {"position", at(22, 1.15, -3, 0.75)}, {"fov_deg", 30}},
       })}};
  fs::create_directories(dir);
  write_obj(normalize_mesh(mesh), (dir / "mesh.obj").string());
  const fs::path case_file = dir / "case.json";
  write_file_atomic(case_file, lfm::json_text(c, 2) + "\n");
  try {
    return read_case(case_file.string());
  } catch (const std::exception& e) {
    if (options.material_file.empty()) throw;
    throw std::runtime_error(options.material_file.string() + " (--material): " + e.what());
  }
}

}  // namespace lfm
