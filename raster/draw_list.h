// The draw list: everything raster/ executes, and exactly what LFM's multi-pass rendering
// needs from fixed-function OpenGL (GL 1.3 multitexture + ARB_texture_env_combine MODULATE,
// glBlendFunc(GL_ONE, GL_ONE) with FUNC_ADD or FUNC_REVERSE_SUBTRACT, depth LESS or EQUAL).
//
// Implements: clip-space triangles shared by all passes (so every pass generates the same
// fragments and depths, GL spec appendix A "invariance"), per-pass texture coordinates given
// per triangle corner, RGB8/RGBA8 and BC1 textures with nearest or bilinear filtering and
// clamp-to-edge, an RGBA8 framebuffer with a 24-bit depth buffer.
// Does not implement: shaders, mipmaps, wrap modes other than clamp-to-edge, blend factors
// other than ONE/ONE, culling, polygon offset, stencil, multisampling, lines and points.
//
// Conventions (those of OpenGL): window coordinates have y up; framebuffer and texture rows
// are stored bottom row first (row 0 is y = 0 / t = 0), as glReadPixels and glTexImage2D
// see them. Image writers flip to top-down.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm::raster {

struct ClipPosition {
  float x = 0, y = 0, z = 0, w = 1;
};

struct TexCoord {
  float s = 0, t = 0;
};

// bc1 = GL_COMPRESSED_RGB_S3TC_DXT1_EXT (opaque): texels holds ceil(width / 4) *
// ceil(height / 4) blocks of 8 bytes, block rows in t order, as raster/bc1.h describes; it is
// sampled as GL samples it, decoded under the profile's bc1_decode, then filtered as rgb8.
enum class TextureFormat : std::uint8_t { rgb8, rgba8, bc1 };
enum class Filter : std::uint8_t { nearest, bilinear };

struct Texture {
  int width = 0, height = 0;
  TextureFormat format = TextureFormat::rgb8;
  Filter filter = Filter::nearest;
  // width * height * channels bytes, row 0 at t = 0 (GL's glTexImage2D order); bc1: blocks.
  std::vector<std::uint8_t> texels;

  // Channels of a texel as the kernels sample it (a bc1 texture decodes to rgb).
  int channels() const { return format == TextureFormat::rgba8 ? 4 : 3; }
  // The size texels must have: width * height * channels, or the bc1 blocks.
  std::size_t texel_bytes() const {
    if (format == TextureFormat::bc1)
      return static_cast<std::size_t>((width + 3) / 4) * static_cast<std::size_t>((height + 3) / 4) * 8;
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * channels();
  }
};

// Texture combine of a pass (ARB_texture_env_combine): texture 0 alone (REPLACE), or the
// product texture0 x texture1 (MODULATE), then scaled by rgb_scale (RGB_SCALE 1, 2 or 4; the
// alpha channel is not scaled) and clamped to [0, 1].
enum class Combine : std::uint8_t { texture0, modulate };

// Blending of a pass: none (the fragment replaces the framebuffer), or source factor ONE and
// destination factor ONE with FUNC_ADD (dst + src) or FUNC_REVERSE_SUBTRACT (dst - src).
enum class Blend : std::uint8_t { none, add, reverse_subtract };

// Depth test of a pass: off (no test, no write), LESS with depth writes, EQUAL without.
enum class DepthMode : std::uint8_t { off, less_write, equal };

struct Pass {
  // Indices into DrawList::triangles, drawn in this order.
  std::vector<std::uint32_t> triangles;
  int texture0 = -1;  // index into DrawList::textures
  int texture1 = -1;  // used only by Combine::modulate
  // Three coordinates per listed triangle (corner order of the triangle), for unit 0 and 1.
  std::vector<TexCoord> texcoord0, texcoord1;
  Combine combine = Combine::texture0;
  int rgb_scale = 1;  // 1, 2 or 4
  Blend blend = Blend::none;
  DepthMode depth = DepthMode::less_write;
};

struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;
};

struct DrawList {
  int width = 0, height = 0;  // framebuffer size in pixels
  Viewport viewport;          // glViewport; depth range is [0, 1]
  std::array<std::uint8_t, 4> clear_color{0, 0, 0, 0};
  float clear_depth = 1.0f;
  std::vector<ClipPosition> positions;
  std::vector<std::array<std::uint32_t, 3>> triangles;  // indices into positions
  std::vector<Texture> textures;
  std::vector<Pass> passes;
};

// Limits that keep every integer computation in range (see raster/README.md "Draw lists").
inline constexpr int kMaxFramebufferSize = 16384;  // pixels per side
inline constexpr int kMaxTextureSize = 16384;      // texels per side

// Checks a draw list before execution. Returns an empty string when it is valid, else a
// message naming the first offending element (pass, triangle, texture, field) and what to do.
// Non-finite positions and zero-area triangles are not errors: such triangles are dropped
// during setup, as GL drops them.
std::string validate(const DrawList& list);

}  // namespace lfm::raster
