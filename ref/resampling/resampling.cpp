#include "ref/resampling/resampling.h"

#include "raster/parallel.h"
#include "ref/base/progress.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace lfm {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Hat weights of every texel of size class S, in texel order (3 per texel).
std::vector<double> hat_table(int size) {
  std::vector<double> w;
  w.reserve(static_cast<std::size_t>(texel_count(size)) * 3);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i + j <= size - 1; ++i) {
      const auto h = texel_hat_weights(i, j, size);
      w.insert(w.end(), h.begin(), h.end());
    }
  return w;
}

}  // namespace

std::array<int, 2> texel_coords(int index, int size) {
  int j = 0;
  while (j + 1 < size && texel_index(0, j + 1, size) <= index) ++j;
  return {index - texel_index(0, j, size), j};
}

std::array<double, 3> texel_hat_weights(int i, int j, int size) {
  const double d = size - 1;
  return {(size - 1 - i - j) / d, i / d, j / d};
}

void check_size_classes(const std::vector<int>& sizes) {
  if (sizes.empty()) throw std::invalid_argument("size classes: the set is empty (e.g. 8,16,32,64)");
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    if (sizes[k] < 2 || sizes[k] > kMaxSizeClass)
      throw std::invalid_argument("size class " + std::to_string(sizes[k]) + " is out of range [2, " +
                                  std::to_string(kMaxSizeClass) + "]");
    if (k > 0 && sizes[k] <= sizes[k - 1])
      throw std::invalid_argument("size classes must be ascending and distinct (got " +
                                  std::to_string(sizes[k - 1]) + " before " +
                                  std::to_string(sizes[k]) + ")");
  }
}

int size_class_for(double longest_edge_px, const std::vector<int>& sizes) {
  for (int s : sizes)
    if (s - 1 >= longest_edge_px) return s;
  return sizes.back();
}

int TriangleTexture::slot_of(int view) const {
  const auto it = std::lower_bound(views.begin(), views.end(), view);
  return it != views.end() && *it == view ? static_cast<int>(it - views.begin()) : -1;
}

std::vector<int> vertex_map_views(const ResampledLightField& lf, int vertex) {
  std::vector<int> views;
  bool first = true;
  for (int t : lf.rings[vertex]) {
    const std::vector<int>& other = lf.textures[t].views;
    if (other.empty()) continue;  // unseen: not part of the intersection
    if (first) {
      views = other;
      first = false;
      continue;
    }
    std::vector<int> both;
    std::set_intersection(views.begin(), views.end(), other.begin(), other.end(),
                          std::back_inserter(both));
    views.swap(both);
  }
  return views;
}

std::vector<std::vector<int>> vertex_rings(const Mesh& mesh) {
  std::vector<std::vector<int>> rings(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      auto& r = rings[mesh.triangles[t][k]];
      if (r.empty() || r.back() != static_cast<int>(t)) r.push_back(static_cast<int>(t));
    }
  return rings;
}

Eigen::Vector2d view_map_point(const Eigen::Vector3d& origin, const Eigen::Vector3d& camera_center,
                               const Eigen::Vector3d& x_axis, const Eigen::Vector3d& y_axis) {
  const Eigen::Vector3d d = (camera_center - origin).normalized();
  return {d.dot(x_axis), d.dot(y_axis)};
}

namespace {

// sample_bilinear into out[0..2]; inline in the texture loop (one call per texel sample).
// `value(i)` is pixel value i as a float (the image's own, or an 8-bit value times
// kByteValueScale: the same float either way, so the same bits).
template <class Value>
inline void bilinear_into(int width, int height, int channels, const Value& value, double u, double v,
                          float* out) {
  u = std::clamp(u, 0.0, width - 1.0);
  v = std::clamp(v, 0.0, height - 1.0);
  const int x0 = std::min(static_cast<int>(u), width - 2 < 0 ? 0 : width - 2);
  const int y0 = std::min(static_cast<int>(v), height - 2 < 0 ? 0 : height - 2);
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const double fx = u - x0, fy = v - y0;
  const std::size_t n = static_cast<std::size_t>(channels);
  const std::size_t p00 = (static_cast<std::size_t>(y0) * width + x0) * n;
  const std::size_t p10 = (static_cast<std::size_t>(y0) * width + x1) * n;
  const std::size_t p01 = (static_cast<std::size_t>(y1) * width + x0) * n;
  const std::size_t p11 = (static_cast<std::size_t>(y1) * width + x1) * n;
  for (int c = 0; c < 3; ++c) {
    const std::size_t ch = channels >= 3 ? c : 0;
    const double a = value(p00 + ch), b = value(p10 + ch);
    const double d = value(p01 + ch), e = value(p11 + ch);
    const double top = a + fx * (b - a), bottom = d + fx * (e - d);
    out[c] = static_cast<float>(top + fy * (bottom - top));
  }
}

inline void bilinear_into(const Image& image, double u, double v, float* out) {
  const float* p = image.pixels.data();
  bilinear_into(image.width, image.height, image.channels, [p](std::size_t i) { return p[i]; }, u, v, out);
}

}  // namespace

std::array<float, 3> sample_bilinear(const Image& image, double u, double v) {
  std::array<float, 3> out{};
  bilinear_into(image, u, v, out.data());
  return out;
}

ResampledLightField ResampleLayout(const Mesh& mesh, const VertexFrames& frames,
                                   const Calibration& calib, const Visibility& vis,
                                   const ResampleOptions& options) {
  check_size_classes(options.sizes);
  check_view_resolution_option(options.view_resolution);
  const int nv = static_cast<int>(calib.views.size());
  const int nt = static_cast<int>(mesh.triangles.size());
  const int nverts = static_cast<int>(mesh.vertices.size());
  if (vis.views != nv || vis.triangles != nt)
    throw std::invalid_argument("ResampleLF: visibility is for " + std::to_string(vis.views) +
                                " views x " + std::to_string(vis.triangles) +
                                " triangles, but the calibration has " + std::to_string(nv) +
                                " views and the mesh " + std::to_string(nt) + " triangles");
  if (static_cast<int>(frames.normals.size()) != nverts ||
      static_cast<int>(frames.face_normals.size()) != nt)
    throw std::invalid_argument("ResampleLF: vertex frames do not belong to this mesh");

  ResampledLightField lf;
  lf.partition = options.partition;
  lf.views = nv;
  lf.view_resolution = options.view_resolution;
  lf.view_interpolation = options.view_interpolation;
  lf.sizes = options.sizes;
  lf.mesh = mesh;
  lf.rings = vertex_rings(mesh);
  lf.textures.resize(nt);

  // Per triangle: its views (ascending), hence each (view, triangle) pair's slot.
  for (int u = 0; u < nv; ++u)
    for (int t = 0; t < nt; ++t)
      if (vis(u, t)) lf.textures[t].views.push_back(u);

  // Size classes (each triangle independently).
  parallel_for(nt, options.threads, [&](int t) {
    TriangleTexture& tex = lf.textures[t];
    const auto& tri = mesh.triangles[t];
    if (!tex.views.empty()) tex.largest_view = tex.views.front();
    for (int u : tex.views) {
      const CameraView& cam = calib.views[u];
      std::array<Eigen::Vector2d, 3> px;
      for (int k = 0; k < 3; ++k) {
        const auto p = cam.project(mesh.vertices[tri[k]]);
        if (!p) throw std::runtime_error("ResampleLF: triangle " + std::to_string(t) +
                                         " is marked visible in view " + std::to_string(u) +
                                         " but a corner is behind the camera");
        px[k] = *p;
      }
      const double len = std::max({(px[1] - px[0]).norm(), (px[2] - px[1]).norm(),
                                   (px[0] - px[2]).norm()});
      if (len > tex.longest_edge_px) {
        tex.longest_edge_px = len;
        tex.largest_view = u;
      }
    }
    tex.size = tex.views.empty() ? options.sizes.front()
                                 : size_class_for(tex.longest_edge_px, options.sizes);
  });

  // View maps: they need only each triangle's views, not its samples.
  const auto t1 = std::chrono::steady_clock::now();
  const bool by_vertex = options.partition == Partition::vertex_centred;
  lf.view_maps.resize(by_vertex ? nverts : nt);
  parallel_for(static_cast<int>(lf.view_maps.size()), options.threads, [&](int o) {
    std::vector<int> views;
    Eigen::Vector3d origin, x_axis, y_axis;
    if (by_vertex) {
      views = vertex_map_views(lf, o);
      origin = mesh.vertices[o];
      x_axis = frames.tangents[o];
      y_axis = frames.bitangents[o];
    } else {
      views = lf.textures[o].views;
      const auto& tri = mesh.triangles[o];
      origin = (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
      const Eigen::Vector3d n = frames.face_normals[o];
      x_axis = tangent_for_normal(n, frames.reference_axis);
      y_axis = n.cross(x_axis);
    }
    std::vector<Eigen::Vector2d> points;
    points.reserve(views.size());
    for (int u : views)
      points.push_back(view_map_point(origin, calib.views[u].center(), x_axis, y_axis));
    lf.view_maps[o] = build_view_map(views, points, options.view_resolution, options.view_interpolation);
  });
  lf.diag.view_map_seconds = seconds_since(t1);

  // Diagnostics (sequential, fixed order).
  ResampleDiagnostics& d = lf.diag;
  d.views = nv;
  d.triangles = nt;
  d.vertices = nverts;
  d.size_class_counts.assign(options.sizes.size(), 0);
  for (const TriangleTexture& tex : lf.textures) {
    if (tex.views.empty()) ++d.triangles_unseen;
    ++d.size_class_counts[std::lower_bound(options.sizes.begin(), options.sizes.end(), tex.size) -
                          options.sizes.begin()];
    d.texels += tex.texels();
    d.samples += static_cast<std::size_t>(tex.texels()) * tex.views.size();
  }
  double sum = 0;
  d.views_per_map_min = lf.view_maps.empty() ? 0 : std::numeric_limits<int>::max();
  for (const ViewMap& m : lf.view_maps) {
    ++d.fallback_counts[static_cast<int>(m.fallback)];
    const auto at = std::find(kViewResolutions.begin(), kViewResolutions.end(), m.resolution);
    ++d.resolution_counts[at == kViewResolutions.end() ? 0 : 1 + (at - kViewResolutions.begin())];
    d.duplicate_views += m.duplicate_views;
    const int n = static_cast<int>(m.views.size());
    sum += n;
    d.views_per_map_min = std::min(d.views_per_map_min, n);
    d.views_per_map_max = std::max(d.views_per_map_max, n);
  }
  d.views_per_map_mean = lf.view_maps.empty() ? 0 : sum / lf.view_maps.size();
  return lf;
}

void ResampleTextures(ResampledLightField& lf, const Calibration& calib, const Visibility& vis,
                      const ImageSource& images, const std::vector<char>& wanted,
                      const ResampleOptions& options, bool every_view) {
  const Mesh& mesh = lf.mesh;
  const int nv = static_cast<int>(calib.views.size());
  const int nt = static_cast<int>(mesh.triangles.size());
  if (static_cast<int>(wanted.size()) != nt || static_cast<int>(lf.textures.size()) != nt || lf.views != nv)
    throw std::invalid_argument("ResampleTextures: the triangle set does not belong to this light field");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::vector<double>> hats(lf.sizes.size());
  for (std::size_t k = 0; k < lf.sizes.size(); ++k) hats[k] = hat_table(lf.sizes[k]);
  auto hat_of = [&](int size) -> const std::vector<double>& {
    return hats[std::lower_bound(lf.sizes.begin(), lf.sizes.end(), size) - lf.sizes.begin()];
  };

  // Every wanted texel's surface point, per triangle: the same in every view that sees it, so
  // computed once instead of once per (view, texel) (the same expression, so the same bits).
  std::vector<std::vector<Eigen::Vector3d>> texel_points(nt);
  parallel_for(nt, options.threads, [&](int t) {
    TriangleTexture& tex = lf.textures[t];
    if (!wanted[t] || tex.views.empty()) return;
    tex.samples.assign(tex.views.size() * static_cast<std::size_t>(tex.texels()) *
                           kLightFieldChannels,
                       0.0f);
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices[tri[2]];
    const std::vector<double>& w = hat_of(tex.size);
    std::vector<Eigen::Vector3d>& pts = texel_points[t];
    pts.resize(tex.texels());
    for (int k = 0; k < tex.texels(); ++k) pts[k] = w[3 * k] * a + w[3 * k + 1] * b + w[3 * k + 2] * c;
  });

  // The float of each 8-bit value (k * kByteValueScale, as read_image gives it), looked up
  // instead of converted and scaled at each of a sample's 12 taps: the same floats.
  std::array<float, 256> byte_values{};
  for (int k = 0; k < 256; ++k) byte_values[k] = static_cast<float>(k) * kByteValueScale;

  // Which views see a wanted triangle (the only ones read unless every_view).
  std::vector<char> needed(nv, every_view ? 1 : 0);
  if (!every_view)
    parallel_for(nv, options.threads, [&](int u) {
      for (int t = 0; t < nt && !needed[u]; ++t) needed[u] = wanted[t] && vis(u, t);
    });

  // Textures: one photograph at a time; each (view, triangle) pair writes its own slot.
  std::vector<float> view_min(nv, std::numeric_limits<float>::infinity());
  std::vector<float> view_max(nv, -std::numeric_limits<float>::infinity());
  Progress progress("resample", nv, "photographs", options.progress);
  parallel_for(nv, options.threads, [&](int u) {
    if (!needed[u]) return;
    const CameraView& cam = calib.views[u];
    const Photograph photo = images(u);
    const ImageU8* bytes = photo.bytes.get();
    const Image& img = photo.values;
    const int width = bytes ? bytes->width : img.width, height = bytes ? bytes->height : img.height;
    const int channels = bytes ? bytes->channels : img.channels;
    if (width != cam.width || height != cam.height || channels < 1)
      throw std::runtime_error("ResampleLF: image of view " + std::to_string(u) + " ('" +
                               cam.image + "') is " + std::to_string(width) + "x" +
                               std::to_string(height) + " with " +
                               std::to_string(channels) + " channels, but the calibration says " +
                               std::to_string(cam.width) + "x" + std::to_string(cam.height));
    if (every_view && bytes && !bytes->pixels.empty()) {
      // 8-bit values are finite, and k * kByteValueScale grows with k: the range of the floats
      // is that of the bytes. Min and max in one branch-free pass (the compiler vectorizes it;
      // std::minmax_element's positions cost a branch per byte).
      std::uint8_t lo = 255, hi = 0;
      for (const std::uint8_t v : bytes->pixels) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      view_min[u] = byte_values[lo];
      view_max[u] = byte_values[hi];
    }
    for (float x : every_view && !bytes ? std::span<const float>(img.pixels) : std::span<const float>()) {
      if (!std::isfinite(x))
        throw std::runtime_error("ResampleLF: image of view " + std::to_string(u) + " ('" +
                                 cam.image + "') has a non-finite pixel");
      view_min[u] = std::min(view_min[u], x);
      view_max[u] = std::max(view_max[u], x);
    }
    const std::uint8_t* byte_pixels = bytes ? bytes->pixels.data() : nullptr;
    const float* values_of_bytes = byte_values.data();
    const auto byte_value = [byte_pixels, values_of_bytes](std::size_t i) {
      return values_of_bytes[byte_pixels[i]];
    };
    for (int t = 0; t < nt; ++t) {
      if (!wanted[t] || !vis(u, t)) continue;
      TriangleTexture& tex = lf.textures[t];
      const int slot = tex.slot_of(u);
      const std::vector<Eigen::Vector3d>& pts = texel_points[t];
      float* out = tex.samples.data() +
                   static_cast<std::size_t>(slot) * tex.texels() * kLightFieldChannels;
      for (int k = 0; k < tex.texels(); ++k) {
        const auto uv = cam.project(pts[k]);
        if (!uv) throw std::runtime_error("ResampleLF: a texel of triangle " + std::to_string(t) +
                                          " is behind camera " + std::to_string(u));
        if (bytes) bilinear_into(width, height, channels, byte_value, uv->x(), uv->y(), out + k * kLightFieldChannels);
        else bilinear_into(img, uv->x(), uv->y(), out + k * kLightFieldChannels);
      }
    }
  }, [&](int d) { progress.update(d); });
  lf.diag.texture_seconds += seconds_since(t0);
  if (!every_view) return;  // the range of a call that read every view stands
  lf.value_min = std::numeric_limits<float>::infinity();
  lf.value_max = -std::numeric_limits<float>::infinity();
  for (int u = 0; u < nv; ++u) {
    lf.value_min = std::min(lf.value_min, view_min[u]);
    lf.value_max = std::max(lf.value_max, view_max[u]);
  }
  if (nv == 0) lf.value_min = lf.value_max = 0;
}

ResampledLightField ResampleLF(const Mesh& mesh, const VertexFrames& frames,
                               const Calibration& calib, const Visibility& vis,
                               const ImageSource& images, const ResampleOptions& options) {
  ResampledLightField lf = ResampleLayout(mesh, frames, calib, vis, options);
  ResampleTextures(lf, calib, vis, images, std::vector<char>(mesh.triangles.size(), 1), options);
  return lf;
}

}  // namespace lfm
