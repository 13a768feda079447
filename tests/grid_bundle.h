// The synthetic grid field's bundle, and what reading a bundle folder throws: shared by the
// bundle tests that write a bundle, damage it and read it back.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/bundle/tiling.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "synthetic_light_field.h"

#include <filesystem>
#include <stdexcept>
#include <string>

namespace lfm::test {

// grid_field (vertex-centred, gain 1, seed 31) factorized by svd at `rank` and tiled, named
// "grid" with one camera "front".
inline Bundle grid_bundle(int rank) {
  const ResampledLightField lf = grid_field(Partition::vertex_centred, 1.0, 31, true);
  const LightFieldFactors f = factor_field(lf, factor::Method::svd, rank);
  Bundle b = TileToImage(lf, GenVerInfo(lf.mesh), f);
  b.name = "grid";
  b.cameras = {{"front", look_at_camera({1.5, -3, 4}, {1.5, 1, 0}, {0, 0, 1}, 45, 40, 30)}};
  return b;
}

// The message read_bundle(dir) refuses with, or "" when it reads.
inline std::string bundle_read_error(const std::filesystem::path& dir) {
  try {
    read_bundle(dir);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace lfm::test
