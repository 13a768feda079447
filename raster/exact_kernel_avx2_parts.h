// The exact kernel's AVX2 building blocks (internal: included by exact_kernel_avx2.cpp and
// exact_kernel_avx512.cpp only): the two-pixel addressing of a MODULATE pass or of one lookup,
// the filter of both lookups of a pass in one register, and a pass's shading at two pixels.
// Every function is compiled for AVX2 (function-level target attributes), so it may only be
// called from code that runs where use_avx2() (exact_kernel_avx2.h, which it does not include).
#pragma once

#include "raster/exact_kernel_pixel.h"

#if defined(LFM_RASTER_AVX2)

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace lfm::raster::avx2 {

// Two taps a and b written as vectors from their (i, j) offsets o0 = (i0 texel bytes, j0 row
// bytes, ...) and o1 (the same of i1, j1), a's in lanes 0 and 1, b's in 2 and 3, their weights
// w = (wu a, wv a, wu b, wv b) and their textures' first texels `base` (a, b, a, b): pointers
// (texels + j0 row + i0 texel, texels + j1 row + i0 texel) from one horizontal add, and (i1 -
// i0 bytes, wu, wv); the same integers address_exact computes (offsets below 2^31: a
// texture's size). Returns the row offsets (p0 a, p0 b, p1 a, p1 b), for the loads' checks.
[[gnu::target("avx2")]] inline __m128i write_taps(__m128i o0, __m128i o1, __m128i w, __m256i base, Tap& a, Tap& b) {
  static_assert(offsetof(Tap, p1) == offsetof(Tap, p0) + 8 && offsetof(Tap, wu) == offsetof(Tap, di) + 4 &&
                offsetof(Tap, wv) == offsetof(Tap, di) + 8 && sizeof(Tap) >= offsetof(Tap, di) + 16);
  const __m128i off = _mm_hadd_epi32(o0, _mm_blend_epi32(o0, o1, 0b1010));  // p0 a, p0 b, p1 a, p1 b
  const __m256i ptr = _mm256_permute4x64_epi64(_mm256_add_epi64(base, _mm256_cvtepi32_epi64(off)),
                                               _MM_SHUFFLE(3, 1, 2, 0));  // p0 a, p1 a, p0 b, p1 b
  const __m128i d = _mm_sub_epi32(o1, o0);                               // di a, -, di b, -
  const __m128i da = _mm_blend_epi32(_mm_shuffle_epi32(w, _MM_SHUFFLE(3, 1, 0, 0)), d, 0b0001);
  const __m128i db = _mm_blend_epi32(_mm_shuffle_epi32(w, _MM_SHUFFLE(3, 3, 2, 0)),
                                     _mm_shuffle_epi32(d, _MM_SHUFFLE(3, 3, 3, 2)), 0b0001);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&a.p0), _mm256_castsi256_si128(ptr));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&b.p0), _mm256_extracti128_si256(ptr, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&a.di), da);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&b.di), db);
  return off;
}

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
  const __m256i base = _mm256_setr_epi64x(reinterpret_cast<long long>(ep.tex0.texels),
                                          reinterpret_cast<long long>(ep.tex1.texels),
                                          reinterpret_cast<long long>(ep.tex0.texels),
                                          reinterpret_cast<long long>(ep.tex1.texels));
  write_taps(o0, o1, w, base, taps[0], taps[1]);
  const TexView* tv[2] = {&ep.tex0, &ep.tex1};
  for (int t = 0; t < 2; ++t) {
    if (tv[t]->bilinear) continue;  // nearest: address_exact on this lookup's (s, t)
    double v[4];
    _mm256_storeu_pd(v, st);
    taps[t] = address_exact(*tv[t], v[2 * t], v[2 * t + 1], g.f, g.n);
  }
}

// Two texel rows, 8 bytes each, in the low halves of the two 128-bit lanes (lambdas would not
// inherit the avx2 target).
[[gnu::target("avx2")]] inline __m256i rows_avx2(const std::uint8_t* lo, const std::uint8_t* hi) {
  return _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(lo))),
                                 _mm_loadl_epi64(reinterpret_cast<const __m128i*>(hi)), 1);
}

// texel_pair on both lanes: each row shifted by its own texel step (`shift`: 8 di bits).
[[gnu::target("avx2")]] inline __m256i pairs_avx2(__m256i v, __m256i shift) {
  return _mm256_unpacklo_epi8(_mm256_unpacklo_epi8(v, _mm256_srlv_epi64(v, shift)), _mm256_setzero_si256());
}

// filter_vec's sums for both lookups of a MODULATE pass at once: texture 0's rows in the low
// 128-bit lane, texture 1's in the high one (AVX2's byte unpacks, pmaddwd and shifts work per
// lane), the four channels of each as 32-bit integers, rounded and shifted as filter_vec's.
// The column step is in 32-bit integers where filter_vec's is in float: the same integer,
// because filter_vec's float products and sum are integers below 2^24, exact in float (the
// caller checks what filter_vec checks: n <= 8, and both rows of both lookups loadable).
// Lookup 0's tap is `ta` with its rows moved by `sa` bytes, lookup 1's `tb` moved by `sb`
// (ExactPass::share_shift; 0 for a lookup's own tap).
[[gnu::target("avx2")]] inline __m256i filter_sums_avx2(const Tap& ta, std::ptrdiff_t sa, const Tap& tb,
                                                        std::ptrdiff_t sb, const TexelGrid& g) {
  const __m256i shift = _mm256_setr_epi64x(8 * ta.di, 0, 8 * tb.di, 0);
  // The weights (wu, wv) of both lookups, adjacent in Tap, as (wu_a, wv_a, wu_b, wv_b), then
  // spread over each lookup's lane.
  static_assert(offsetof(Tap, wv) == offsetof(Tap, wu) + sizeof(int));
  const __m128i w = _mm_unpacklo_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&ta.wu)),
                                       _mm_loadl_epi64(reinterpret_cast<const __m128i*>(&tb.wu)));
  const __m256i wu = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(w), _mm256_setr_epi32(0, 0, 0, 0, 2, 2, 2, 2));
  const __m256i wv = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(w), _mm256_setr_epi32(1, 1, 1, 1, 3, 3, 3, 3));
  const __m256i one = _mm256_set1_epi32(1 << g.n);
  const __m256i wh = _mm256_or_si256(_mm256_slli_epi32(wu, 16), _mm256_sub_epi32(one, wu));
  const __m256i r0 = _mm256_madd_epi16(pairs_avx2(rows_avx2(moved_row(ta.p0, sa), moved_row(tb.p0, sb)), shift), wh);
  const __m256i r1 = _mm256_madd_epi16(pairs_avx2(rows_avx2(moved_row(ta.p1, sa), moved_row(tb.p1, sb)), shift), wh);
  const __m256i sum = _mm256_add_epi32(_mm256_mullo_epi32(r0, _mm256_sub_epi32(one, wv)), _mm256_mullo_epi32(r1, wv));
  return _mm256_srl_epi32(_mm256_add_epi32(sum, _mm256_set1_epi32(1 << (2 * g.n - 1))), _mm_cvtsi32_si128(2 * g.n));
}

// filter_vec for both lookups of a MODULATE pass at once: a and b are filter_vec's results bit
// for bit (filter_sums_avx2).
[[gnu::target("avx2")]] inline void filter_pair_avx2(const ExactPass& ep, const Tap taps[2], const TexelGrid& g,
                                                     __m128i& a, __m128i& b) {
  const __m256i q = filter_sums_avx2(taps[0], 0, taps[1], 0, g);
  const __m256i v = _mm256_packs_epi32(q, q);
  a = _mm256_castsi256_si128(v);
  b = _mm256_extracti128_si256(v, 1);
  if (!ep.tex0.rgba) a = _mm_insert_epi16(a, 255, 3);  // RGB8: alpha 255 (see filter_exact)
  if (!ep.tex1.rgba) b = _mm_insert_epi16(b, 255, 3);
}

// shade_taps for a MODULATE pass whose lookups filter_pair_avx2 can filter; false otherwise.
[[gnu::target("avx2")]] inline bool shade_modulate_avx2(const ExactPass& ep, const Tap taps[2], const TexelGrid& g,
                                                        PixelColor& c) {
  if (!ep.modulate || !g.vector_filter || taps[0].p1 - ep.tex0.texels > ep.tex0.last_load ||
      taps[1].p1 - ep.tex1.texels > ep.tex1.last_load)
    return false;
  __m128i a, b;
  filter_pair_avx2(ep, taps, g, a, b);
  switch (ep.blend) {
    case Blend::none: combine_blend<true, Blend::none>(ep, a, b, c); break;
    case Blend::add: combine_blend<true, Blend::add>(ep, a, b, c); break;
    default: combine_blend<true, Blend::reverse_subtract>(ep, a, b, c); break;
  }
  return true;
}

// address_pair_avx2's texture coordinates and fixed-point grid position y = (x * size - 1/2)
// * 2^f + 1/2 for one pixel's corner weights `l`, the corners `c` given.
[[gnu::target("avx2")]] inline __m256d grid_avx2(const __m256d l[3], const __m256d c[3], __m256d size,
                                                 const TexelGrid& g, __m256d& st) {
  st = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l[0], c[0]), _mm256_mul_pd(l[1], c[1])), _mm256_mul_pd(l[2], c[2]));
  const __m256d lim = _mm256_set1_pd(kTexcoordClamp);
  const __m256d x = _mm256_min_pd(lim, _mm256_max_pd(_mm256_sub_pd(_mm256_setzero_pd(), lim), st));
  const __m256d u = _mm256_sub_pd(_mm256_mul_pd(x, size), _mm256_set1_pd(0.5));
  return _mm256_add_pd(_mm256_mul_pd(u, _mm256_set1_pd(g.scale)), _mm256_set1_pd(0.5));
}

// address_pair_avx2's steps from y to the texel indices (i0, j0, ...), (i1, j1, ...) and the
// weights, as 32-bit integers.
[[gnu::target("avx2")]] inline void indices_avx2(__m256d y, __m256d hi, const TexelGrid& g, __m128i& i0,
                                                 __m128i& i1, __m128i& w) {
  const __m256d U = _mm256_floor_pd(y);
  const __m256d I = _mm256_floor_pd(_mm256_mul_pd(U, _mm256_set1_pd(g.inv_scale)));
  const __m256d frac = _mm256_sub_pd(U, _mm256_mul_pd(I, _mm256_set1_pd(g.scale)));
  w = _mm256_cvttpd_epi32(_mm256_mul_pd(frac, _mm256_set1_pd(g.inv_weight_step)));
  const __m256d zero = _mm256_setzero_pd();
  i0 = _mm256_cvttpd_epi32(_mm256_min_pd(hi, _mm256_max_pd(zero, I)));
  i1 = _mm256_cvttpd_epi32(_mm256_min_pd(hi, _mm256_max_pd(zero, _mm256_add_pd(I, _mm256_set1_pd(1.0)))));
}

// Whether filter_sums_avx2 may filter a MODULATE pass's two lookups (see shade_modulate_avx2).
inline bool pair_loadable(const ExactPass& ep, const Tap taps[2]) {
  return taps[0].p1 - ep.tex0.texels <= ep.tex0.last_load && taps[1].p1 - ep.tex1.texels <= ep.tex1.last_load;
}

[[gnu::target("avx2")]] inline __m256i halves(__m128i lo, __m128i hi) {
  return _mm256_inserti128_si256(_mm256_castsi128_si256(lo), hi, 1);
}

// address_pair_avx2 at two pixels A and B of the same pass entry (both textures bilinear): the
// corners are loaded once, each pixel's doubles are address_pair_avx2's, and the integer steps
// of both pixels share one register, A in the low 128-bit lane and B in the high one (every
// step lane by lane, so each lane's integers are address_pair_avx2's).
// Returns pair_loadable(ep, ta) && pair_loadable(ep, tb) (below), from the offsets it has.
[[gnu::target("avx2")]] inline bool address_two_pass_avx2(const ExactPass& ep, std::size_t k, const __m256d la[3],
                                                          const __m256d lb[3], const TexelGrid& g, Tap ta[2],
                                                          Tap tb[2]) {
  const TexCoord* c0 = ep.tc0 + 3 * k;
  const TexCoord* c1 = ep.tc1 + 3 * k;
  __m256d c[3];
  for (int i = 0; i < 3; ++i) {
    const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c0 + i));
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c1 + i));
    c[i] = _mm256_cvtps_pd(_mm_castsi128_ps(_mm_unpacklo_epi64(a, b)));
  }
  const __m256d size = _mm256_loadu_pd(ep.size4);
  __m256d sta, stb;
  const __m256d ya = grid_avx2(la, c, size, g, sta), yb = grid_avx2(lb, c, size, g, stb);
  if (_mm256_movemask_pd(_mm256_or_pd(_mm256_cmp_pd(ya, ya, _CMP_UNORD_Q), _mm256_cmp_pd(yb, yb, _CMP_UNORD_Q)))) {
    address_pair_avx2(ep, k, la, g, ta);  // NaN: pixel by pixel (the scalar path)
    address_pair_avx2(ep, k, lb, g, tb);
    return pair_loadable(ep, ta) && pair_loadable(ep, tb);
  }
  const __m256d hi = _mm256_loadu_pd(ep.max4);
  __m128i i0a, i1a, wa, i0b, i1b, wb;
  indices_avx2(ya, hi, g, i0a, i1a, wa);
  indices_avx2(yb, hi, g, i0b, i1b, wb);
  const __m256i stride = _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(ep.stride4)));
  const __m256i o0 = _mm256_mullo_epi32(halves(i0a, i0b), stride);
  const __m256i o1 = _mm256_mullo_epi32(halves(i1a, i1b), stride);
  const __m256i w = halves(wa, wb);
  const __m256i off = _mm256_hadd_epi32(o0, _mm256_blend_epi32(o0, o1, 0b10101010));
  const __m256i base = _mm256_setr_epi64x(reinterpret_cast<long long>(ep.tex0.texels),
                                          reinterpret_cast<long long>(ep.tex1.texels),
                                          reinterpret_cast<long long>(ep.tex0.texels),
                                          reinterpret_cast<long long>(ep.tex1.texels));
  const __m256i pa = _mm256_permute4x64_epi64(_mm256_add_epi64(base, _mm256_cvtepi32_epi64(_mm256_castsi256_si128(off))),
                                              _MM_SHUFFLE(3, 1, 2, 0));
  const __m256i pb = _mm256_permute4x64_epi64(_mm256_add_epi64(base, _mm256_cvtepi32_epi64(_mm256_extracti128_si256(off, 1))),
                                              _MM_SHUFFLE(3, 1, 2, 0));
  const __m256i d = _mm256_sub_epi32(o1, o0);
  const __m256i da = _mm256_blend_epi32(_mm256_shuffle_epi32(w, _MM_SHUFFLE(3, 1, 0, 0)), d, 0b00010001);
  const __m256i db = _mm256_blend_epi32(_mm256_shuffle_epi32(w, _MM_SHUFFLE(3, 3, 2, 0)),
                                        _mm256_shuffle_epi32(d, _MM_SHUFFLE(3, 3, 3, 2)), 0b00010001);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&ta[0].p0), _mm256_castsi256_si128(pa));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&ta[1].p0), _mm256_extracti128_si256(pa, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&tb[0].p0), _mm256_castsi256_si128(pb));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&tb[1].p0), _mm256_extracti128_si256(pb, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&ta[0].di), _mm256_castsi256_si128(da));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&ta[1].di), _mm256_castsi256_si128(db));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&tb[0].di), _mm256_extracti128_si256(da, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&tb[1].di), _mm256_extracti128_si256(db, 1));
  // off holds every texel-row offset of both pixels (p0 and p1 of each texture); p0 <= p1
  // (j0 <= j1), so all of them within last_load is pair_loadable for both.
  const __m256i last = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ep.last8));
  return _mm256_testz_si256(_mm256_cmpgt_epi32(off, last), _mm256_cmpgt_epi32(off, last)) != 0;
}

// Lookup U of a bilinear MODULATE pass at two pixels A and B in one register: A's (s, t) in
// lanes 0 and 1, B's in lanes 2 and 3 (`l`: A's corner weights in lanes 0 and 1, B's in 2 and
// 3), every lane's doubles and integers those of address_pair_avx2 for that lookup (the lanes
// of the other lookup there hold pixel B's here). Returns whether both pixels' texel rows can
// be loaded (pair_loadable's test for lookup U).
template <int U>
[[gnu::target("avx2")]] inline bool address_lookup_two_avx2(const ExactPass& ep, std::size_t k, const __m256d l[3],
                                                            const TexelGrid& g, Tap& ta, Tap& tb) {
  const TexCoord* tc = (U ? ep.tc1 : ep.tc0) + 3 * k;
  const TexView& tex = U ? ep.tex1 : ep.tex0;
  __m256d c[3];
  for (int i = 0; i < 3; ++i) {
    const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(tc + i));
    c[i] = _mm256_cvtps_pd(_mm_castsi128_ps(_mm_unpacklo_epi64(a, a)));
  }
  const __m256d size = _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(ep.size4 + 2 * U));
  __m256d st;
  const __m256d y = grid_avx2(l, c, size, g, st);
  if (_mm256_movemask_pd(_mm256_cmp_pd(y, y, _CMP_UNORD_Q))) {  // NaN: the scalar path
    double v[4];
    _mm256_storeu_pd(v, st);
    ta = address_exact(tex, v[0], v[1], g.f, g.n);
    tb = address_exact(tex, v[2], v[3], g.f, g.n);
    return ta.p1 - tex.texels <= tex.last_load && tb.p1 - tex.texels <= tex.last_load;
  }
  __m128i i0, i1, w;
  indices_avx2(y, _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(ep.max4 + 2 * U)), g, i0, i1, w);
  const __m128i s2 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(ep.stride4 + 2 * U));
  const __m128i stride = _mm_unpacklo_epi64(s2, s2);
  const __m128i o0 = _mm_mullo_epi32(i0, stride);
  const __m128i o1 = _mm_mullo_epi32(i1, stride);
  const __m128i off =
      write_taps(o0, o1, w, _mm256_set1_epi64x(reinterpret_cast<long long>(tex.texels)), ta, tb);  // A, B
  // off holds the four texel-row offsets; all within last_load is pair_loadable's test.
  const __m128i over = _mm_cmpgt_epi32(off, _mm_set1_epi32(ep.last8[U]));
  return _mm_testz_si128(over, over) != 0;
}

// A tap of another texture of the same size and format moved to this lookup's texture by
// `shift` bytes (written as two 16-byte vectors: a copy of the struct goes through the stack).
[[gnu::target("avx2")]] inline void move_tap(const Tap& from, std::ptrdiff_t shift, Tap& to) {
  const __m128i p = _mm_add_epi64(_mm_loadu_si128(reinterpret_cast<const __m128i*>(&from.p0)), _mm_set1_epi64x(shift));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&to.p0), p);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&to.di), _mm_loadu_si128(reinterpret_cast<const __m128i*>(&from.di)));
}

// The combine and blend of a pass at two pixels whose colours are `c`: a and b are its lookups'
// filtered texels, A's in 16-bit lanes 0..3 and B's in 4..7.
[[gnu::target("avx2")]] inline void combine_two(const ExactPass& ep, __m128i a, __m128i b, __m128i& c) {
  switch (ep.blend) {
    case Blend::none: combine_blend<true, Blend::none>(ep, a, b, c); break;
    case Blend::add: combine_blend<true, Blend::add>(ep, a, b, c); break;
    default: combine_blend<true, Blend::reverse_subtract>(ep, a, b, c); break;
  }
}

// combine_two after filtering: an RGB8 texture's alpha set to 255 (see filter_exact), and
// with `kept` each lookup this pass is a source of kept in its slot (ExactPass::keep_slot).
[[gnu::target("avx2")]] inline void combine_filtered_two(const ExactPass& ep, __m128i a, __m128i b, __m128i& c,
                                                         __m128i* kept) {
  const __m128i opaque = _mm_set1_epi16(255);
  if (!ep.tex0.rgba) a = _mm_blend_epi16(a, opaque, 0b10001000);
  if (!ep.tex1.rgba) b = _mm_blend_epi16(b, opaque, 0b10001000);
  if (kept) {
    if (ep.keep_slot[0] >= 0) kept[ep.keep_slot[0]] = a;
    if (ep.keep_slot[1] >= 0) kept[ep.keep_slot[1]] = b;
  }
  combine_two(ep, a, b, c);
}

// One pass at two pixels whose colours are `c`, A in 16-bit lanes 0..3 and B in 4..7: both
// pixels' filter sums packed into one register per texture (packssdw works per lane, so the
// low lane holds A's and B's texture 0, the high lane their texture 1), then combine_blend on
// both at once.
// Linked: `ta` and `tb` are the pixels' taps of every pass, and each lookup is read where
// ExactPass::tap_index says (a shared lookup from its source's tap, moved to its texture);
// else they are the pass's own two taps at each pixel.
// With `kept` (shade_two_pairs_avx2's slots, see ExactPass::reuses): a pass that reuses
// lookups reads their filtered texels from it, and a source keeps its own there.
template <bool Linked>
[[gnu::target("avx2")]] inline void shade_two_pair_avx2(const ExactPass& ep, const Tap* ta, const Tap* tb,
                                                        const TexelGrid& g, __m128i& c, __m128i* kept = nullptr) {
  if (kept && ep.reuses()) {
    combine_two(ep, kept[ep.from_slot[0]], kept[ep.from_slot[1]], c);
    return;
  }
  const int i0 = Linked ? ep.tap_index[0] : 0, i1 = Linked ? ep.tap_index[1] : 1;
  const std::ptrdiff_t s0 = Linked ? ep.share_shift[0] : 0, s1 = Linked ? ep.share_shift[1] : 0;
  const __m256i v =
      _mm256_packs_epi32(filter_sums_avx2(ta[i0], s0, ta[i1], s1, g), filter_sums_avx2(tb[i0], s0, tb[i1], s1, g));
  combine_filtered_two(ep, _mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1), c, kept);
}

[[gnu::target("avx2")]] inline void shade_two_pass_avx2(const ExactPass& ep, const Tap ta[2], const Tap tb[2],
                                                        const TexelGrid& g, __m128i& c) {
  if (ep.bilinear_pair && g.vector_filter && pair_loadable(ep, ta) && pair_loadable(ep, tb)) {
    shade_two_pair_avx2<false>(ep, ta, tb, g, c);
    return;
  }
  // Pixel by pixel, each in lanes 0..3 of its own register.
  PixelColor ca = c, cb = _mm_srli_si128(c, 8);
  if (!shade_modulate_avx2(ep, ta, g, ca)) shade_taps(ep, ta, g, ca);
  if (!shade_modulate_avx2(ep, tb, g, cb)) shade_taps(ep, tb, g, cb);
  c = _mm_unpacklo_epi64(ca, cb);
}

// The passes after pass 0 of shade_two_pairs_avx2, each through shade_two_pair_avx2 (with
// the slots where Reuse); returns their writes.
template <bool Reuse>
[[gnu::target("avx2")]] inline unsigned shade_pairs_after_first(const ExactPass* passes, std::size_t npass,
                                                                const std::uint8_t* act, const Tap* ta,
                                                                const Tap* tb, const TexelGrid& g, __m128i& c,
                                                                __m128i* kept) {
  unsigned shaded = 0;  // pass 0's write was counted with its depth test
  for (std::size_t p = 1; p < npass; ++p) {
    if (!act[p]) continue;
    shade_two_pair_avx2<true>(passes[p], ta, tb, g, c, Reuse ? kept : nullptr);
    ++shaded;
  }
  return shaded;
}

}  // namespace lfm::raster::avx2

#endif  // LFM_RASTER_AVX2
