#include "raster/framebuffer.h"

#include <algorithm>
#include <cstring>

namespace lfm::raster {

Framebuffer::Framebuffer(int w, int h, const std::uint8_t clear_rgba[4], std::uint32_t clear_depth) {
  clear(w, h, clear_rgba, clear_depth);
}

void Framebuffer::clear(int w, int h, const std::uint8_t clear_rgba[4], std::uint32_t clear_depth) {
  width = w;
  height = h;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (clear_rgba[0] == clear_rgba[1] && clear_rgba[0] == clear_rgba[2] &&
      clear_rgba[0] == clear_rgba[3]) {
    color.assign(n * 4, clear_rgba[0]);  // one fill (a black clear is the common case)
  } else {
    // The 4-byte pattern, then copies of what is already there, doubling each time.
    color.resize(n * 4);
    std::uint8_t* d = color.data();
    const std::size_t total = color.size();
    if (total > 0) std::memcpy(d, clear_rgba, 4);
    for (std::size_t len = 4; len < total; len *= 2) std::memcpy(d + len, d, std::min(len, total - len));
  }
  depth.assign(n, clear_depth);
  writes.assign(n, 0);
}

}  // namespace lfm::raster
