#include "ref/base/framebuffer_image.h"

#include <algorithm>

namespace lfm {

ImageU8 bottom_up_rgba_to_image(int width, int height, const std::uint8_t* rgba, bool rgb_only) {
  ImageU8 img;
  img.width = width;
  img.height = height;
  img.channels = rgb_only ? 3 : 4;
  img.pixels.resize(static_cast<std::size_t>(width) * height * img.channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::uint8_t* src = rgba + (static_cast<std::size_t>(height - 1 - y) * width + x) * 4;
      std::uint8_t* dst = &img.pixels[(static_cast<std::size_t>(y) * width + x) * img.channels];
      for (int c = 0; c < img.channels; ++c) dst[c] = src[c];
    }
  return img;
}

ImageU8 framebuffer_to_image(const raster::Framebuffer& fb, bool rgb_only) {
  return bottom_up_rgba_to_image(fb.width, fb.height, fb.color.data(), rgb_only);
}

ImageU8 framebuffer_writes_to_image(const raster::Framebuffer& fb) {
  ImageU8 img;
  img.width = fb.width;
  img.height = fb.height;
  img.channels = 1;
  img.pixels.resize(static_cast<std::size_t>(fb.width) * fb.height);
  for (int y = 0; y < fb.height; ++y)
    std::copy_n(fb.writes.begin() + static_cast<std::ptrdiff_t>(fb.height - 1 - y) * fb.width,
                fb.width, img.pixels.begin() + static_cast<std::ptrdiff_t>(y) * fb.width);
  return img;
}

}  // namespace lfm
