#include "raster/exact_kernel_avx2.h"

#if defined(LFM_RASTER_AVX2)

#include "raster/exact_kernel_avx2_parts.h"
#include "raster/exact_kernel_pixel.h"

#include <immintrin.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace lfm::raster {

bool use_avx2() {
  const char* isa = std::getenv("LFM_RASTER_ISA");
  if (isa && std::strcmp(isa, "sse2") == 0) return false;
  return __builtin_cpu_supports("avx2");
}

bool use_avx512() {
  const char* isa = std::getenv("LFM_RASTER_ISA");
  if (isa && std::strcmp(isa, "avx2") == 0) return false;
  return use_avx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
}

using namespace avx2;

namespace {

// Whether the lookups of pass 0 that active passes after it share (ExactPass::share 0 or 1)
// can be loaded at both pixels (pair_loadable's test for each).
bool shared_first_loadable(const ExactPass* passes, std::size_t npass, const std::uint8_t* act, const Tap* ta,
                           const Tap* tb) {
  bool ok = true;
  for (std::size_t p = 1; p < npass; ++p)
    for (int u = 0; u < 2 && act[p] && passes[p].shares(); ++u) {
      const int v = passes[p].share[u];
      if (v < 0 || v > 1) continue;
      const TexView& tex = v ? passes[0].tex1 : passes[0].tex0;
      ok = ok && ta[v].p1 - tex.texels <= tex.last_load && tb[v].p1 - tex.texels <= tex.last_load;
    }
  return ok;
}

}  // namespace

[[gnu::target("avx2")]] TwoPixelShading two_pixel_shading(const ExactPass* passes, std::size_t npass,
                                                          const std::uint8_t* act, const TexelGrid& g, bool pairs[2],
                                                          bool shares_first, Tap* ta, Tap* tb) {
  if (shares_first && !pairs[0]) pairs[1] = pairs[1] && shared_first_loadable(passes, npass, act, ta, tb);
  if (!g.vector_filter || !pairs[1]) {
    write_shared_taps(passes, npass, act, ta, tb);  // the checked shading reads every pass's own
    return TwoPixelShading::checked;
  }
  return pairs[0] ? TwoPixelShading::pairs : TwoPixelShading::pairs_after_first;
}

[[gnu::target("avx2")]] void corner_weights_four_avx2(const Primitive& prim, const std::int64_t* const e[4],
                                                      CornerWeights out[4]) {
  const __m256d area = _mm256_set1_pd(static_cast<double>(prim.area2));
  __m256d q[3];
  for (int i = 0; i < 3; ++i) {
    const __m256d ei = _mm256_setr_pd(static_cast<double>(e[0][i]), static_cast<double>(e[1][i]),
                                      static_cast<double>(e[2][i]), static_cast<double>(e[3][i]));
    q[i] = _mm256_mul_pd(_mm256_div_pd(ei, area), _mm256_set1_pd(static_cast<double>(prim.oow[i])));
  }
  const __m256d sum = _mm256_add_pd(_mm256_add_pd(q[0], q[1]), q[2]);
  __m256d l[3] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};  // 0 + ..., as there
  for (int i = 0; i < 3; ++i) {
    const __m256d li = _mm256_div_pd(q[i], sum);
    for (int k = 0; k < 3; ++k) l[k] = _mm256_add_pd(l[k], _mm256_mul_pd(li, _mm256_set1_pd(prim.corner_weight[i][k])));
  }
  alignas(32) double v[3][4];
  for (int k = 0; k < 3; ++k) _mm256_store_pd(v[k], l[k]);
  for (int j = 0; j < 4; ++j)
    for (int k = 0; k < 3; ++k) out[j].l[k] = v[k][j];
}

[[gnu::target("avx2")]] TwoPixelShading address_two_avx2(const ExactPass* passes, std::size_t npass,
                                                         const std::uint8_t* act, const std::size_t* entry,
                                                         const CornerWeights& a, const CornerWeights& b,
                                                         const TexelGrid& g, Tap* ta, Tap* tb) {
  const __m256d la[3] = {_mm256_set1_pd(a.l[0]), _mm256_set1_pd(a.l[1]), _mm256_set1_pd(a.l[2])};
  const __m256d lb[3] = {_mm256_set1_pd(b.l[0]), _mm256_set1_pd(b.l[1]), _mm256_set1_pd(b.l[2])};
  // A's weights in lanes 0 and 1, B's in 2 and 3: one lookup at both pixels (shared passes).
  const __m256d lab[3] = {_mm256_blend_pd(la[0], lb[0], 0b1100), _mm256_blend_pd(la[1], lb[1], 0b1100),
                          _mm256_blend_pd(la[2], lb[2], 0b1100)};
  bool pairs[2] = {true, true};  // pass 0, the passes after it: all shade_two_pair_avx2's
  bool shares_first = false;     // a pass after pass 0 shares an address of pass 0
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    const ExactPass& ep = passes[p];
    bool& ok = pairs[p > 0];
    // One test for the common case: a bilinear pair that makes its own lookups.
    if (ep.addressing == PassAddressing::pair) {
      ok &= address_two_pass_avx2(ep, entry[p], la, lb, g, ta + 2 * p, tb + 2 * p);
    } else if (ep.addressing == PassAddressing::shared) {
      // Only the lookups that make their own address; a shared one is read from its source's
      // tap (ExactPass::tap_index), whose offsets and texture size are its own, so its verdict
      // is its source's: a pass after pass 0 here, or pass 0 (below).
      if (ep.share[0] < 0) ok &= address_lookup_two_avx2<0>(ep, entry[p], lab, g, ta[2 * p], tb[2 * p]);
      if (ep.share[1] < 0) ok &= address_lookup_two_avx2<1>(ep, entry[p], lab, g, ta[2 * p + 1], tb[2 * p + 1]);
      shares_first |= (ep.share[0] >= 0 && ep.share[0] < 2) || (ep.share[1] >= 0 && ep.share[1] < 2);
    } else if (ep.addressing == PassAddressing::reused) {
      // Not addressed: its lookups are its sources' (passes after pass 0, whose verdict is in
      // pairs[1]); shade_two_pairs_avx2 reads their filtered texels, shade_two_avx2 their taps.
    } else if (ep.modulate) {
      ok = false;
      address_pair_avx2(ep, entry[p], la, g, ta + 2 * p);
      address_pair_avx2(ep, entry[p], lb, g, tb + 2 * p);
    } else {
      ok = false;
      address_pass(ep, entry[p], PixelWeights(a), g, ta + 2 * p);
      address_pass(ep, entry[p], PixelWeights(b), g, tb + 2 * p);
    }
  }
  return two_pixel_shading(passes, npass, act, g, pairs, shares_first, ta, tb);
}

[[gnu::target("avx2")]] void write_shared_taps(const ExactPass* passes, std::size_t npass, const std::uint8_t* act,
                                               Tap* ta, Tap* tb) {
  for (std::size_t p = 1; p < npass; ++p) {
    if (!act[p] || !passes[p].shares()) continue;
    const ExactPass& ep = passes[p];
    for (int u = 0; u < 2; ++u) {
      if (ep.share[u] < 0) continue;
      const auto from = static_cast<std::size_t>(ep.share[u]);
      move_tap(ta[from], ep.share_shift[u], ta[2 * p + u]);
      move_tap(tb[from], ep.share_shift[u], tb[2 * p + u]);
    }
  }
}

[[gnu::target("avx2")]] unsigned shade_two_avx2(const ExactPass* passes, std::size_t npass, const std::uint8_t* act,
                                               const Tap* ta, const Tap* tb, const TexelGrid& g, std::uint8_t* da,
                                               std::uint8_t* db) {
  __m128i c = _mm_unpacklo_epi64(load_color(da), load_color(db));
  unsigned shaded = 0;
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    const ExactPass& ep = passes[p];
    if (ep.reuses()) {  // address_two_avx2 left its taps to its sources': gather them
      Tap sa[2], sb[2];
      for (int u = 0; u < 2; ++u) {
        sa[u] = ta[2 * ep.from_pass[u] + ep.from_lookup[u]];
        sb[u] = tb[2 * ep.from_pass[u] + ep.from_lookup[u]];
      }
      shade_two_pass_avx2(ep, sa, sb, g, c);
    } else {
      shade_two_pass_avx2(ep, ta + 2 * p, tb + 2 * p, g, c);
    }
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  store_color(c, da);
  store_color(_mm_srli_si128(c, 8), db);
  return shaded;
}

[[gnu::target("avx2")]] unsigned shade_two_pairs_avx2(const ExactPass* passes, std::size_t npass,
                                                     const std::uint8_t* act, const Tap* ta, const Tap* tb,
                                                     const TexelGrid& g, bool first_pair, bool reuse,
                                                     std::uint8_t* da, std::uint8_t* db) {
  __m128i c = _mm_unpacklo_epi64(load_color(da), load_color(db));
  if (npass > 0 && act[0]) {
    if (first_pair) shade_two_pair_avx2<false>(passes[0], ta, tb, g, c);
    else shade_two_pass_avx2(passes[0], ta, tb, g, c);
  }
  // Every pass after pass 0 is shaded here, so each reused lookup's source (a pass after pass
  // 0, drawn wherever the reusing pass is) has kept its filtered texels before they are read.
  // Two loops: without reuse, the slots' checks compile away.
  __m128i kept[kMaxKeptLookups];
  const unsigned shaded = reuse ? shade_pairs_after_first<true>(passes, npass, act, ta, tb, g, c, kept)
                                : shade_pairs_after_first<false>(passes, npass, act, ta, tb, g, c, nullptr);
  store_color(c, da);
  store_color(_mm_srli_si128(c, 8), db);
  return shaded;
}

}  // namespace lfm::raster

#endif  // LFM_RASTER_AVX2
