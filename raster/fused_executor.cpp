#include "raster/fused_executor.h"

#include "raster/bands.h"
#include "raster/exact_kernel_avx2.h"
#include "raster/exact_kernel_pixel.h"
#include "raster/interpolate.h"
#include "raster/plain_executor.h"
#include "raster/rasterize.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <type_traits>

namespace lfm::raster {

bool fused_applies(const DrawList& list, std::vector<std::vector<std::int32_t>>& entry_of) {
  if (list.passes.empty() || list.passes[0].depth != DepthMode::less_write) return false;
  std::vector<char> in_pass0(list.triangles.size(), 0);
  for (std::uint32_t t : list.passes[0].triangles) in_pass0[t] = 1;
  entry_of.assign(list.passes.size(), {});
  for (std::size_t p = 1; p < list.passes.size(); ++p) {
    const Pass& pass = list.passes[p];
    if (pass.depth != DepthMode::equal) return false;
    entry_of[p].assign(list.triangles.size(), -1);
    for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
      const std::uint32_t t = pass.triangles[k];
      if (!in_pass0[t] || entry_of[p][t] >= 0) return false;
      entry_of[p][t] = static_cast<std::int32_t>(k);
    }
  }
  return true;
}

bool plan_fused(const DrawList& list, const Profile& profile,
                const std::vector<const Texture*>& textures, FusedPlan& plan) {
  if (!fused_applies(list, plan.entry_of)) return false;
  plan.exact_kernel = exact_kernel_applies(profile);
  plan.wide_kernel = wide_kernel_applies(profile);
  if (plan.exact_kernel || plan.wide_kernel) {
    if (plan.exact_kernel) {
      plan.exact_passes = exact_passes(list, textures);
#if defined(LFM_RASTER_AVX2)
      // Only the AVX2 paths read the links (the SSE2 path makes every lookup).
      if (use_avx2()) {
        link_reused_lookups(list, plan.entry_of, plan.exact_passes);
        link_shared_addresses(list, plan.entry_of, plan.exact_passes);
      }
#endif
    }
    if (plan.wide_kernel) {
      plan.wide_passes = wide_passes(list, textures);
      plan.wide_isa = wide_kernel_isa();
      // Only the f16c path reads the links.
      if (plan.wide_isa == WideIsa::f16c) plan.wide_shares = link_shared_wide(list, plan.entry_of, plan.wide_passes);
    }
    const std::size_t np = list.passes.size();
    plan.entry_by_triangle.assign(list.triangles.size() * (np - 1), -1);
    for (std::size_t p = 1; p < np; ++p)
      for (std::size_t t = 0; t < list.triangles.size(); ++t)
        plan.entry_by_triangle[t * (np - 1) + p - 1] = plan.entry_of[p][t];
  }
  return true;
}

void run_fused_band_shared_kernels(Frame& frame, const std::vector<std::vector<std::int32_t>>& entry_of,
                                   int row0, int row1) {
  const DrawList& list = frame.list;
  const int width = frame.fb.width;
  const std::size_t n = static_cast<std::size_t>(row1 - row0 + 1) * width;
  // Per pixel of the band: the fragment that won pass 0.
  std::vector<Fragment> winner(n, Fragment{0, 0, ~0u, {{0, 0, 0}}});
  bool tie = false;
  const Pass& first = list.passes[0];
  for (std::size_t k = 0; k < first.triangles.size(); ++k) {
    const std::uint32_t tri = first.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      rasterize(frame.profile, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        std::uint32_t& stored = frame.fb.depth[static_cast<std::size_t>(py) * width + px];
        const std::uint32_t z = fragment_depth(frame.profile, prim, e, px, py);
        if (z == stored) tie = true;  // an EQUAL pass would accept this fragment too
        if (!depth_test(DepthMode::less_write, z, stored)) return;
        const Fragment f = make_fragment(frame, p, prim, px, py, e);
        winner[static_cast<std::size_t>(py - row0) * width + px] = f;
        shade(frame, first, k, f);
      });
    }
  }
  if (tie) {
    for (std::size_t p = 1; p < list.passes.size(); ++p) run_pass(frame, list.passes[p], row0, row1);
    return;
  }
  for (const Fragment& f : winner) {
    if (f.prim == ~0u) continue;
    const std::uint32_t tri = frame.setup.primitives[f.prim].triangle;
    for (std::size_t p = 1; p < list.passes.size(); ++p) {
      const std::int32_t k = entry_of[p][tri];
      if (k >= 0) shade(frame, list.passes[p], static_cast<std::size_t>(k), f);
    }
  }
}

namespace {

// Per pixel of a band: the primitive that won pass 0 (~0u for none), its pass-0 entry and its
// edge values there; and the kernels' per-pixel buffers. Kept per thread from band to band
// (no allocation per band). A fragment's corner weights (six divisions) are worked out from
// its edge values only once it has won its pixel (winner_weights), the same function of the
// same values, instead of for every fragment that passes pass 0's depth test.
struct Winner {
  std::uint32_t k;
  std::int64_t e[3];
};
struct BandScratch {
  ScratchVector<std::uint32_t> prim, covered;
  ScratchVector<Winner> winner;
  ScratchVector<CornerWeights> weights;  // per covered pixel (list_covered), in order
  ScratchVector<Tap> taps;
  ScratchVector<std::uint8_t> active;
  ScratchVector<std::size_t> entries;
  ScratchVector<std::uint32_t> groups;
};

// Rasterizes pass 0 over rows [row0, row1] with its depth test (exact_double interpolation
// implies edge_functions coverage, check_profile), keeps each pixel's winner in `s`, counts
// pass 0's writes, and calls shade_now(k, cw, i) for every fragment that passes when pass 0
// blends (`defer_first` false). Returns whether a fragment tied with the stored depth.
template <typename ShadeNow>
bool resolve_winners(Frame& frame, int row0, int row1, bool defer_first, BandScratch& s, ShadeNow&& shade_now) {
  const int width = frame.fb.width;
  const std::size_t count = static_cast<std::size_t>(row1 - row0 + 1) * width;
  s.prim.assign(count, ~0u);
  if (s.winner.size() < count) s.winner.resize(count);
  bool tie = false;
  const Pass& first = frame.list.passes[0];
  for (std::size_t k = 0; k < first.triangles.size(); ++k) {
    const std::uint32_t tri = first.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      rasterize_edges(frame.profile, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        const std::size_t i = static_cast<std::size_t>(py) * width + px;
        std::uint32_t& stored = frame.fb.depth[i];
        const std::uint32_t z = fragment_depth(frame.profile, prim, e, px, py);
        if (z == stored) tie = true;  // an EQUAL pass would accept this fragment too
        if (!depth_test(DepthMode::less_write, z, stored)) return;
        const std::size_t j = static_cast<std::size_t>(py - row0) * width + px;
        s.prim[j] = p;
        s.winner[j] = Winner{static_cast<std::uint32_t>(k), {e[0], e[1], e[2]}};
        std::uint8_t& nw = frame.fb.writes[i];
        if (nw < 255) ++nw;
        if (!defer_first) shade_now(k, corner_weights(prim, e), i);
      });
    }
  }
  return tie;
}

// The corner weights of band pixel j's winner (resolve_winners kept its edge values).
inline CornerWeights winner_weights(const Frame& frame, const BandScratch& s, std::size_t j) {
  return corner_weights(frame.setup.primitives[s.prim[j]], s.winner[j].e);
}

BandScratch& band_scratch() {
  thread_local BandScratch scratch;
  return scratch;
}

// The covered pixels of a band, in order (indices into the band), and their winners' corner
// weights: a loop of its own, where each pixel's six divisions are independent of the next
// pixel's and overlap with them, instead of adding their latency to each pixel's shading.
void list_covered(const Frame& frame, BandScratch& s, std::size_t count) {
  s.covered.clear();
  for (std::size_t j = 0; j < count; ++j)
    if (s.prim[j] != ~0u) s.covered.push_back(static_cast<std::uint32_t>(j));
  const std::size_t n = s.covered.size();
  s.weights.resize(n);
  std::size_t m = 0;
#if defined(LFM_RASTER_AVX2)
  // Four at a time where four covered pixels in a row have one winning primitive (the same
  // weights, corner_weights_four_avx2).
  static const bool avx2 = use_avx2();
  if (avx2)
    while (m + 4 <= n) {
      const std::uint32_t* c = &s.covered[m];
      const std::uint32_t prim = s.prim[c[0]];
      if (s.prim[c[1]] != prim || s.prim[c[2]] != prim || s.prim[c[3]] != prim) {
        s.weights[m] = winner_weights(frame, s, c[0]);
        ++m;
        continue;
      }
      const std::int64_t* e[4] = {s.winner[c[0]].e, s.winner[c[1]].e, s.winner[c[2]].e, s.winner[c[3]].e};
      corner_weights_four_avx2(frame.setup.primitives[prim], e, &s.weights[m]);
      m += 4;
    }
#endif
  for (; m < n; ++m) s.weights[m] = winner_weights(frame, s, s.covered[m]);
}

}  // namespace

void run_fused_band_exact_kernel(Frame& frame, const std::vector<ExactPass>& passes,
                                 const std::vector<std::int32_t>& entry_by_triangle, int row0, int row1) {
  const DrawList& list = frame.list;
  const int width = frame.fb.width;
  const TexelGrid g(frame.profile);
  const std::size_t npass = list.passes.size();
  const std::size_t count = static_cast<std::size_t>(row1 - row0 + 1) * width;
  BandScratch& scratch = band_scratch();
  ScratchVector<std::uint32_t>& winner_prim = scratch.prim;
  ScratchVector<Winner>& winner = scratch.winner;
  const bool defer_first = list.passes[0].blend == Blend::none;
  const bool tie = resolve_winners(frame, row0, row1, defer_first, scratch,
                                   [&](std::size_t k, const CornerWeights& cw, std::size_t i) {
                                     shade_exact(passes[0], k, cw, g, &frame.fb.color[i * 4]);
                                   });
  const std::size_t base = static_cast<std::size_t>(row0) * width;
  auto winner_weights = [&](std::size_t j) { return lfm::raster::winner_weights(frame, scratch, j); };
  if (tie) {
    if (defer_first)
      for (std::size_t j = 0; j < count; ++j)
        if (winner_prim[j] != ~0u)
          shade_exact(passes[0], winner[j].k, winner_weights(j), g, &frame.fb.color[(base + j) * 4]);
    for (std::size_t p = 1; p < npass; ++p) run_pass(frame, list.passes[p], row0, row1);
    return;
  }
  // Software pipelining over the covered pixels: the lookups of pixel m + 1 are addressed
  // (and their texels prefetched) before pixel m is filtered, combined and blended.
  list_covered(frame, scratch, count);
  const ScratchVector<std::uint32_t>& covered = scratch.covered;
  const ScratchVector<CornerWeights>& weights = scratch.weights;
  ScratchVector<Tap>& taps = scratch.taps;  // two pixels' lookups, two per pass
  ScratchVector<std::uint8_t>& active = scratch.active;
  taps.resize(4 * npass);
  active.resize(2 * npass);
#if defined(LFM_RASTER_AVX2)
  static const bool avx2 = use_avx2(), avx512 = use_avx512();
#endif
  ScratchVector<std::size_t>& entries = scratch.entries;
  entries.resize(npass);
  // Which passes draw the pixel's winner and at which entries depends only on its primitive
  // and pass-0 entry: worked out again only where those change from the previous pixel
  // (neighbouring pixels mostly share them), else the previous pixel's flags are copied.
  std::uint32_t last_prim = ~0u, last_k = 0;
  const std::uint8_t* last_act = nullptr;
  auto pass_flags = [&](std::uint32_t j, std::uint8_t* act) {
    if (winner_prim[j] == last_prim && winner[j].k == last_k) {
      std::memcpy(act, last_act, npass);
    } else {
      last_prim = winner_prim[j];
      last_k = winner[j].k;
      const std::uint32_t tri = frame.setup.primitives[winner_prim[j]].triangle;
      const std::int32_t* entry = entry_by_triangle.data() + tri * (npass - 1);
      act[0] = defer_first;
      entries[0] = winner[j].k;
      for (std::size_t p = 1; p < npass; ++p) {
        act[p] = entry[p - 1] >= 0;
        entries[p] = static_cast<std::size_t>(entry[p - 1]);
      }
    }
    last_act = act;
  };
  // SkipReused: the AVX2 paths, which leave a reused lookup's taps unwritten (its texels are
  // its source's); a constant, so that lists without reuse pay no test per pass. A shared
  // lookup's rows are its source's tap's moved to its texture (ExactPass::tap_index; the SSE2
  // path, which links none, reads every lookup's own tap there).
  auto prefetch_pixel = [&]<bool SkipReused>(std::bool_constant<SkipReused>, const Tap* t, const std::uint8_t* act) {
    for (std::size_t p = 0; p < npass; ++p) {
      if (!act[p] || (SkipReused && passes[p].reuses())) continue;
      prefetch_lookup(passes[p], 0, t);
      if (passes[p].modulate) prefetch_lookup(passes[p], 1, t);
    }
  };
  auto count_writes = [&](std::size_t i, unsigned shaded) {
    std::uint8_t& nw = frame.fb.writes[i];
    nw = static_cast<std::uint8_t>(std::min(255u, nw + shaded));
  };
#if defined(LFM_RASTER_AVX2)
  if (avx2) {
    // The AVX2 kernel shades two covered pixels at once where they have the same winner
    // (the same primitive and pass-0 entry, so the same passes and entries): a group is one
    // or two consecutive covered pixels, and the pipelining above runs over groups. Bit 31 of
    // a group marks a pair (a band has fewer than 2^31 pixels).
    ScratchVector<std::uint32_t>& group = scratch.groups;
    group.clear();
    constexpr std::uint32_t kPair = 1u << 31;
    for (std::size_t m = 0; m < covered.size();) {
      const bool pair = m + 1 < covered.size() && winner_prim[covered[m]] == winner_prim[covered[m + 1]] &&
                        winner[covered[m]].k == winner[covered[m + 1]].k;
      group.push_back(static_cast<std::uint32_t>(m) | (pair ? kPair : 0u));
      m += pair ? 2 : 1;
    }
    taps.resize(8 * npass);  // two groups' lookups: two pixels, two per pass
    const bool reuse = std::any_of(passes.begin(), passes.end(), [](const ExactPass& ep) { return ep.reuses(); });
    // Per group buffer: how address_two_avx2 says its pair may be shaded.
    TwoPixelShading how[2] = {TwoPixelShading::checked, TwoPixelShading::checked};
    auto address_group = [&](std::uint32_t gr, Tap* t, std::uint8_t* act, TwoPixelShading& shading) {
      const std::uint32_t m = gr & ~kPair, j = covered[m];
      pass_flags(j, act);
      // A lone pixel is shaded as a pair with itself (B = A: the same taps and colours in both
      // halves, stored twice to the same pixel): the pair path's shared addresses and kept
      // lookups cost less than the one-pixel path's.
      const std::uint32_t mb = gr & kPair ? m + 1 : m;
      shading = avx512 ? address_two_avx512(passes.data(), npass, act, entries.data(), weights[m], weights[mb], g,
                                            t, t + 2 * npass)
                       : address_two_avx2(passes.data(), npass, act, entries.data(), weights[m], weights[mb], g, t,
                                          t + 2 * npass);
      if (reuse) {
        prefetch_pixel(std::true_type{}, t, act);
        if (gr & kPair) prefetch_pixel(std::true_type{}, t + 2 * npass, act);
      } else {
        prefetch_pixel(std::false_type{}, t, act);
        if (gr & kPair) prefetch_pixel(std::false_type{}, t + 2 * npass, act);
      }
    };
    if (!group.empty()) address_group(group[0], taps.data(), active.data(), how[0]);
    for (std::size_t q = 0; q < group.size(); ++q) {
      const std::size_t cur = q & 1, nxt = cur ^ 1;
      if (q + 1 < group.size())
        address_group(group[q + 1], taps.data() + 4 * npass * nxt, active.data() + npass * nxt, how[nxt]);
      const Tap* t = taps.data() + 4 * npass * cur;
      const std::uint8_t* act = active.data() + npass * cur;
      const std::uint32_t m = group[q] & ~kPair;
      const std::size_t i = base + covered[m];
      const std::size_t ib = group[q] & kPair ? base + covered[m + 1] : i;
      std::uint8_t *da = &frame.fb.color[i * 4], *db = &frame.fb.color[ib * 4];
      const bool first_pair = how[cur] == TwoPixelShading::pairs;
      const unsigned shaded =
          how[cur] == TwoPixelShading::checked
              ? shade_two_avx2(passes.data(), npass, act, t, t + 2 * npass, g, da, db)
          : avx512 ? shade_two_pairs_avx512(passes.data(), npass, act, t, t + 2 * npass, g, first_pair, reuse, da, db)
                   : shade_two_pairs_avx2(passes.data(), npass, act, t, t + 2 * npass, g, first_pair, reuse, da, db);
      count_writes(i, shaded);
      if (ib != i) count_writes(ib, shaded);
    }
    return;
  }
#endif
  auto address_pixel = [&](std::size_t m, Tap* t, std::uint8_t* act) {
    pass_flags(covered[m], act);
    const PixelWeights pw(weights[m]);
    for (std::size_t p = 0; p < npass; ++p)
      if (act[p]) address_pass(passes[p], entries[p], pw, g, t + 2 * p);
    prefetch_pixel(std::false_type{}, t, act);
  };
  if (!covered.empty()) address_pixel(0, taps.data(), active.data());
  for (std::size_t m = 0; m < covered.size(); ++m) {
    const std::size_t cur = m & 1, nxt = cur ^ 1;
    if (m + 1 < covered.size())
      address_pixel(m + 1, taps.data() + 2 * npass * nxt, active.data() + npass * nxt);
    const Tap* t = taps.data() + 2 * npass * cur;
    const std::uint8_t* act = active.data() + npass * cur;
    const std::size_t i = base + covered[m];
    std::uint8_t* d = &frame.fb.color[i * 4];
    unsigned shaded = 0;
    PixelColor c = load_color(d);
    for (std::size_t p = 0; p < npass; ++p) {
      if (!act[p]) continue;
      shade_taps(passes[p], t + 2 * p, g, c);
      shaded += p > 0;  // pass 0's write was counted with its depth test
    }
    store_color(c, d);
    count_writes(i, shaded);
  }
}

void run_fused_band_wide_kernel(Frame& frame, const WideShading& shading,
                                const std::vector<std::int32_t>& entry_by_triangle, int row0, int row1) {
  const DrawList& list = frame.list;
  const int width = frame.fb.width;
  const std::size_t npass = list.passes.size();
  const std::size_t count = static_cast<std::size_t>(row1 - row0 + 1) * width;
  BandScratch& scratch = band_scratch();
  const bool defer_first = list.passes[0].blend == Blend::none;
  WideShading first = shading;  // pass 0 alone
  first.npass = 1;
  first.shares = false;
  const std::uint8_t first_active = 1;
  const bool tie = resolve_winners(frame, row0, row1, defer_first, scratch,
                                   [&](std::size_t k, const CornerWeights& cw, std::size_t i) {
                                     shade_pixel_wide(first, &first_active, &k, cw, &frame.color_float[i * 4]);
                                   });
  const std::size_t base = static_cast<std::size_t>(row0) * width;
  if (tie) {
    if (defer_first)
      for (std::size_t j = 0; j < count; ++j)
        if (scratch.prim[j] != ~0u) {
          const std::size_t k = scratch.winner[j].k;
          shade_pixel_wide(first, &first_active, &k, winner_weights(frame, scratch, j), &frame.color_float[(base + j) * 4]);
        }
    for (std::size_t p = 1; p < npass; ++p) run_pass(frame, list.passes[p], row0, row1);
    return;
  }
  list_covered(frame, scratch, count);
  ScratchVector<std::uint8_t>& act = scratch.active;
  ScratchVector<std::size_t>& entries = scratch.entries;
  act.resize(npass);
  entries.resize(npass);
  std::uint32_t last_prim = ~0u, last_k = 0;  // the flags are the previous pixel's where these are
  for (std::size_t m = 0; m < scratch.covered.size(); ++m) {
    const std::uint32_t j = scratch.covered[m];
    if (scratch.prim[j] != last_prim || scratch.winner[j].k != last_k) {
      last_prim = scratch.prim[j];
      last_k = scratch.winner[j].k;
      const std::uint32_t tri = frame.setup.primitives[scratch.prim[j]].triangle;
      const std::int32_t* entry = entry_by_triangle.data() + tri * (npass - 1);
      act[0] = defer_first;
      entries[0] = scratch.winner[j].k;
      for (std::size_t p = 1; p < npass; ++p) {
        act[p] = entry[p - 1] >= 0;
        entries[p] = static_cast<std::size_t>(entry[p - 1]);
      }
    }
    const std::size_t i = base + j;
    const unsigned shaded =
        shade_pixel_wide(shading, act.data(), entries.data(), scratch.weights[m], &frame.color_float[i * 4]);
    std::uint8_t& nw = frame.fb.writes[i];
    nw = static_cast<std::uint8_t>(std::min(255u, nw + shaded));
  }
}

void run_fused_band(Frame& frame, const FusedPlan& plan, int row0, int row1) {
  if (plan.exact_kernel) {
    run_fused_band_exact_kernel(frame, plan.exact_passes, plan.entry_by_triangle, row0, row1);
  } else if (plan.wide_kernel) {
    const WideShading shading{.passes = plan.wide_passes.data(),
                              .npass = plan.wide_passes.size(),
                              .profile = &frame.profile,
                              .isa = plan.wide_isa,
                              .shares = plan.wide_shares};
    run_fused_band_wide_kernel(frame, shading, plan.entry_by_triangle, row0, row1);
  } else
    run_fused_band_shared_kernels(frame, plan.entry_of, row0, row1);
}

std::string fused_kernel_name(const Profile& profile) {
  if (exact_kernel_applies(profile)) {
#if defined(LFM_RASTER_AVX2)
    return use_avx512() ? "exact avx512" : use_avx2() ? "exact avx2" : "exact sse2";
#elif defined(__SSE2__)
    return "exact sse2";
#else
    return "exact portable";
#endif
  }
  if (wide_kernel_applies(profile)) {
    switch (wide_kernel_isa()) {
      case WideIsa::f16c: return "wide f16c";
      case WideIsa::sse2: return "wide sse2";
      default: return "wide portable";
    }
  }
  return "shared";
}

}  // namespace lfm::raster
