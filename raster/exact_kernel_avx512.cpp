#include "raster/exact_kernel_avx2.h"

#if defined(LFM_RASTER_AVX2)

#include "raster/exact_kernel_avx2_parts.h"
#include "raster/exact_kernel_pixel.h"

// GCC 12's AVX-512 intrinsics start some results from _mm512_undefined_pd(), a variable
// initialized from itself, which -Wuninitialized reports where they are inlined (GCC bug
// 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace lfm::raster {

using namespace avx2;

namespace {

// A bilinear lookup that makes its own address at pixels A and B: lookup u of pass `ep` at
// entry k, into taps `ta` and `tb`.
struct OwnLookup {
  const ExactPass* ep;
  std::size_t k;
  int u;
  Tap* ta;
  Tap* tb;
  const TexCoord* corners() const { return (u ? ep->tc1 : ep->tc0) + 3 * k; }
  // address_lookup_two_avx2 (`lab`: its corner weights); returns its test.
  [[gnu::target("avx2")]] bool address(const __m256d lab[3], const TexelGrid& g) const {
    return u ? address_lookup_two_avx2<1>(*ep, k, lab, g, *ta, *tb) : address_lookup_two_avx2<0>(*ep, k, lab, g, *ta, *tb);
  }
};

// The 256-bit halves x (low) and y (high) of one 512-bit register.
[[gnu::target("avx2,avx512f")]] inline __m512d halves_pd(__m256d x, __m256d y) {
  return _mm512_insertf64x4(_mm512_castpd256_pd512(x), y, 1);
}

// (vx[0], vx[1]) twice in doubles 0..3, (vy[0], vy[1]) twice in 4..7 (lambdas would not inherit
// the target).
[[gnu::target("avx2,avx512f")]] inline __m512d pair_of(const double* vx, const double* vy) {
  return halves_pd(_mm256_broadcast_pd(reinterpret_cast<const __m128d*>(vx)),
                   _mm256_broadcast_pd(reinterpret_cast<const __m128d*>(vy)));
}

// (v[0], v[1], v[0], v[1]).
[[gnu::target("avx2")]] inline __m128i strides(const std::int32_t* v) {
  return _mm_castpd_si128(_mm_loaddup_pd(reinterpret_cast<const double*>(v)));
}

// address_lookup_two_avx2 for two lookups x and y at once: x's (s, t) at A and B in doubles
// 0..3, y's in 4..7, every double operation lane by lane (floor is vrndscalepd, exact), so each
// lane's doubles are address_lookup_two_avx2's; the integer steps of both in one 256-bit
// register (x in the low 128-bit lane, y in the high one) as address_two_pass_avx2's of its
// two lookups. `l`: A's corner weights in doubles 0, 1, 4 and 5, B's in the others (`lab`: the
// same in four doubles). Sets ok_x and ok_y to pair_loadable's test of x and of y at both
// pixels.
[[gnu::target("avx2,avx512f"), gnu::always_inline]] inline void address_lookups_avx512(const OwnLookup& x, const OwnLookup& y,
                                                                   const __m512d l[3], const __m256d lab[3],
                                                                   const TexelGrid& g, bool& ok_x, bool& ok_y) {
  const TexCoord *tx = x.corners(), *ty = y.corners();
  __m512d c[3];
  for (int i = 0; i < 3; ++i) {  // (s, t) of corner i twice for each lookup, as doubles
    const __m128 cx = _mm_castpd_ps(_mm_loaddup_pd(reinterpret_cast<const double*>(tx + i)));
    const __m128 cy = _mm_castpd_ps(_mm_loaddup_pd(reinterpret_cast<const double*>(ty + i)));
    c[i] = _mm512_cvtps_pd(_mm256_insertf128_ps(_mm256_castps128_ps256(cx), cy, 1));
  }
  const __m512d size = pair_of(x.ep->size4 + 2 * x.u, y.ep->size4 + 2 * y.u);
  const __m512d st = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(l[0], c[0]), _mm512_mul_pd(l[1], c[1])),
                                   _mm512_mul_pd(l[2], c[2]));
  const __m512d lim = _mm512_set1_pd(kTexcoordClamp);
  const __m512d cl = _mm512_min_pd(lim, _mm512_max_pd(_mm512_sub_pd(_mm512_setzero_pd(), lim), st));
  const __m512d u = _mm512_sub_pd(_mm512_mul_pd(cl, size), _mm512_set1_pd(0.5));
  const __m512d yv = _mm512_add_pd(_mm512_mul_pd(u, _mm512_set1_pd(g.scale)), _mm512_set1_pd(0.5));
  if (_mm512_cmp_pd_mask(yv, yv, _CMP_UNORD_Q)) {  // NaN: each lookup on its own (the scalar path)
    ok_x = x.address(lab, g);
    ok_y = y.address(lab, g);
    return;
  }
  const __m512d U = _mm512_roundscale_pd(yv, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  const __m512d I = _mm512_roundscale_pd(_mm512_mul_pd(U, _mm512_set1_pd(g.inv_scale)),
                                         _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  const __m512d frac = _mm512_sub_pd(U, _mm512_mul_pd(I, _mm512_set1_pd(g.scale)));
  const __m256i w = _mm512_cvttpd_epi32(_mm512_mul_pd(frac, _mm512_set1_pd(g.inv_weight_step)));
  const __m512d zero = _mm512_setzero_pd(), hi = pair_of(x.ep->max4 + 2 * x.u, y.ep->max4 + 2 * y.u);
  const __m256i i0 = _mm512_cvttpd_epi32(_mm512_min_pd(hi, _mm512_max_pd(zero, I)));
  const __m256i i1 = _mm512_cvttpd_epi32(_mm512_min_pd(hi, _mm512_max_pd(zero, _mm512_add_pd(I, _mm512_set1_pd(1.0)))));
  // (texel bytes, row bytes) twice per lookup; offsets below 2^30, the largest texture's size.
  const __m256i stride = _mm256_inserti128_si256(_mm256_castsi128_si256(strides(x.ep->stride4 + 2 * x.u)),
                                                 strides(y.ep->stride4 + 2 * y.u), 1);
  const __m256i o0 = _mm256_mullo_epi32(i0, stride);
  const __m256i o1 = _mm256_mullo_epi32(i1, stride);
  const __m256i off = _mm256_hadd_epi32(o0, _mm256_blend_epi32(o0, o1, 0b10101010));  // p0 A, p0 B, p1 A, p1 B
  const __m512i base = _mm512_inserti64x4(
      _mm512_castsi256_si512(_mm256_set1_epi64x(reinterpret_cast<long long>((x.u ? x.ep->tex1 : x.ep->tex0).texels))),
      _mm256_set1_epi64x(reinterpret_cast<long long>((y.u ? y.ep->tex1 : y.ep->tex0).texels)), 1);
  const __m512i ptr = _mm512_permutexvar_epi64(_mm512_setr_epi64(0, 2, 1, 3, 4, 6, 5, 7),
                                               _mm512_add_epi64(base, _mm512_cvtepi32_epi64(off)));  // p0, p1 of A, of B
  const __m256i d = _mm256_sub_epi32(o1, o0);
  const __m256i da = _mm256_blend_epi32(_mm256_shuffle_epi32(w, _MM_SHUFFLE(3, 1, 0, 0)), d, 0b00010001);
  const __m256i db = _mm256_blend_epi32(_mm256_shuffle_epi32(w, _MM_SHUFFLE(3, 3, 2, 0)),
                                        _mm256_shuffle_epi32(d, _MM_SHUFFLE(3, 3, 3, 2)), 0b00010001);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&x.ta->p0), _mm512_castsi512_si128(ptr));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&x.tb->p0), _mm512_extracti32x4_epi32(ptr, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&y.ta->p0), _mm512_extracti32x4_epi32(ptr, 2));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&y.tb->p0), _mm512_extracti32x4_epi32(ptr, 3));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&x.ta->di), _mm256_castsi256_si128(da));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&x.tb->di), _mm256_castsi256_si128(db));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&y.ta->di), _mm256_extracti128_si256(da, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(&y.tb->di), _mm256_extracti128_si256(db, 1));
  // Every texel-row offset within its texture's last_load: pair_loadable's test of each.
  const __m256i last = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_set1_epi32(x.ep->last8[x.u])),
                                               _mm_set1_epi32(y.ep->last8[y.u]), 1);
  const int over = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(off, last)));
  ok_x = (over & 0x0f) == 0;
  ok_y = (over & 0xf0) == 0;
}

// The lookups own[0..n) two at a time (the last one alone where n is odd), each verdict into
// pairs[later[i]]; returns 0, the lookups left.
[[gnu::target("avx2,avx512f"), gnu::always_inline]] inline std::size_t address_own_lookups(
    const OwnLookup* own, const std::uint8_t* later, std::size_t n, const __m512d l[3], const __m256d lab[3],
    const TexelGrid& g, bool pairs[2]) {
  std::size_t i = 0;
  for (; i + 2 <= n; i += 2) {
    bool okx, oky;
    address_lookups_avx512(own[i], own[i + 1], l, lab, g, okx, oky);
    pairs[later[i]] &= okx;
    pairs[later[i + 1]] &= oky;
  }
  if (i < n) pairs[later[i]] &= own[i].address(lab, g);
  return 0;
}

}  // namespace

[[gnu::target("avx2,avx512f")]] TwoPixelShading address_two_avx512(const ExactPass* passes, std::size_t npass,
                                                                   const std::uint8_t* act, const std::size_t* entry,
                                                                   const CornerWeights& a, const CornerWeights& b,
                                                                   const TexelGrid& g, Tap* ta, Tap* tb) {
  const __m256d la[3] = {_mm256_set1_pd(a.l[0]), _mm256_set1_pd(a.l[1]), _mm256_set1_pd(a.l[2])};
  const __m256d lb[3] = {_mm256_set1_pd(b.l[0]), _mm256_set1_pd(b.l[1]), _mm256_set1_pd(b.l[2])};
  const __m256d lab[3] = {_mm256_blend_pd(la[0], lb[0], 0b1100), _mm256_blend_pd(la[1], lb[1], 0b1100),
                          _mm256_blend_pd(la[2], lb[2], 0b1100)};
  const __m512d l[3] = {halves_pd(lab[0], lab[0]), halves_pd(lab[1], lab[1]), halves_pd(lab[2], lab[2])};
  bool pairs[2] = {true, true};  // as address_two_avx2's
  bool shares_first = false;
  // The lookups that make their own address, in pass order, addressed two at a time.
  OwnLookup own[2 * 64];
  std::uint8_t later[2 * 64];  // the lookup's pass is after pass 0
  std::size_t n = 0;
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    const ExactPass& ep = passes[p];
    if (ep.addressing == PassAddressing::pair || ep.addressing == PassAddressing::shared) {
      if (n + 2 > sizeof later) n = address_own_lookups(own, later, n, l, lab, g, pairs);
      for (int u = 0; u < 2; ++u) {
        if (ep.share[u] >= 0) {
          shares_first |= ep.share[u] < 2;
          continue;
        }
        own[n] = OwnLookup{&ep, entry[p], u, ta + 2 * p + u, tb + 2 * p + u};
        later[n++] = p > 0;
      }
    } else if (ep.addressing == PassAddressing::reused) {
      // Not addressed (address_two_avx2).
    } else if (ep.modulate) {
      pairs[p > 0] = false;
      address_pair_avx2(ep, entry[p], la, g, ta + 2 * p);
      address_pair_avx2(ep, entry[p], lb, g, tb + 2 * p);
    } else {
      pairs[p > 0] = false;
      address_pass(ep, entry[p], PixelWeights(a), g, ta + 2 * p);
      address_pass(ep, entry[p], PixelWeights(b), g, tb + 2 * p);
    }
  }
  address_own_lookups(own, later, n, l, lab, g, pairs);
  return two_pixel_shading(passes, npass, act, g, pairs, shares_first, ta, tb);
}

namespace {

// ---- Both lookups of a pass at both pixels filtered in one register.

// The 8 bytes at `row` moved by `shift` (moved_row) in the low half of a 128-bit register.
[[gnu::target("avx2")]] inline __m128i row8(const std::uint8_t* row, std::ptrdiff_t shift) {
  return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(moved_row(row, shift)));
}

// filter_sums_avx2 of A's lookups (a0, a1) and B's (b0, b1) at once, in 128-bit lanes a0, a1,
// b0, b1: lookup 0's rows moved by s0 bytes, lookup 1's by s1 (ExactPass::share_shift; 0 for
// its own tap). Every lane's bytes, products and sums are filter_sums_avx2's (AVX-512's byte
// unpacks, pmaddwd and shifts work per 128-bit lane as AVX2's do).
[[gnu::target("avx2,avx512f,avx512bw")]] inline __m512i filter_sums_avx512(const Tap& a0, const Tap& a1,
                                                                          const Tap& b0, const Tap& b1,
                                                                          std::ptrdiff_t s0, std::ptrdiff_t s1,
                                                                          const TexelGrid& g) {
  static_assert(offsetof(Tap, wu) == offsetof(Tap, di) + 4 && offsetof(Tap, wv) == offsetof(Tap, di) + 8 &&
                sizeof(Tap) >= offsetof(Tap, di) + 16);
  auto dw = [](const Tap& t) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(&t.di)); };
  // (di, wu, wv, -) of each tap, a lane each.
  __m512i w = _mm512_castsi128_si512(dw(a0));
  w = _mm512_inserti32x4(w, dw(a1), 1);
  w = _mm512_inserti32x4(w, dw(b0), 2);
  w = _mm512_inserti32x4(w, dw(b1), 3);
  const __m512i shift = _mm512_srli_epi64(_mm512_slli_epi64(w, 32), 29);  // 8 di in each lane's low 64 bits
  const __m512i wu = _mm512_shuffle_epi32(w, _MM_PERM_BBBB), wv = _mm512_shuffle_epi32(w, _MM_PERM_CCCC);
  const __m512i one = _mm512_set1_epi32(1 << g.n);
  const __m512i wh = _mm512_or_si512(_mm512_slli_epi32(wu, 16), _mm512_sub_epi32(one, wu));
  __m512i r[2];
  for (int j = 0; j < 2; ++j) {  // rows j0 (p0) and j1 (p1) of the four lookups
    const std::uint8_t* Tap::*row = j ? &Tap::p1 : &Tap::p0;
    __m512i v = _mm512_castsi128_si512(row8(a0.*row, s0));
    v = _mm512_inserti32x4(v, row8(a1.*row, s1), 1);
    v = _mm512_inserti32x4(v, row8(b0.*row, s0), 2);
    v = _mm512_inserti32x4(v, row8(b1.*row, s1), 3);
    const __m512i pairs = _mm512_unpacklo_epi8(_mm512_unpacklo_epi8(v, _mm512_srlv_epi64(v, shift)), _mm512_setzero_si512());
    r[j] = _mm512_madd_epi16(pairs, wh);
  }
  const __m512i sum = _mm512_add_epi32(_mm512_mullo_epi32(r[0], _mm512_sub_epi32(one, wv)), _mm512_mullo_epi32(r[1], wv));
  return _mm512_srl_epi32(_mm512_add_epi32(sum, _mm512_set1_epi32(1 << (2 * g.n - 1))), _mm_cvtsi32_si128(2 * g.n));
}

// shade_two_pair_avx2 with the four lookups filtered by filter_sums_avx512: its sums are in
// [0, 255], so vpmovdw's truncation gives packssdw's 16-bit values.
template <bool Linked>
[[gnu::target("avx2,avx512f,avx512bw")]] inline void shade_two_pair_avx512(const ExactPass& ep, const Tap* ta,
                                                                          const Tap* tb, const TexelGrid& g,
                                                                          __m128i& c, __m128i* kept = nullptr) {
  if (kept && ep.reuses()) {
    combine_two(ep, kept[ep.from_slot[0]], kept[ep.from_slot[1]], c);
    return;
  }
  const int i0 = Linked ? ep.tap_index[0] : 0, i1 = Linked ? ep.tap_index[1] : 1;
  const std::ptrdiff_t s0 = Linked ? ep.share_shift[0] : 0, s1 = Linked ? ep.share_shift[1] : 0;
  const __m512i q = filter_sums_avx512(ta[i0], ta[i1], tb[i0], tb[i1], s0, s1, g);
  // 16-bit (a0, a1, b0, b1) to (a0, b0 | a1, b1): each lookup's two pixels in one register.
  const __m256i v = _mm256_permute4x64_epi64(_mm512_cvtepi32_epi16(q), _MM_SHUFFLE(3, 1, 2, 0));
  combine_filtered_two(ep, _mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1), c, kept);
}

// shade_pairs_after_first (exact_kernel_avx2_parts.h) through shade_two_pair_avx512.
template <bool Reuse>
[[gnu::target("avx2,avx512f,avx512bw")]] inline unsigned shade_pairs_after_first_avx512(
    const ExactPass* passes, std::size_t npass, const std::uint8_t* act, const Tap* ta, const Tap* tb,
    const TexelGrid& g, __m128i& c, __m128i* kept) {
  unsigned shaded = 0;  // pass 0's write was counted with its depth test
  for (std::size_t p = 1; p < npass; ++p) {
    if (!act[p]) continue;
    shade_two_pair_avx512<true>(passes[p], ta, tb, g, c, Reuse ? kept : nullptr);
    ++shaded;
  }
  return shaded;
}

}  // namespace

[[gnu::target("avx2,avx512f,avx512bw")]] unsigned shade_two_pairs_avx512(const ExactPass* passes, std::size_t npass,
                                                                        const std::uint8_t* act, const Tap* ta,
                                                                        const Tap* tb, const TexelGrid& g,
                                                                        bool first_pair, bool reuse,
                                                                        std::uint8_t* da, std::uint8_t* db) {
  __m128i c = _mm_unpacklo_epi64(load_color(da), load_color(db));
  if (npass > 0 && act[0]) {
    if (first_pair) shade_two_pair_avx512<false>(passes[0], ta, tb, g, c);
    else shade_two_pass_avx2(passes[0], ta, tb, g, c);
  }
  __m128i kept[kMaxKeptLookups];  // as shade_two_pairs_avx2's
  const unsigned shaded = reuse ? shade_pairs_after_first_avx512<true>(passes, npass, act, ta, tb, g, c, kept)
                                : shade_pairs_after_first_avx512<false>(passes, npass, act, ta, tb, g, c, nullptr);
  store_color(c, da);
  store_color(_mm_srli_si128(c, 8), db);
  return shaded;
}

}  // namespace lfm::raster

#endif  // LFM_RASTER_AVX2
