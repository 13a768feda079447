// Case files (cases/*.json): what the emulated scanner captures and which cameras are used
// later for held-out views. Format (all lengths in mesh units, all colours linear RGB):
//
// {
//   "name": "bunny",                        optional, default: file name without .json
//   "mesh": "meshes/bunny.obj",             required, relative to the case file's folder
//   "background": [0, 0, 0],                optional linear RGB of pixels that miss the object
//   "material": {
//     "albedo": {"pattern": "sines"|"checker"|"constant",
//                "a": [r,g,b], "b": [r,g,b], "scale": s},
//     "ambient": [r,g,b],                   optional, default 0
//     "gloss": {"model": "none"|"blinn-phong"|"ward", "specular": [r,g,b],
//               "shininess": e, "roughness": a},
//     "lights": [{"position": [x,y,z], "intensity": [r,g,b] or number}, ...],
//     "self_shadowing": false               optional
//   },
//   "rig": {
//     "layout": "sphere"|"hemisphere"|"list",
//     "count": 300,                         sphere/hemisphere: number of cameras
//     "distance": 30,                       sphere/hemisphere: distance to the target
//     "target": [x,y,z],                    optional, default: centre of the mesh bounding box
//     "up": [0,1,0],                        optional: hemisphere pole and image up direction
//     "fov_deg": 40,                        horizontal field of view over the image width
//     "width": 512, "height": 512,
//     "cameras": [{"position": [..], "target": [..], "up": [..], "fov_deg": f}, ...]  (list)
//   },
//   "render_cameras": [                     optional: held-out views for `lfm truth`
//     {"name": "...", "position": [..], "target": [..], "up": [..], "fov_deg": f,
//      "width": w, "height": h}             target/up/fov/size default to the rig's
//   ],
//   "modelling": {"target_psnr": 30,        optional: golden images and the conformance kit
//                 "max_rank": 3,            model this case with adaptive rank (lfm process
//                                           --target-psnr P --max-rank M) instead of fixed K,
//                 "view_res": "auto",       and/or with view maps of N = 8, 16, 32 or "auto"
//                                           (per vertex: lfm process --view-res auto),
//                 "compress": "bc1"}        and/or with compressed atlases (lfm process
//                                           --compress bc1, vq or vq+bc1); at least one of target_psnr,
//                                           view_res and compress
// }
// Unknown keys are errors (a misspelt key would otherwise be silently ignored).
#pragma once

#include "ref/scene/material.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace lfm {

enum class RigLayout { sphere, hemisphere, list };

struct CameraSpec {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> target;  // default: the rig's target
  std::optional<Eigen::Vector3d> up;      // default: the rig's up
  std::optional<double> fov_deg;          // default: the rig's
  std::optional<int> width, height;       // default: the rig's
};

struct RigSpec {
  RigLayout layout = RigLayout::sphere;
  int count = 0;
  double distance = 0;
  std::optional<Eigen::Vector3d> target;
  Eigen::Vector3d up{0, 1, 0};
  double fov_deg = 40;
  int width = 512, height = 512;
  std::vector<CameraSpec> cameras;  // layout list
};

// How `lfm golden` and `lfm conform export` model a case (target_psnr 0: fixed rank).
struct CaseModelling {
  double target_psnr = 0;
  int max_rank = 0;  // 0: the golden rank
  // 0: the pipeline's; N (8, 16, 32); kCaseViewResolutionAuto: per vertex (the value of
  // view_resampling.h kViewResolutionAuto, which a scene file cannot include).
  int view_resolution = 0;
  std::string compress;  // "": PNG atlases; "bc1", "vq" or "vq+bc1" (ref/bundle/compress.h)
};
inline constexpr int kCaseViewResolutionAuto = -1;

struct Case {
  std::string file;       // the case file as given
  std::string name;
  std::string mesh_path;  // resolved against the case file's folder
  Eigen::Vector3d background = Eigen::Vector3d::Zero();
  Material material;
  RigSpec rig;
  std::vector<CameraSpec> render_cameras;
  CaseModelling modelling;
};

// Throws std::runtime_error naming the file and the key ("rig.count: expected ...").
Case read_case(const std::string& path);

}  // namespace lfm
