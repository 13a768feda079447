// The wide kernel's f16c implementation: wide_kernel_sse2.h's lanes compiled for AVX2 CPUs
// with F16C (function-level target attributes: the build stays portable, and
// wide_kernel_isa chooses this only where the CPU has both), rounding 4 lanes to half with
// vcvtps2ph (immediate 0: nearest, ties to even; 3: toward zero), as float_to_half does; a
// bilinear MODULATE pass also uses 256-bit registers (address_two_wide: two lookups'
// coordinates, indices and offsets at once; lookup_avx2: two texels per conversion), each lane
// step the SSE lanes' one.
#include "raster/exact_kernel_avx2.h"
#include "raster/wide_kernel.h"

#if defined(LFM_RASTER_AVX2)

#include "raster/wide_kernel_sse2.h"

#include <immintrin.h>

#include <cstdint>
#include <cstring>

namespace lfm::raster {

namespace {
struct HalfF16c {
  [[gnu::target("avx2,f16c")]] static __m128 round(__m128 v, HalfRounding r) {
    return r == HalfRounding::toward_zero ? _mm_cvtph_ps(_mm_cvtps_ph(v, 3)) : _mm_cvtph_ps(_mm_cvtps_ph(v, 0));
  }
};

// Two texels of one unit, at byte offsets `x` and `y` (both loadable as 4 bytes), as 8 floats:
// texel_float on each, x in the low 128-bit lane and y in the high one.
[[gnu::target("avx2,f16c")]] inline __m256 texel_pair_float(const TexView& tv, std::int32_t x, std::int32_t y) {
  std::int32_t a, b;
  std::memcpy(&a, tv.texels + x, 4);
  std::memcpy(&b, tv.texels + y, 4);
  __m256i v = _mm256_cvtepu8_epi32(_mm_insert_epi32(_mm_cvtsi32_si128(a), b, 1));
  if (!tv.rgba)  // an RGB8 texel's alpha is 255, as fetch_texel makes it
    v = _mm256_or_si256(_mm256_and_si256(v, _mm256_setr_epi32(-1, -1, -1, 0, -1, -1, -1, 0)),
                        _mm256_setr_epi32(0, 0, 0, 255, 0, 0, 0, 255));
  return _mm256_mul_ps(_mm256_cvtepi32_ps(v), _mm256_set1_ps(1.0f / 255.0f));
}

// wide_lanes::lookup for a bilinear unit whose four texels (offsets o[0..3]: (x0, y0), (x1, y0),
// (x0, y1), (x1, y1)) are loadable: both rows' lerps a + xw (b - a) in one register (row y0 in
// the low lane, y1 in the high one), then the vertical lerp; every lane lookup's operation.
[[gnu::target("avx2,f16c")]] inline __m128 lookup_avx2(const TexView& tv, const std::int32_t* o, float xw, float yw) {
  const __m256 left = texel_pair_float(tv, o[0], o[2]), right = texel_pair_float(tv, o[1], o[3]);
  const __m256 r = _mm256_add_ps(left, _mm256_mul_ps(_mm256_set1_ps(xw), _mm256_sub_ps(right, left)));
  const __m128 r0 = _mm256_castps256_ps128(r), r1 = _mm256_extractf128_ps(r, 1);
  return _mm_add_ps(r0, _mm_mul_ps(_mm_set1_ps(yw), _mm_sub_ps(r1, r0)));
}

// One bilinear lookup's addressing: the byte offsets of its four texels (x0, y0), (x1, y0),
// (x0, y1), (x1, y1), its weights (x, y), and whether all four can be loaded as 4 bytes.
struct WideTap {
  alignas(16) std::int32_t ofs[4];
  float w[2];
  bool loadable;
};

// 8 bytes at x, then 8 at y (lambdas would not inherit the avx2 target).
[[gnu::target("avx2,f16c")]] inline __m128i two_halves(const void* x, const void* y) {
  return _mm_unpacklo_epi64(_mm_loadl_epi64(static_cast<const __m128i*>(x)), _mm_loadl_epi64(static_cast<const __m128i*>(y)));
}

// Two bilinear lookups, unit ua of pass a at entry ka and unit ub of pass b at entry kb, in one
// register: both texture coordinates in one 256-bit register of doubles (the same operations
// lane by lane as texcoord_pd), the wrap as wide_lanes::shade_pass's, the texel indices and
// byte offsets as 32-bit integer lanes (the clamps of lookup: x0 = max(x, 0), x1 = min(x + 1,
// width - 1), the same integers). A pass's own two units are (a, 0) and (a, 1).
[[gnu::target("avx2,f16c")]] inline void address_two_wide(const WidePass& a, int ua, std::size_t ka,
                                                          const WidePass& b, int ub, std::size_t kb,
                                                          const __m256d l[3], WideTap& ta, WideTap& tb) {
  const TexCoord* c0 = a.tc[ua] + 3 * ka;
  const TexCoord* c1 = b.tc[ub] + 3 * kb;
  __m256d cc[3];
  for (int i = 0; i < 3; ++i)  // (s, t) of a's corner i, then b's, as doubles
    cc[i] = _mm256_cvtps_pd(_mm_castsi128_ps(two_halves(c0 + i, c1 + i)));
  const __m128 st = _mm256_cvtpd_ps(
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l[0], cc[0]), _mm256_mul_pd(l[1], cc[1])), _mm256_mul_pd(l[2], cc[2])));
  const __m128 size = _mm_castsi128_ps(two_halves(a.size4 + 2 * ua, b.size4 + 2 * ub));
  __m128 u = _mm_mul_ps(_mm_and_ps(st, _mm_cmpord_ps(st, st)), size);
  u = _mm_min_ps(size, _mm_max_ps(_mm_setzero_ps(), u));
  u = _mm_sub_ps(u, _mm_set1_ps(0.5f));
  const __m128 f = wide_lanes::floor_ps(u);
  const __m128i fl = _mm_cvttps_epi32(f);
  const __m128i stride = two_halves(a.stride4 + 2 * ua, b.stride4 + 2 * ub);
  const __m128i i0 = _mm_max_epi32(fl, _mm_setzero_si128());
  const __m128i i1 = _mm_min_epi32(_mm_add_epi32(fl, _mm_set1_epi32(1)), two_halves(a.max4 + 2 * ua, b.max4 + 2 * ub));
  // (x0 texel bytes, y0 row bytes) of both lookups, then (x1 ..., y1 ...): the offsets of
  // (x0, y0), (x1, y0), (x0, y1), (x1, y1) of lookup a, then of lookup b.
  const __m256i o = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_mullo_epi32(i0, stride)),
                                            _mm_mullo_epi32(i1, stride), 1);
  const __m256i off = _mm256_add_epi32(_mm256_permutevar8x32_epi32(o, _mm256_setr_epi32(0, 4, 0, 4, 2, 6, 2, 6)),
                                       _mm256_permutevar8x32_epi32(o, _mm256_setr_epi32(1, 1, 5, 5, 3, 3, 7, 7)));
  const __m256i last = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_set1_epi32(a.last8[4 * ua])),
                                               _mm_set1_epi32(b.last8[4 * ub]), 1);
  const unsigned over = static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpgt_epi32(off, last)));
  _mm_store_si128(reinterpret_cast<__m128i*>(ta.ofs), _mm256_castsi256_si128(off));
  _mm_store_si128(reinterpret_cast<__m128i*>(tb.ofs), _mm256_extracti128_si256(off, 1));
  const __m128 w = _mm_sub_ps(u, f);
  _mm_storel_pi(reinterpret_cast<__m64*>(ta.w), w);
  _mm_storeh_pi(reinterpret_cast<__m64*>(tb.w), w);
  ta.loadable = (over & 0xffffu) == 0;
  tb.loadable = (over >> 16) == 0;
}

// wide_lanes::shade_pass for a MODULATE pass with both units bilinear, its units addressed as
// t0 and t1: lookup_avx2 of each, the product, RGB_SCALE and the clamp, the blend into the
// colour `c`, the rounding to half. Where a texel is not loadable as 4 bytes: shade_pass.
[[gnu::target("avx2,f16c"), gnu::always_inline]] inline void shade_pass_avx2(const WidePass& wp, const WideTap& t0, const WideTap& t1,
                                                         std::size_t k, const __m128d l2[3], HalfRounding r,
                                                         __m128& c) {
  if (!t0.loadable || !t1.loadable) {
    wide_lanes::shade_pass<HalfF16c>(wp, k, l2, r, c);
    return;
  }
  __m128 v =
      _mm_mul_ps(lookup_avx2(wp.view[0], t0.ofs, t0.w[0], t0.w[1]), lookup_avx2(wp.view[1], t1.ofs, t1.w[0], t1.w[1]));
  if (wp.rgb_scale != 1) {
    const float sc = static_cast<float>(wp.rgb_scale);
    v = wide_lanes::saturate_ps(_mm_mul_ps(v, _mm_setr_ps(sc, sc, sc, 1.0f)));
  }
  v = wide_lanes::saturate_ps(v);
  if (wp.blend == Blend::add) v = _mm_add_ps(c, v);
  else if (wp.blend == Blend::reverse_subtract) v = _mm_sub_ps(c, v);
  c = HalfF16c::round(v, r);
}

// The passes a pixel shades with shared addressing, at most (its lookups are on the stack).
constexpr std::size_t kMaxSharedWidePasses = 128;

// shade_pixel_wide_f16c where units share addressing (WideShading::shares): first every unit
// that makes its own addressing, two per register (address_two_wide) in pass order, each
// shared unit pointing at its source's; then each pass shades from them (shade_pass_avx2).
[[gnu::target("avx2,f16c")]] unsigned shade_pixel_shared_f16c(const WideShading& ws, const std::uint8_t* act,
                                                             const std::size_t* entry, const __m256d l[3],
                                                             const __m128d l2[3], HalfRounding r, float* dst) {
  WideTap taps[2 * kMaxSharedWidePasses];
  const WideTap* look[2 * kMaxSharedWidePasses];
  int pending = -1;  // a lookup waiting for a second one to share its register
  for (std::size_t p = 0; p < ws.npass; ++p) {
    const WidePass& wp = ws.passes[p];
    if (!act[p] || !wp.bilinear_pair) continue;
    for (int u = 0; u < 2; ++u) {
      const int i = static_cast<int>(2 * p) + u;
      if (wp.share[u] >= 0) {
        look[i] = look[wp.share[u]];
        continue;
      }
      look[i] = &taps[i];
      if (pending < 0) {
        pending = i;
        continue;
      }
      const WidePass& pa = ws.passes[pending / 2];
      address_two_wide(pa, pending % 2, entry[pending / 2], wp, u, entry[p], l, taps[pending], taps[i]);
      pending = -1;
    }
  }
  if (pending >= 0) {
    WideTap spare;
    const WidePass& pa = ws.passes[pending / 2];
    address_two_wide(pa, pending % 2, entry[pending / 2], pa, pending % 2, entry[pending / 2], l, taps[pending], spare);
  }
  __m128 c = _mm_loadu_ps(dst);
  unsigned shaded = 0;
  for (std::size_t p = 0; p < ws.npass; ++p) {
    if (!act[p]) continue;
    const WidePass& wp = ws.passes[p];
    shaded += p > 0;  // pass 0's write was counted with its depth test
    if (wp.bilinear_pair) shade_pass_avx2(wp, *look[2 * p], *look[2 * p + 1], entry[p], l2, r, c);
    else wide_lanes::shade_pass<HalfF16c>(wp, entry[p], l2, r, c);
  }
  _mm_storeu_ps(dst, c);
  return shaded;
}
}  // namespace

// shade_pixel_wide_lanes with shade_pass_avx2 for the passes it takes.
[[gnu::target("avx2,f16c")]] unsigned shade_pixel_wide_f16c(const WideShading& ws, const std::uint8_t* act,
                                                           const std::size_t* entry, const CornerWeights& cw,
                                                           float* dst) {
  const __m128d l2[3] = {_mm_set1_pd(cw.l[0]), _mm_set1_pd(cw.l[1]), _mm_set1_pd(cw.l[2])};
  const __m256d l[3] = {_mm256_set1_pd(cw.l[0]), _mm256_set1_pd(cw.l[1]), _mm256_set1_pd(cw.l[2])};
  const HalfRounding r = ws.profile->to_half;
  if (ws.shares && ws.npass <= kMaxSharedWidePasses) return shade_pixel_shared_f16c(ws, act, entry, l, l2, r, dst);
  __m128 c = _mm_loadu_ps(dst);
  unsigned shaded = 0;
  for (std::size_t p = 0; p < ws.npass; ++p) {
    if (!act[p]) continue;
    const WidePass& wp = ws.passes[p];
    if (wp.bilinear_pair) {
      WideTap t0, t1;
      address_two_wide(wp, 0, entry[p], wp, 1, entry[p], l, t0, t1);
      shade_pass_avx2(wp, t0, t1, entry[p], l2, r, c);
    } else
      wide_lanes::shade_pass<HalfF16c>(wp, entry[p], l2, r, c);
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  _mm_storeu_ps(dst, c);
  return shaded;
}

}  // namespace lfm::raster

#else

namespace lfm::raster {
unsigned shade_pixel_wide_f16c(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst) {
  return shade_pixel_wide_sse2(ws, act, entry, cw, dst);
}
}  // namespace lfm::raster

#endif
