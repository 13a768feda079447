#include "ref/bundle/owner_frames.h"

namespace lfm {

OwnerAxes owner_axes(const VertexFrames& frames, bool vertex_centred, std::size_t o) {
  if (vertex_centred) return {frames.tangents[o], frames.bitangents[o], frames.normals[o]};
  const Eigen::Vector3d z = frames.face_normals[o];
  const Eigen::Vector3d x = tangent_for_normal(z, frames.reference_axis);
  return {x, z.cross(x), z};
}

}  // namespace lfm
