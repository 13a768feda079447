#include "ref/scene/surface_ids.h"

#include <limits>

namespace lfm {

std::vector<ScreenVertex> project_vertices(const Mesh& mesh, const CameraView& view) {
  std::vector<ScreenVertex> p(mesh.vertices.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d c = view.to_camera(mesh.vertices[i]);
    p[i].z = c.z();
    p[i].in_front = c.z() > kNearPlaneZ;
    if (!p[i].in_front) continue;
    const double x = c.x() / c.z(), y = c.y() / c.z();
    p[i].u = view.fx * x + view.skew * y + view.cx;
    p[i].v = view.fy * y + view.cy;
  }
  return p;
}

SurfaceIdBuffer render_surface_ids(const Mesh& mesh, const CameraView& view,
                                   std::span<const std::array<double, 2>> offsets) {
  SurfaceIdBuffer buf;
  render_surface_ids(mesh, view, offsets, buf);
  return buf;
}

void render_surface_ids(const Mesh& mesh, const CameraView& view,
                        std::span<const std::array<double, 2>> offsets, SurfaceIdBuffer& buf) {
  buf.width = view.width;
  buf.height = view.height;
  buf.samples = static_cast<int>(offsets.size());
  const std::size_t n = static_cast<std::size_t>(buf.width) * buf.height * buf.samples;
  buf.triangle.assign(n, -1);
  buf.depth.assign(n, std::numeric_limits<double>::infinity());
  const std::vector<ScreenVertex> pv = project_vertices(mesh, view);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    rasterize_triangle(pv[tri[0]], pv[tri[1]], pv[tri[2]], buf.width, buf.height, offsets,
                       [&](int x, int y, int s, double z) {
                         const std::size_t i = buf.index(x, y, s);
                         if (z < buf.depth[i]) {  // strict: ties keep the lower triangle index
                           buf.depth[i] = z;
                           buf.triangle[i] = static_cast<std::int32_t>(t);
                         }
                       });
  }
}

}  // namespace lfm
