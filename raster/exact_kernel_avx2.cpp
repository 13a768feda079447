#include "raster/exact_kernel_avx2.h"

#if defined(LFM_RASTER_AVX2)

#include "raster/exact_kernel_pixel.h"

#include <immintrin.h>

#include <cstdlib>
#include <cstring>

namespace lfm::raster {

bool use_avx2() {
  const char* isa = std::getenv("LFM_RASTER_ISA");
  if (isa && std::strcmp(isa, "sse2") == 0) return false;
  return __builtin_cpu_supports("avx2");
}

namespace {

// address_pd for both lookups of a bilinear MODULATE pass at once, (s0, t0, s1, t1) in one
// AVX register; the same double operations (floor is vroundpd, exact), for CPUs with AVX2
// (checked at run time; no FMA: every multiply and add still rounds on its own).
[[gnu::target("avx2")]] inline void address_pair_avx2(const ExactPass& ep, std::size_t k,
                                                      const __m256d l[3], const TexelGrid& g,
                                                      Tap taps[2]) {
  const TexCoord* c0 = ep.tc0 + 3 * k;
  const TexCoord* c1 = ep.tc1 + 3 * k;
  __m256d c[3];
  for (int i = 0; i < 3; ++i) {  // (s0, t0, s1, t1) of corner i, as doubles
    const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c0 + i));
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c1 + i));
    c[i] = _mm256_cvtps_pd(_mm_castsi128_ps(_mm_unpacklo_epi64(a, b)));
  }
  const __m256d st = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l[0], c[0]), _mm256_mul_pd(l[1], c[1])),
                                   _mm256_mul_pd(l[2], c[2]));
  const __m256d lim = _mm256_set1_pd(kTexcoordClamp);
  const __m256d x = _mm256_min_pd(lim, _mm256_max_pd(_mm256_sub_pd(_mm256_setzero_pd(), lim), st));
  const __m256d u = _mm256_sub_pd(_mm256_mul_pd(x, _mm256_loadu_pd(ep.size4)), _mm256_set1_pd(0.5));
  const __m256d y = _mm256_add_pd(_mm256_mul_pd(u, _mm256_set1_pd(g.scale)), _mm256_set1_pd(0.5));
  if (_mm256_movemask_pd(_mm256_cmp_pd(y, y, _CMP_UNORD_Q))) {  // NaN: the scalar path
    double v[4];
    _mm256_storeu_pd(v, st);
    taps[0] = address_exact(ep.tex0, v[0], v[1], g.f, g.n);
    taps[1] = address_exact(ep.tex1, v[2], v[3], g.f, g.n);
    return;
  }
  const __m256d U = _mm256_floor_pd(y);
  const __m256d I = _mm256_floor_pd(_mm256_mul_pd(U, _mm256_set1_pd(g.inv_scale)));
  const __m256d frac = _mm256_sub_pd(U, _mm256_mul_pd(I, _mm256_set1_pd(g.scale)));
  const __m128i w = _mm256_cvttpd_epi32(_mm256_mul_pd(frac, _mm256_set1_pd(g.inv_weight_step)));
  const __m256d zero = _mm256_setzero_pd(), hi = _mm256_loadu_pd(ep.max4);
  const __m256d I0 = _mm256_min_pd(hi, _mm256_max_pd(zero, I));
  const __m256d I1 = _mm256_min_pd(hi, _mm256_max_pd(zero, _mm256_add_pd(I, _mm256_set1_pd(1.0))));
  // (i0 * texel bytes, j0 * row bytes, ...): below 2^30, the largest texture's size.
  const __m128i stride = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ep.stride4));
  const __m128i o0 = _mm_mullo_epi32(_mm256_cvttpd_epi32(I0), stride);
  const __m128i o1 = _mm_mullo_epi32(_mm256_cvttpd_epi32(I1), stride);
  const TexView* tv[2] = {&ep.tex0, &ep.tex1};
  const int x0[2] = {_mm_extract_epi32(o0, 0), _mm_extract_epi32(o0, 2)};
  const int y0[2] = {_mm_extract_epi32(o0, 1), _mm_extract_epi32(o0, 3)};
  const int x1[2] = {_mm_extract_epi32(o1, 0), _mm_extract_epi32(o1, 2)};
  const int y1[2] = {_mm_extract_epi32(o1, 1), _mm_extract_epi32(o1, 3)};
  const int wu[2] = {_mm_extract_epi32(w, 0), _mm_extract_epi32(w, 2)};
  const int wv[2] = {_mm_extract_epi32(w, 1), _mm_extract_epi32(w, 3)};
  for (int t = 0; t < 2; ++t) {
    if (!tv[t]->bilinear) {  // nearest: address_exact on this lookup's (s, t)
      double v[4];
      _mm256_storeu_pd(v, st);
      taps[t] = address_exact(*tv[t], v[2 * t], v[2 * t + 1], g.f, g.n);
      continue;
    }
    taps[t].p0 = tv[t]->texels + y0[t] + x0[t];
    taps[t].p1 = tv[t]->texels + y1[t] + x0[t];
    taps[t].di = static_cast<std::uint32_t>(x1[t] - x0[t]);
    taps[t].wu = wu[t];
    taps[t].wv = wv[t];
  }
}

}  // namespace

[[gnu::target("avx2")]] void address_pixel_avx2(const ExactPass* passes, std::size_t npass,
                                               const std::uint8_t* act, const std::size_t* entry,
                                               const CornerWeights& cw, const TexelGrid& g, Tap* taps) {
  const __m256d l[3] = {_mm256_set1_pd(cw.l[0]), _mm256_set1_pd(cw.l[1]), _mm256_set1_pd(cw.l[2])};
  const PixelWeights pw(cw);
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    if (passes[p].modulate) address_pair_avx2(passes[p], entry[p], l, g, taps + 2 * p);
    else address_pass(passes[p], entry[p], pw, g, taps + 2 * p);
  }
}

[[gnu::target("avx2")]] unsigned shade_pixel_avx2(const ExactPass* passes, std::size_t npass,
                                                  const std::uint8_t* act, const Tap* taps,
                                                  const TexelGrid& g, std::uint8_t* d) {
  PixelColor c = load_color(d);
  unsigned shaded = 0;
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    shade_taps(passes[p], taps + 2 * p, g, c);
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  store_color(c, d);
  return shaded;
}

}  // namespace lfm::raster

#endif  // LFM_RASTER_AVX2
