#include "ref/bench/raster_frames.h"

#include <cmath>
#include <random>

namespace lfm::bench {

namespace {

float unit(std::mt19937_64& rng) { return static_cast<float>(rng() >> 40) / static_cast<float>(1 << 24); }

raster::Texture noise_texture(int w, int h, std::mt19937_64& rng) {
  raster::Texture t;
  t.width = w;
  t.height = h;
  t.filter = raster::Filter::bilinear;
  t.texels.resize(static_cast<std::size_t>(w) * h * 3);
  // Values below 64 so nine additive passes stay mostly unsaturated (as LFM's scaled terms).
  for (auto& v : t.texels) v = static_cast<std::uint8_t>(rng() >> 58);
  return t;
}

}  // namespace

raster::DrawList lfm_like_frame(int size, int triangles, int passes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  raster::DrawList list;
  list.width = list.height = size;
  list.viewport = {0, 0, size, size};
  // Lat-long grid of a bumpy sphere: rings x segments x 2 triangles ~ triangles.
  const int segments = std::max(8, static_cast<int>(std::sqrt(triangles)));
  const int rings = std::max(4, triangles / (2 * segments));
  const float pi = 3.14159265358979f;
  // Perspective camera at distance 3 looking at the origin, 40 degree field of view.
  const float f = 1.0f / std::tan(20.0f * pi / 180.0f), n = 0.5f, far = 10.0f;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const float theta = pi * r / rings, phi = 2 * pi * s / segments;
      const float radius = 0.9f + 0.08f * std::sin(5 * theta) * std::cos(3 * phi);
      const float x = radius * std::sin(theta) * std::cos(phi);
      const float y = radius * std::cos(theta);
      const float z = radius * std::sin(theta) * std::sin(phi) - 3.0f;  // camera space
      list.positions.push_back({f * x, f * y, (far + n) / (n - far) * z + 2 * far * n / (n - far), -z});
    }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const std::uint32_t a = r * segments + s, b = r * segments + (s + 1) % segments;
      const std::uint32_t c = (r + 1) * segments + (s + 1) % segments, d = (r + 1) * segments + s;
      list.triangles.push_back({a, b, c});
      list.triangles.push_back({a, c, d});
    }
  const int surface_atlas = 512, view_atlas = 256;
  for (int p = 0; p < passes; ++p) {
    list.textures.push_back(noise_texture(surface_atlas, surface_atlas, rng));
    list.textures.push_back(noise_texture(view_atlas, view_atlas, rng));
  }
  // Each triangle owns an 8x8-texel cell of the surface atlas (LFM's normalized triangles),
  // and samples a small disk of the view map.
  const int cells = surface_atlas / 8;
  for (int p = 0; p < passes; ++p) {
    raster::Pass pass;
    pass.texture0 = 2 * p;
    pass.texture1 = 2 * p + 1;
    pass.combine = raster::Combine::modulate;
    pass.blend = p == 0 ? raster::Blend::none : raster::Blend::add;
    pass.depth = p == 0 ? raster::DepthMode::less_write : raster::DepthMode::equal;
    for (std::uint32_t t = 0; t < list.triangles.size(); ++t) {
      pass.triangles.push_back(t);
      const int cell = static_cast<int>(t) % (cells * cells);
      const float u0 = (cell % cells) * 8.0f / surface_atlas, v0 = (cell / cells) * 8.0f / surface_atlas;
      const float e = 7.0f / surface_atlas;
      pass.texcoord0.push_back({u0 + 0.5f / surface_atlas, v0 + 0.5f / surface_atlas});
      pass.texcoord0.push_back({u0 + e, v0 + 0.5f / surface_atlas});
      pass.texcoord0.push_back({u0 + 0.5f / surface_atlas, v0 + e});
      const float cx = 0.2f + 0.6f * unit(rng), cy = 0.2f + 0.6f * unit(rng);
      for (int c = 0; c < 3; ++c) pass.texcoord1.push_back({cx + 0.05f * unit(rng), cy + 0.05f * unit(rng)});
    }
    list.passes.push_back(std::move(pass));
  }
  return list;
}

}  // namespace lfm::bench
