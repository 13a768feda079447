// Framebuffers as images: raster::Framebuffer stores rows bottom-up (GL's order), image files
// top-down; these convert between the two, flipping rows.
#pragma once

#include "raster/framebuffer.h"
#include "ref/base/image_io.h"

namespace lfm {

// RGBA8, row 0 = top. With `rgb_only`, the alpha channel is dropped.
ImageU8 framebuffer_to_image(const raster::Framebuffer& fb, bool rgb_only = false);

// The per-pixel fragment counts (`writes`) as a one-channel 8-bit image, row 0 = top
// (`lfm draw --writes`).
ImageU8 framebuffer_writes_to_image(const raster::Framebuffer& fb);

// Raw RGBA8 bottom-up pixels (as glReadPixels returns them) to an image, row 0 = top.
ImageU8 bottom_up_rgba_to_image(int width, int height, const std::uint8_t* rgba, bool rgb_only = false);

}  // namespace lfm
