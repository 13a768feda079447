// The frame each owner of a bundle stores (Bundle::frames, bundle.h): a vertex its GenVerInfo
// frame (vertex-centred), a triangle its face normal with tangent_for_normal's tangent
// (triangle-centred). TileToImage stores them (tiling.cpp); the compact manifest derives them
// again from the mesh instead of storing them (manifest_arrays.cpp).
#pragma once

#include "ref/scene/frames.h"

#include <Eigen/Core>

#include <cstddef>

namespace lfm {

struct OwnerAxes {
  Eigen::Vector3d x, y, z;
};

// Owner `o`'s frame from `frames` (GenVerInfo of the bundle's mesh).
OwnerAxes owner_axes(const VertexFrames& frames, bool vertex_centred, std::size_t o);

}  // namespace lfm
