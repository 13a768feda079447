// The wide kernel's per-pixel code in 4-float SSE lanes, shared by its sse2 and f16c
// implementations (wide_kernel_sse2.cpp, wide_kernel_f16c.cpp), which differ only in how 4
// floats are rounded to half (the `Half` parameter). Every lane operation is the scalar operation of
// the shared kernels on one value, in the same order, so the results are theirs bit for bit:
//   texcoord_exact in double (texcoord_pd), then static_cast<float> (cvtpd2ps rounds to
//   nearest, as the cast does); sample_bilinear_softpipe's wrap on (s0, t0, s1, t1) at once
//   (NaN coordinates become 0, clamp to [0, size] with the same comparisons, minus 1/2, floor,
//   weight u - floor(u)); texel_to_float's v * (1/255) per channel; the two 1D lerps and the
//   vertical one, a + w (b - a); combine's float32 product, scale and saturate; blend_half.
//
// Implements, when __SSE2__ is defined: shade_pixel_wide_lanes<Half>. Does not implement: the
// choice among implementations (wide_kernel.cpp) nor the band driver (fused_executor.cpp).
#pragma once

#if defined(__SSE2__)

#include "raster/exact_kernel_sse2.h"
#include "raster/texture_sample.h"
#include "raster/wide_kernel.h"

#include <emmintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace lfm::raster::wide_lanes {

// floor(x) per lane for |x| < 2^22: adding and subtracting 1.5 * 2^23 rounds to the nearest
// integer (the sum lies in [2^23, 2^24), where floats are the integers), one too high where
// it exceeds x. The wrap's u lies in [-1/2, 16384], the largest texture's size.
inline __m128 floor_ps(__m128 x) {
  const __m128 magic = _mm_set1_ps(12582912.0f);  // 1.5 * 2^23
  const __m128 r = _mm_sub_ps(_mm_add_ps(x, magic), magic);
  return _mm_sub_ps(r, _mm_and_ps(_mm_cmpgt_ps(r, x), _mm_set1_ps(1.0f)));
}

// The texel at byte `off` as 4 floats, texel_to_float per channel (an RGB8 texel's alpha is
// 255, as fetch_texel makes it). One 4-byte load where it stays inside the texture.
inline __m128 texel_float(const TexView& tv, std::ptrdiff_t off) {
  const std::uint8_t* p = tv.texels + off;
  __m128i v;
  if (off <= tv.last_load + 4) {
    std::int32_t x;
    std::memcpy(&x, p, 4);
    const __m128i z = _mm_setzero_si128();
    v = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(x), z), z);
  } else {
    v = _mm_setr_epi32(p[0], p[1], p[2], tv.rgba ? p[3] : 0);
  }
  if (!tv.rgba) v = _mm_or_si128(_mm_and_si128(v, _mm_setr_epi32(-1, -1, -1, 0)), _mm_setr_epi32(0, 0, 0, 255));
  return _mm_mul_ps(_mm_cvtepi32_ps(v), _mm_set1_ps(1.0f / 255.0f));
}

// saturate per lane, NaN to 0 as saturate does: minps(a, b) is a < b ? a : b, maxps(a, b)
// a > b ? a : b, so max(min(1, v), 0) is v > 0 ? (v < 1 ? v : 1) : 0 for every v.
inline __m128 saturate_ps(__m128 v) { return _mm_max_ps(_mm_min_ps(_mm_set1_ps(1.0f), v), _mm_setzero_ps()); }

// One lookup of unit `u`: the float filter of sample_texture's float_weights path. `c` holds
// the wrapped coordinates' floors and weights of both units (lanes 2u, 2u + 1); `st` the
// coordinates themselves (for nearest filtering).
inline __m128 lookup(const WidePass& wp, int u, const std::int32_t* fl, const float* w, const float* st) {
  const TexView& tv = wp.view[u];
  const int ch = tv.rgba ? 4 : 3;
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(tv.width) * ch;
  if (!tv.bilinear) {
    const int i = nearest_index_float(st[2 * u], tv.width), j = nearest_index_float(st[2 * u + 1], tv.height);
    return texel_float(tv, j * row + static_cast<std::ptrdiff_t>(i) * ch);
  }
  int x0 = fl[2 * u], y0 = fl[2 * u + 1];
  int x1 = x0 + 1, y1 = y0 + 1;
  if (x0 < 0) x0 = 0;
  if (y0 < 0) y0 = 0;
  if (x1 >= tv.width) x1 = tv.width - 1;
  if (y1 >= tv.height) y1 = tv.height - 1;
  const __m128 a = texel_float(tv, y0 * row + static_cast<std::ptrdiff_t>(x0) * ch);
  const __m128 b = texel_float(tv, y0 * row + static_cast<std::ptrdiff_t>(x1) * ch);
  const __m128 d = texel_float(tv, y1 * row + static_cast<std::ptrdiff_t>(x0) * ch);
  const __m128 e = texel_float(tv, y1 * row + static_cast<std::ptrdiff_t>(x1) * ch);
  const __m128 xw = _mm_set1_ps(w[2 * u]), yw = _mm_set1_ps(w[2 * u + 1]);
  const __m128 r0 = _mm_add_ps(a, _mm_mul_ps(xw, _mm_sub_ps(b, a)));
  const __m128 r1 = _mm_add_ps(d, _mm_mul_ps(xw, _mm_sub_ps(e, d)));
  return _mm_add_ps(r0, _mm_mul_ps(yw, _mm_sub_ps(r1, r0)));
}

// One pass at one pixel: lookups, combine, blend into the half-float colour `c`.
template <typename Half>
[[gnu::always_inline]] inline void shade_pass(const WidePass& wp, std::size_t k, const __m128d l[3],
                                              HalfRounding r, __m128& c) {
  const bool modulate = wp.combine == Combine::modulate;
  const __m128 st0 = _mm_cvtpd_ps(texcoord_pd(l, wp.tc[0] + 3 * k));
  const __m128 st = modulate ? _mm_movelh_ps(st0, _mm_cvtpd_ps(texcoord_pd(l, wp.tc[1] + 3 * k)))
                             : _mm_movelh_ps(st0, st0);
  // The wrap of sample_bilinear_softpipe, four coordinates at once.
  const __m128 size = _mm_loadu_ps(wp.size4);
  __m128 u = _mm_mul_ps(_mm_and_ps(st, _mm_cmpord_ps(st, st)), size);
  u = _mm_min_ps(size, _mm_max_ps(_mm_setzero_ps(), u));  // u < 0 ? 0 : (u > size ? size : u)
  u = _mm_sub_ps(u, _mm_set1_ps(0.5f));
  const __m128 f = floor_ps(u);
  alignas(16) std::int32_t fl[4];
  alignas(16) float w[4], s[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(fl), _mm_cvttps_epi32(f));
  _mm_store_ps(w, _mm_sub_ps(u, f));
  _mm_store_ps(s, st);
  __m128 v = lookup(wp, 0, fl, w, s);
  if (modulate) v = _mm_mul_ps(v, lookup(wp, 1, fl, w, s));
  if (wp.rgb_scale != 1) {
    const float sc = static_cast<float>(wp.rgb_scale);
    v = saturate_ps(_mm_mul_ps(v, _mm_setr_ps(sc, sc, sc, 1.0f)));
  }
  v = saturate_ps(v);
  if (wp.blend == Blend::add) v = _mm_add_ps(c, v);
  else if (wp.blend == Blend::reverse_subtract) v = _mm_sub_ps(c, v);
  c = Half::round(v, r);
}

template <typename Half>
[[gnu::always_inline]] inline unsigned shade_pixel_wide_lanes(const WideShading& ws, const std::uint8_t* act,
                                                              const std::size_t* entry, const CornerWeights& cw,
                                                              float* dst) {
  const __m128d l[3] = {_mm_set1_pd(cw.l[0]), _mm_set1_pd(cw.l[1]), _mm_set1_pd(cw.l[2])};
  const HalfRounding r = ws.profile->to_half;
  __m128 c = _mm_loadu_ps(dst);
  unsigned shaded = 0;
  for (std::size_t p = 0; p < ws.npass; ++p) {
    if (!act[p]) continue;
    shade_pass<Half>(ws.passes[p], entry[p], l, r, c);
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  _mm_storeu_ps(dst, c);
  return shaded;
}

}  // namespace lfm::raster::wide_lanes

#endif  // __SSE2__
