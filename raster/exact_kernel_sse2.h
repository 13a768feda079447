// The exact kernel's per-pixel code in SSE2 (every x86-64 build): texture coordinates and
// addressing on (s, t) as one pair of doubles, then the filter, combine and blend of a pixel
// in 16-bit lanes. SSE2 lanes round exactly as scalar double and float operations do, and
// every integer step is exact, so the results are those of the scalar code in exact_kernel.h
// and of the shared kernels (texture_sample.h, combine.h, blend.h) bit for bit. For nearest
// filtering, and where the vector form would differ or read past the texture (a NaN
// coordinate, more than 8 weight bits, a texel row within 8 bytes of the texture's end), it
// calls the scalar code.
//
// Implements, when __SSE2__ is defined (this whole header is empty otherwise): the SSE2
// addressing (address_pd and its helpers) and filtering (filter_vec), and PixelWeights,
// address_pass, PixelColor, load_color, store_color and shade_taps_mode, which
// exact_kernel_portable.h defines in portable C++ for other builds. Does not implement: the
// mode dispatch (shade_taps) or a whole pass at a pixel (shade_exact), in
// exact_kernel_pixel.h (include that header, not this one), nor the AVX2 variants
// (exact_kernel_avx2.h).
#pragma once

#if defined(__SSE2__)

#include "raster/draw_list.h"
#include "raster/exact_kernel.h"
#include "raster/interpolate.h"

#include <emmintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace lfm::raster {

// ---- Addressing: address_exact's computations on (s, t) as one pair of doubles (SSE2 lanes
// round exactly as scalar double operations do).

// floor(x) for |x| < 2^51, in double: adding and subtracting 1.5 * 2^52 rounds to the nearest
// integer, and that is one too high where it exceeds x.
inline __m128d floor_pd(__m128d x) {
  const __m128d magic = _mm_set1_pd(6755399441055744.0);  // 1.5 * 2^52
  const __m128d r = _mm_sub_pd(_mm_add_pd(x, magic), magic);
  return _mm_sub_pd(r, _mm_and_pd(_mm_cmpgt_pd(r, x), _mm_set1_pd(1.0)));
}

// std::clamp(v, lo, hi) per lane, NaN passed through as std::clamp does: maxpd(a, b) is
// a > b ? a : b and minpd(a, b) is a < b ? a : b.
inline __m128d clamp_pd(__m128d v, __m128d lo, __m128d hi) {
  return _mm_min_pd(hi, _mm_max_pd(lo, v));
}

// texcoord_exact: ((l0 * c0) + (l1 * c1)) + (l2 * c2) on (s, t).
inline __m128d texcoord_pd(const __m128d l[3], const TexCoord* corner) {
  auto load = [](const TexCoord& c) {
    return _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&c))));
  };
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(l[0], load(corner[0])), _mm_mul_pd(l[1], load(corner[1]))),
                    _mm_mul_pd(l[2], load(corner[2])));
}

// address_exact on (s, t). Bilinear: bilinear_fixed's U = floor(u * 2^f + 1/2) stays a double
// (|U| < 2^51 after the texcoord clamp), U >> f is floor(U / 2^f), and the fraction's top n
// bits are (U - 2^f floor(U / 2^f)) / 2^(f - n) truncated; all exact in double.
inline Tap address_pd(const TexView& tex, __m128d st, const TexelGrid& g) {
  const int f = g.f, n = g.n;
  if (!tex.bilinear) {
    double v[2];
    _mm_storeu_pd(v, st);
    return address_exact(tex, v[0], v[1], f, n);
  }
  const __m128d lim = _mm_set1_pd(kTexcoordClamp);
  const __m128d x = clamp_pd(st, _mm_sub_pd(_mm_setzero_pd(), lim), lim);
  const __m128d u = _mm_sub_pd(_mm_mul_pd(x, _mm_loadu_pd(tex.size)), _mm_set1_pd(0.5));
  const __m128d y = _mm_add_pd(_mm_mul_pd(u, _mm_set1_pd(g.scale)), _mm_set1_pd(0.5));
  if (_mm_movemask_pd(_mm_cmpunord_pd(y, y))) {  // NaN: the scalar code's conversions
    double v[2];
    _mm_storeu_pd(v, st);
    return address_exact(tex, v[0], v[1], f, n);
  }
  const __m128d U = floor_pd(y);
  const __m128d I = floor_pd(_mm_mul_pd(U, _mm_set1_pd(g.inv_scale)));
  const __m128d frac = _mm_sub_pd(U, _mm_mul_pd(I, _mm_set1_pd(g.scale)));
  const __m128i w = _mm_cvttpd_epi32(_mm_mul_pd(frac, _mm_set1_pd(g.inv_weight_step)));
  const __m128d zero = _mm_setzero_pd(), hi = _mm_loadu_pd(tex.max_index);
  const __m128i i0 = _mm_cvttpd_epi32(clamp_pd(I, zero, hi));
  const __m128i i1 = _mm_cvttpd_epi32(clamp_pd(_mm_add_pd(I, _mm_set1_pd(1.0)), zero, hi));
  const int ch = tex.rgba ? 4 : 3;
  const std::size_t row = static_cast<std::size_t>(tex.width) * ch;
  const int x0 = _mm_cvtsi128_si32(i0), y0 = _mm_cvtsi128_si32(_mm_srli_si128(i0, 4));
  const int x1 = _mm_cvtsi128_si32(i1), y1 = _mm_cvtsi128_si32(_mm_srli_si128(i1, 4));
  Tap tap;
  tap.wu = _mm_cvtsi128_si32(w);
  tap.wv = _mm_cvtsi128_si32(_mm_srli_si128(w, 4));
  tap.p0 = tex.texels + y0 * row + static_cast<std::size_t>(x0) * ch;
  tap.p1 = tex.texels + y1 * row + static_cast<std::size_t>(x0) * ch;
  tap.di = static_cast<std::uint32_t>((x1 - x0) * ch);
  return tap;
}

// A pixel's corner weights, as the lookups read them.
struct PixelWeights {
  __m128d l[3];
  explicit PixelWeights(const CornerWeights& cw)
      : l{_mm_set1_pd(cw.l[0]), _mm_set1_pd(cw.l[1]), _mm_set1_pd(cw.l[2])} {}
};

// The lookups of pass entry `k` at a pixel (texture 1's only for MODULATE).
[[gnu::always_inline]] inline void address_pass(const ExactPass& ep, std::size_t k,
                                                const PixelWeights& pw, const TexelGrid& g, Tap taps[2]) {
  taps[0] = address_pd(ep.tex0, texcoord_pd(pw.l, ep.tc0 + 3 * k), g);
  if (ep.modulate) taps[1] = address_pd(ep.tex1, texcoord_pd(pw.l, ep.tc1 + 3 * k), g);
}

// ---- Filtering, combine and blend of one pixel in 16-bit lanes.

// A pixel's colour while its passes are blended: R, G, B, A in 16-bit lanes 0..3.
using PixelColor = __m128i;
inline PixelColor load_color(const std::uint8_t* d) {
  std::int32_t v;
  std::memcpy(&v, d, 4);
  return _mm_unpacklo_epi8(_mm_cvtsi32_si128(v), _mm_setzero_si128());
}
inline void store_color(PixelColor c, std::uint8_t* d) {
  const std::int32_t v = _mm_cvtsi128_si32(_mm_packus_epi16(c, c));
  std::memcpy(d, &v, 4);
}

// Texels i0 and i1 of one row as 16-bit lanes (i0.r, i1.r, i0.g, i1.g, i0.b, i1.b, i0.a, i1.a),
// from one 8-byte load (the caller checks that it stays inside the texture); an RGB8 texel's
// alpha lane holds the next texel's red, which filter_vec replaces.
inline __m128i texel_pair(const std::uint8_t* p, std::uint32_t di) {
  const __m128i v = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
  const __m128i b = _mm_srl_epi64(v, _mm_cvtsi32_si128(static_cast<int>(8 * di)));
  return _mm_unpacklo_epi8(_mm_unpacklo_epi8(v, b), _mm_setzero_si128());
}

// filter_exact as 16-bit lanes 0..3. The sum of the four weighted texels is computed as
// (t00 (1 - wu) + t10 wu)(1 - wv) + (t01 (1 - wu) + t11 wu) wv, the same integer: the row
// sums in 32-bit integers (pmaddwd), the column step in float, exact for n <= 8 because every
// product and the sum are integers below 255 * 2^(2n) <= 2^24 - 1.
[[gnu::always_inline]] inline __m128i filter_vec(const Tap& tap, const TexView& tex, const TexelGrid& g) {
  if (!g.vector_filter || tap.p1 - tex.texels > tex.last_load) {
    std::uint32_t o[4];
    filter_exact(tap, tex.rgba, g.n, o);
    return _mm_setr_epi16(static_cast<short>(o[0]), static_cast<short>(o[1]),
                          static_cast<short>(o[2]), static_cast<short>(o[3]), 0, 0, 0, 0);
  }
  const int one = 1 << g.n;
  const __m128i wh = _mm_set1_epi32(static_cast<int>((static_cast<unsigned>(tap.wu) << 16) |
                                                     static_cast<unsigned>(one - tap.wu)));
  const __m128i r0 = _mm_madd_epi16(texel_pair(tap.p0, tap.di), wh);
  const __m128i r1 = _mm_madd_epi16(texel_pair(tap.p1, tap.di), wh);
  const __m128 sum = _mm_add_ps(_mm_mul_ps(_mm_cvtepi32_ps(r0), _mm_set1_ps(static_cast<float>(one - tap.wv))),
                                _mm_mul_ps(_mm_cvtepi32_ps(r1), _mm_set1_ps(static_cast<float>(tap.wv))));
  const __m128i q = _mm_srl_epi32(_mm_add_epi32(_mm_cvttps_epi32(sum), _mm_set1_epi32(1 << (2 * g.n - 1))),
                                  _mm_cvtsi32_si128(2 * g.n));
  const __m128i v = _mm_packs_epi32(q, q);
  return tex.rgba ? v : _mm_insert_epi16(v, 255, 3);  // RGB8: alpha 255 (see filter_exact)
}

// Filters a pass's lookups, combines them and blends the result into `dst` (exact arithmetic:
// combine's exact products, blend's unorm8_saturate), for one combine and blend mode, in
// 16-bit lanes:
//   MODULATE a * b <= 65025 fits; RGB_SCALE doubles lanes 0..2 with saturation at 65535, and
//   round_div255(x) = (x + 127) / 255 is ((x + 127) * 0x8081) >> 23 for x + 127 < 2^16
//   (checked for all 2^16 values). Where the product times the scale, plus 127, saturates,
//   the exact quotient is at least 257 and the computed one 257: both clamp to 255.
// combine_blend is the part after filtering (a, b: the filtered texels in 16-bit lanes 0..3;
// b is read for MODULATE only), shared with the AVX2 variants that filter both lookups at once
// and that blend two pixels at once (the second in lanes 4..7: every step is lane by lane).
template <bool Modulate, Blend Mode>
[[gnu::always_inline]] inline void combine_blend(const ExactPass& ep, __m128i a, __m128i b, PixelColor& dst) {
  __m128i x = Modulate ? _mm_mullo_epi16(a, b) : a;
  // RGB_SCALE applies to lanes 0..2 and 4..6: the AVX2 kernel keeps two pixels in lanes 0..3
  // and 4..7 (one pixel's lanes 4..7 are never stored).
  const __m128i rgb = _mm_setr_epi16(-1, -1, -1, 0, -1, -1, -1, 0);
  for (std::uint32_t sc = ep.rgb_scale; sc > 1; sc >>= 1) x = _mm_adds_epu16(x, _mm_and_si128(x, rgb));
  if (Modulate)
    x = _mm_srli_epi16(_mm_mulhi_epu16(_mm_adds_epu16(x, _mm_set1_epi16(127)),
                                       _mm_set1_epi16(static_cast<short>(0x8081))),
                       7);
  const __m128i src = _mm_min_epi16(x, _mm_set1_epi16(255));
  if (Mode == Blend::add) dst = _mm_min_epi16(_mm_adds_epu16(dst, src), _mm_set1_epi16(255));
  else if (Mode == Blend::reverse_subtract) dst = _mm_subs_epu16(dst, src);
  else dst = src;
}

template <bool Modulate, Blend Mode>
inline void shade_taps_mode(const ExactPass& ep, const Tap taps[2], const TexelGrid& g, PixelColor& dst) {
  const __m128i a = filter_vec(taps[0], ep.tex0, g);
  combine_blend<Modulate, Mode>(ep, a, Modulate ? filter_vec(taps[1], ep.tex1, g) : a, dst);
}

}  // namespace lfm::raster

#endif  // __SSE2__
