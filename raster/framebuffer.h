// The framebuffer raster/ renders into: RGBA8 colour, 24-bit unsigned normalized depth, and
// a per-pixel count of the fragments written (what a GL stencil buffer with INCR on depth pass
// counts), which tells which pixels a frame covers and how many passes touched each.
#pragma once

#include <cstdint>
#include <vector>

namespace lfm::raster {

// Depth buffer: unsigned normalized with this many bits (GL_DEPTH_COMPONENT24, the depth
// format every implementation offers); window z in [0, 1] maps to [0, 2^bits - 1].
inline constexpr int kDepthBits = 24;
inline constexpr std::uint32_t kDepthMax = (1u << kDepthBits) - 1;

struct Framebuffer {
  int width = 0, height = 0;
  std::vector<std::uint8_t> color;   // width * height * 4, RGBA, row 0 = bottom (y = 0)
  std::vector<std::uint32_t> depth;  // width * height, 0 .. kDepthMax
  std::vector<std::uint8_t> writes;  // width * height, fragments written, saturating at 255
  // Storage only: the float colour buffer of the profiles that blend in float
  // (has_float_colour_buffer: softpipe's tiles, the wide profile's RGBA16F), which a frame
  // reads back into `color`. Kept here by execute()'s overload into a caller's framebuffer so
  // that the next frame reuses its memory (cleared before it is read); empty otherwise.
  std::vector<float> float_storage;

  Framebuffer() = default;
  Framebuffer(int w, int h, const std::uint8_t clear_rgba[4], std::uint32_t clear_depth);

  // Makes this a cleared w x h framebuffer in the storage it already has (glClear of colour,
  // depth and the write counts): a frame rendered into the previous frame's framebuffer
  // writes memory it already holds instead of faulting in fresh pages (raster/README.md "A
  // frame's limit": about 11 us a 4 KiB page on this project's machine).
  void clear(int w, int h, const std::uint8_t clear_rgba[4], std::uint32_t clear_depth);

  std::uint8_t* pixel(int x, int y) { return &color[(static_cast<std::size_t>(y) * width + x) * 4]; }
  const std::uint8_t* pixel(int x, int y) const {
    return &color[(static_cast<std::size_t>(y) * width + x) * 4];
  }
};

}  // namespace lfm::raster
