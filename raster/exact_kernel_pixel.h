// The exact kernel's per-pixel entry points, for whichever instruction set the build has:
// shade_taps (a pass's filtering, combine and blend at one pixel, dispatched to the
// shade_taps_mode of its combine and blend modes) and shade_exact (one pass entry at one
// pixel, addressed, filtered, combined and blended). The building blocks are SSE2 on every
// x86-64 build (exact_kernel_sse2.h) and portable C++ elsewhere (exact_kernel_portable.h):
// exactly one of the two headers defines them.
//
// Implements: the mode dispatch and one pass at one pixel. Does not implement: the AVX2
// variants for several passes of a pixel (exact_kernel_avx2.h), nor the order of pixels and
// passes (fused_executor.cpp).
#pragma once

#include "raster/draw_list.h"
#include "raster/exact_kernel.h"
#include "raster/exact_kernel_portable.h"
#include "raster/exact_kernel_sse2.h"
#include "raster/interpolate.h"

#include <cstddef>
#include <cstdint>

namespace lfm::raster {

// Filters, combines and blends one pass's lookups `taps` into the pixel colour `dst`.
inline void shade_taps(const ExactPass& ep, const Tap taps[2], const TexelGrid& g, PixelColor& dst) {
  static_assert(static_cast<int>(Blend::none) == 0 && static_cast<int>(Blend::add) == 1 &&
                static_cast<int>(Blend::reverse_subtract) == 2);
  switch (ep.mode) {
    case 0: return shade_taps_mode<false, Blend::none>(ep, taps, g, dst);
    case 1: return shade_taps_mode<false, Blend::add>(ep, taps, g, dst);
    case 2: return shade_taps_mode<false, Blend::reverse_subtract>(ep, taps, g, dst);
    case 3: return shade_taps_mode<true, Blend::none>(ep, taps, g, dst);
    case 4: return shade_taps_mode<true, Blend::add>(ep, taps, g, dst);
    default: return shade_taps_mode<true, Blend::reverse_subtract>(ep, taps, g, dst);
  }
}

// Shades pass entry `k` at corner weights `cw` and blends it into the 8-bit pixel `d`.
inline void shade_exact(const ExactPass& ep, std::size_t k, const CornerWeights& cw, const TexelGrid& g,
                        std::uint8_t* d) {
  Tap taps[2];
  address_pass(ep, k, PixelWeights(cw), g, taps);
  PixelColor c = load_color(d);
  shade_taps(ep, taps, g, c);
  store_color(c, d);
}

}  // namespace lfm::raster
