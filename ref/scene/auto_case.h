// A case derived from a mesh alone (`lfm library`, `lfm library case`): no setting is made by
// hand. A mesh is first judged by what ParseSDF reports about it (mesh_verdict), then
// normalized (centre and scale) and given a rig, held-out render cameras and a material that
// are the same for every mesh (auto_case):
//
//   normalization  the bounding box's centre goes to the origin and the farthest vertex from
//                  it to distance 1: the mesh lies in the unit sphere, whatever its units
//   rig            `views` cameras on a Fibonacci sphere about the origin, `size` x `size`
//                  pixels, horizontal field of view kAutoFovDeg, at the distance where the
//                  unit sphere spans kAutoFrameFill of the image width:
//                  distance = 1 / (kAutoFrameFill sin(fov / 2))
//   render cameras front, high-left, close-side (never captured): directions fixed in the
//                  normalized frame (the bunny case's, scaled), close-side nearer with a
//                  narrower field of view
//   material       kAutoMaterialJson (below), or the "material" object of --material FILE
//
// Verdict (what makes a mesh unusable, in this order; the reason goes into the table):
//   unreadable     ParseSDF threw (its message names the file and the element)
//   dropped parts  ParseSDF warned that parts of the file were ignored (MeshReport::warnings)
//   open           boundary edges: the inside would show through the holes
//   non-manifold   edges used by more than two triangles
//   inconsistently oriented  front sides disagree across edges (visibility keeps front faces)
//   degenerate     zero-area or duplicate triangles were removed: the file is damaged
//   too large      more than `max_triangles` triangles (bounds one mesh's cost)
// A closed, consistently oriented mesh whose volume is negative (inside out) is used with
// every triangle turned around (noted). Repairs that do not change the surface (polygons
// fan-triangulated, bit-identical vertices merged) are only noted.
//
// Does not implement: repair of open or non-manifold meshes, a minimal bounding sphere (the
// bounding box's centre is used), a rig that adapts to concavities.
#pragma once

#include "ref/scene/case.h"
#include "ref/scene/mesh.h"

#include <filesystem>
#include <string>

namespace lfm {

inline constexpr double kAutoFovDeg = 36;
// The unit sphere spans this fraction of the image width (a margin for the silhouette).
inline constexpr double kAutoFrameFill = 0.85;
inline constexpr int kAutoViews = 100;
inline constexpr int kAutoImageSize = 256;
// The default material, in the normalized frame (unit bounding sphere): the bunny case's
// material with its light positions and pattern scale divided by the bunny's bounding radius
// (7.9) and its intensities by its square, so that the irradiance is the bunny's.
inline constexpr const char* kAutoMaterialJson = R"({
  "albedo": {"pattern": "sines", "a": [0.75, 0.55, 0.35], "b": [0.25, 0.35, 0.6], "scale": 0.4},
  "ambient": [0.03, 0.03, 0.03],
  "gloss": {"model": "blinn-phong", "specular": [0.15, 0.15, 0.15], "shininess": 40},
  "lights": [
    {"position": [2.5, 2.5, 2.5], "intensity": [43, 42, 40]},
    {"position": [-3.2, 0.65, -1.9], "intensity": [14.5, 15, 17.5]}
  ],
  "self_shadowing": false
})";

struct MeshVerdict {
  bool usable = false;
  std::string reason;  // why not (empty when usable)
  std::string notes;   // repairs made and other remarks ("; "-separated), may be empty
  MeshReport report;
  Mesh mesh;           // the cleaned mesh (empty when unreadable)
};

// Reads `path` with ParseSDF and judges it by the rules above. Never throws for a bad mesh:
// the reason says what is wrong.
MeshVerdict mesh_verdict(const std::filesystem::path& path, std::size_t max_triangles);

struct AutoCaseOptions {
  int views = kAutoViews;
  int size = kAutoImageSize;
  std::filesystem::path material_file;  // empty: kAutoMaterialJson
};

// The material every case of the run gets, as compact JSON text: kAutoMaterialJson or the
// object in options.material_file (throws naming the file when it is no JSON object).
std::string auto_case_material(const AutoCaseOptions& options);

// The mesh translated and scaled into the unit sphere (normalization above).
Mesh normalize_mesh(const Mesh& mesh);

// Writes DIR/mesh.obj (normalize_mesh of `mesh`) and DIR/case.json (named `name`) and reads
// the case back (read_case), so the case is checked as any case file is. Throws naming
// --material's file when its material is not a valid case material.
Case auto_case(const Mesh& mesh, const std::string& name, const std::filesystem::path& dir,
               const AutoCaseOptions& options);

}  // namespace lfm
