#include "raster/framebuffer.h"

namespace lfm::raster {

Framebuffer::Framebuffer(int w, int h, const std::uint8_t clear_rgba[4], std::uint32_t clear_depth)
    : width(w), height(h) {
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  color.resize(n * 4);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c) color[i * 4 + c] = clear_rgba[c];
  depth.assign(n, clear_depth);
  writes.assign(n, 0);
}

}  // namespace lfm::raster
