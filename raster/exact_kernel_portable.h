// The exact kernel's per-pixel code in portable C++, for builds without SSE2 (x86-64 always
// has it): texture coordinates by texcoord_exact, the scalar addressing and filtering of
// exact_kernel.h, and combine and blend in 32-bit integers, the operations of combine.h (exact
// products) and blend.h (unorm8_saturate).
//
// Implements, when __SSE2__ is not defined (this whole header is empty otherwise):
// PixelWeights, address_pass, PixelColor, load_color, store_color and shade_taps_mode, with
// the names and meaning of their SSE2 counterparts in exact_kernel_sse2.h. Does not
// implement: the mode dispatch (shade_taps) or a whole pass at a pixel (shade_exact), in
// exact_kernel_pixel.h (include that header, not this one).
#pragma once

#if !defined(__SSE2__)

#include "raster/combine.h"
#include "raster/draw_list.h"
#include "raster/exact_kernel.h"
#include "raster/interpolate.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace lfm::raster {

// A pixel's corner weights, as the lookups read them.
struct PixelWeights {
  CornerWeights cw;
  explicit PixelWeights(const CornerWeights& w) : cw(w) {}
};

// The lookups of pass entry `k` at a pixel (texture 1's only for MODULATE).
[[gnu::always_inline]] inline void address_pass(const ExactPass& ep, std::size_t k,
                                                const PixelWeights& pw, const TexelGrid& g, Tap taps[2]) {
  const int f = g.f, n = g.n;
  const FragmentTexcoord c0 = texcoord_exact(pw.cw, ep.tc0 + 3 * k);
  taps[0] = address_exact(ep.tex0, c0.s, c0.t, f, n);
  if (ep.modulate) {
    const FragmentTexcoord c1 = texcoord_exact(pw.cw, ep.tc1 + 3 * k);
    taps[1] = address_exact(ep.tex1, c1.s, c1.t, f, n);
  }
}

// A pixel's colour while its passes are blended: R, G, B, A.
struct PixelColor {
  std::uint32_t c[4];
};
inline PixelColor load_color(const std::uint8_t* d) { return PixelColor{{d[0], d[1], d[2], d[3]}}; }
inline void store_color(const PixelColor& c, std::uint8_t* d) {
  for (int q = 0; q < 4; ++q) d[q] = static_cast<std::uint8_t>(c.c[q]);
}

// Filters a pass's lookups, combines them and blends the result into `dst` (exact arithmetic:
// combine's exact products, blend's unorm8_saturate), for one combine and blend mode.
template <bool Modulate, Blend Mode>
inline void shade_taps_mode(const ExactPass& ep, const Tap taps[2], const TexelGrid& g, PixelColor& px) {
  std::uint32_t* dst = px.c;
  const int n = g.n;
  std::uint32_t a[4], b[4] = {255, 255, 255, 255};
  filter_exact(taps[0], ep.tex0.rgba, n, a);
  if (Modulate) filter_exact(taps[1], ep.tex1.rgba, n, b);
  for (int c = 0; c < 4; ++c) {
    const std::uint32_t scale = c < 3 ? ep.rgb_scale : 1u;
    const std::uint32_t v = Modulate ? round_div255(a[c] * b[c] * scale) : a[c] * scale;
    const std::uint32_t src = std::min<std::uint32_t>(v, 255);
    if (Mode == Blend::add) dst[c] = std::min<std::uint32_t>(255, dst[c] + src);
    else if (Mode == Blend::reverse_subtract) dst[c] = dst[c] > src ? dst[c] - src : 0;
    else dst[c] = src;
  }
}

}  // namespace lfm::raster

#endif  // !__SSE2__
