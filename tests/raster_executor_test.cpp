// The plain and fused executors agree byte for byte on every glcheck scene (uncompressed and
// bc1), under every profile and thread count; invalid draw lists are refused with a message, degenerate
// geometry is dropped, never a crash; the AVX2 kernels equal the SSE2 kernels on random lookups.
#include "raster/exact_kernel_avx2.h"
#include "raster/exact_kernel_pixel.h"
#include "raster/execute.h"
#include "raster/fused_executor.h"
#include "raster/profile.h"
#include "ref/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

using namespace lfm::raster;

namespace {

// The glcheck suite's seed and size (ref/gl/README.md).
constexpr std::uint64_t kSeed = 1;
constexpr int kScenes = 300;

bool same(const Framebuffer& a, const Framebuffer& b) {
  return a.width == b.width && a.height == b.height && a.color == b.color && a.depth == b.depth &&
         a.writes == b.writes;
}

DrawList one_triangle() {
  DrawList list;
  list.width = list.height = 16;
  list.viewport = {0, 0, 16, 16};
  list.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 1, 0, 1}};
  list.triangles = {{0, 1, 2}};
  Texture t;
  t.width = t.height = 1;
  t.texels = {200, 100, 50};
  list.textures.push_back(t);
  Pass p;
  p.triangles = {0};
  p.texture0 = 0;
  p.texcoord0.resize(3);
  list.passes.push_back(p);
  return list;
}

int covered(const Framebuffer& fb) {
  int n = 0;
  for (auto w : fb.writes) n += w > 0;
  return n;
}

}  // namespace

TEST_CASE("fused == plain on every glcheck scene, every profile, 1 and 2 threads") {
  for (const Profile* profile : all_profiles()) {
    int mismatches = 0, threads_mismatches = 0, fused_used = 0;
    for (int i = 0; i < kScenes; ++i) {
      const DrawList list = lfm::gl::random_scene(kSeed, i);
      const Framebuffer plain = execute(list, *profile, {Executor::plain, 1});
      const Framebuffer fused1 = execute(list, *profile, {Executor::fused, 1});
      const Framebuffer fused2 = execute(list, *profile, {Executor::fused, 2});
      const Framebuffer plain2 = execute(list, *profile, {Executor::plain, 2});
      mismatches += !same(plain, fused1);
      threads_mismatches += !same(fused1, fused2) + !same(plain, plain2);
      fused_used += !list.passes.empty() && list.passes[0].depth == DepthMode::less_write;
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
    CHECK_MESSAGE(threads_mismatches == 0, profile->name);
    CHECK(fused_used > kScenes / 2);  // the suite exercises the shortcut, not only the fallback
  }
}

TEST_CASE("fused == plain on the bc1 glcheck scenes, every profile, 1 and 2 threads") {
  // make_random_bc1_scene: the same scenes with bc1 textures, decoded by each profile's rule.
  constexpr int kBc1Scenes = 100;
  for (const Profile* profile : all_profiles()) {
    int mismatches = 0, threads_mismatches = 0;
    for (int i = 0; i < kBc1Scenes; ++i) {
      const DrawList list = lfm::gl::make_random_bc1_scene(kSeed, i).list;
      const Framebuffer plain = execute(list, *profile, {Executor::plain, 1});
      const Framebuffer fused1 = execute(list, *profile, {Executor::fused, 1});
      const Framebuffer fused2 = execute(list, *profile, {Executor::fused, 2});
      mismatches += !same(plain, fused1);
      threads_mismatches += !same(fused1, fused2);
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
    CHECK_MESSAGE(threads_mismatches == 0, profile->name);
  }
}

TEST_CASE("execution is deterministic: the same list twice gives the same bytes") {
  const DrawList list = lfm::gl::random_scene(kSeed, 7);
  CHECK(same(execute(list, profile_exact()), execute(list, profile_exact())));
}

TEST_CASE("invalid draw lists are refused with a message naming the element") {
  auto refused = [](const DrawList& list, const std::string& fragment) {
    try {
      execute(list, profile_exact());
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      CHECK_MESSAGE(what.find(fragment) != std::string::npos, what);
      return true;
    }
    return false;
  };
  DrawList l = one_triangle();
  l.triangles[0][2] = 7;
  CHECK(refused(l, "triangle 0 corner 2"));
  l = one_triangle();
  l.passes[0].triangles = {3};
  CHECK(refused(l, "pass 0"));
  l = one_triangle();
  l.textures[0].width = 0;
  CHECK(refused(l, "texture 0"));
  l = one_triangle();
  l.textures[0].texels.clear();
  CHECK(refused(l, "texture 0"));
  l = one_triangle();
  l.passes[0].texture0 = 5;
  CHECK(refused(l, "texture0 index 5"));
  l = one_triangle();
  l.passes[0].texcoord0.resize(2);
  CHECK(refused(l, "texcoord0"));
  l = one_triangle();
  l.passes[0].texcoord0[1].s = std::numeric_limits<float>::quiet_NaN();
  CHECK(refused(l, "not finite"));
  l = one_triangle();
  l.passes[0].rgb_scale = 3;
  CHECK(refused(l, "rgb_scale"));
  l = one_triangle();
  l.width = 100000;
  CHECK(refused(l, "framebuffer size"));
  l = one_triangle();
  l.viewport.width = 0;
  CHECK(refused(l, "viewport"));
  l = one_triangle();
  l.viewport.x = -2000000000;
  CHECK(refused(l, "viewport"));
}

TEST_CASE("degenerate geometry is dropped, never a crash, in every profile") {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const Profile* profile : all_profiles()) {
    for (ClipPosition bad : {ClipPosition{nan, 0, 0, 1}, ClipPosition{inf, 0, 0, 1},
                             ClipPosition{0, 0, 0, 0}, ClipPosition{0, 0, 0, -1},
                             ClipPosition{1e30f, 1e30f, 0, 1e-30f}, ClipPosition{0, 0, nan, 1}}) {
      DrawList l = one_triangle();
      l.positions[2] = bad;
      const Framebuffer fb = execute(l, *profile);
      for (auto c : fb.color) REQUIRE(c <= 255);
      CHECK(covered(fb) <= 16 * 16);
    }
    DrawList zero = one_triangle();
    zero.positions[2] = zero.positions[0];  // zero area
    CHECK(covered(execute(zero, *profile)) == 0);
    DrawList line = one_triangle();
    line.positions[2] = {0, -1, 0, 1};  // collinear
    CHECK(covered(execute(line, *profile)) == 0);
    DrawList ok = one_triangle();
    CHECK(covered(execute(ok, *profile)) > 50);
  }
}

#if defined(LFM_RASTER_AVX2)
// Random textures for the AVX2 kernels' comparisons: widths 1..17 by heights 1..8 (down to
// 1x1, where every lookup clamps), RGB8 and RGBA8, random texels from `rng`.
namespace {
std::vector<Texture> random_texture_pool(std::mt19937_64& rng) {
  std::vector<Texture> pool;
  for (int w : {1, 2, 3, 8, 17})
    for (int h : {1, 2, 5, 8})
      for (TextureFormat f : {TextureFormat::rgb8, TextureFormat::rgba8}) {
        Texture t;
        t.width = w;
        t.height = h;
        t.format = f;
        t.texels.resize(t.texel_bytes());
        for (auto& b : t.texels) b = static_cast<std::uint8_t>(rng() >> 56);
        pool.push_back(t);
      }
  return pool;
}
}  // namespace

TEST_CASE("the exact kernel's ISA, as fused_kernel_name reports it, follows the CPU and LFM_RASTER_ISA") {
  // The rule stated from the CPU's features and the environment (ctest runs this under
  // LFM_RASTER_ISA unset, sse2, avx2 and portable).
  const char* env = std::getenv("LFM_RASTER_ISA");
  const std::string isa = env ? env : "";
  std::string want = "exact portable";
#if defined(__SSE2__)
  want = "exact sse2";
#endif
#if defined(LFM_RASTER_AVX2)
  const bool avx2 = isa != "sse2" && __builtin_cpu_supports("avx2");
  const bool avx512 = avx2 && isa != "avx2" && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
  if (avx512) want = "exact avx512";
  else if (avx2) want = "exact avx2";
#endif
  CHECK(fused_kernel_name(parse_profile("exact")) == want);
  CHECK(fused_kernel_name(parse_profile("exact:bilinear_weight_bits=4")) == want);
  CHECK(fused_kernel_name(parse_profile("llvmpipe")) == "shared");
  CHECK(fused_kernel_name(parse_profile("softpipe")) == "shared");
  const std::string wide = fused_kernel_name(parse_profile("wide"));
  CHECK(wide.rfind("wide ", 0) == 0);
  if (isa == "portable") CHECK(wide == "wide portable");
}

TEST_CASE("the exact kernel's AVX2 two-pixel path equals its SSE2 path pixel by pixel") {
  // address_two_avx2 and shade_two_avx2, and shade_two_pairs_avx2 where address_two_avx2
  // allows it (two pixels of one winner: corners loaded once, both
  // pixels' integers in one register, both blended in one) against address_pass and
  // shade_taps at each pixel on its own: the taps and the colours. Random textures down to
  // 1x1, RGB8 and RGBA8, both filters, coordinates far outside [0, 1], corner weights outside
  // [0, 1] and NaN, the two pixels' weights sometimes equal, every combine, blend and
  // RGB_SCALE, one to four passes, shared addresses. On a CPU with AVX-512, address_two_avx512
  // against address_two_avx2 (the verdict and every tap) and shade_two_pairs_avx512 against
  // the SSE2 colours.
  if (!use_avx2()) {
    MESSAGE("no AVX2, or LFM_RASTER_ISA=sse2: nothing to compare");
    return;
  }
  std::mt19937_64 rng(2626);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  std::vector<Texture> pool = random_texture_pool(rng);
  auto same_tap = [](const Tap& x, const Tap& y) {
    return x.p0 == y.p0 && x.p1 == y.p1 && x.di == y.di && x.wu == y.wu && x.wv == y.wv;
  };
  constexpr std::size_t kEntries = 3;
  int compared = 0, paired = 0, shared = 0, tap_mismatches = 0, mismatches = 0, plan_mismatches = 0;
  const bool avx512 = use_avx512();  // LFM_RASTER_ISA=avx2 (ctest's raster_executor_test_avx2) turns it off
  int avx512_compared = 0, avx512_shaded = 0, avx512_mismatches = 0;
  int plans[3] = {0, 0, 0};
  for (const char* name : {"exact", "exact:bilinear_weight_bits=4", "exact:texcoord_frac_bits=12,bilinear_weight_bits=10"}) {
    const Profile profile = parse_profile(name);
    const TexelGrid g(profile);
    for (int i = 0; i < 3000; ++i) {
      const std::size_t npass = 1 + rng() % 4;
      DrawList list;
      std::vector<const Texture*> textures;
      for (std::size_t u = 0; u < 2 * npass; ++u) {
        list.textures.push_back(pool[rng() % pool.size()]);
        list.textures.back().filter = rng() % 4 == 0 ? Filter::nearest : Filter::bilinear;
      }
      for (const Texture& t : list.textures) textures.push_back(&t);
      std::uint8_t act[4];
      std::size_t entry[4];
      for (std::size_t p = 0; p < npass; ++p) {
        Pass pass;
        pass.texture0 = static_cast<int>(2 * p);
        pass.texture1 = static_cast<int>(2 * p + 1);
        pass.combine = rng() % 4 != 0 ? Combine::modulate : Combine::texture0;
        pass.rgb_scale = 1 << (rng() % 3);
        pass.blend = static_cast<Blend>(rng() % 3);
        for (auto* tc : {&pass.texcoord0, &pass.texcoord1})
          for (std::size_t c = 0; c < 3 * kEntries; ++c) {
            const bool far = rng() % 8 == 0;
            tc->push_back({static_cast<float>(far ? uniform(-40, 40) : uniform(-0.2, 1.2)),
                           static_cast<float>(far ? uniform(-40, 40) : uniform(-0.2, 1.2))});
          }
        list.passes.push_back(pass);
        act[p] = rng() % 5 != 0;
        entry[p] = rng() % kEntries;
      }
      // Shared addresses (ExactPass::shares, set here by hand): half the lookups of a bilinear
      // MODULATE pass after pass 0 repeat an earlier lookup of such an active pass (or lookup 0
      // of their own) at its coordinates, in a twin of its texture (its layout, other texels).
      int share[4][2] = {{-1, -1}, {-1, -1}, {-1, -1}, {-1, -1}};  // 2q + v
      auto pair_pass = [&](std::size_t q) {
        return list.passes[q].combine == Combine::modulate && list.textures[2 * q].filter == Filter::bilinear &&
               list.textures[2 * q + 1].filter == Filter::bilinear;
      };
      for (std::size_t p = 1; p < npass; ++p)
        for (int u = 0; u < 2 && pair_pass(p); ++u) {
          std::vector<int> from;
          for (std::size_t q = 0; q <= p; ++q)
            for (int v = 0; v < (q == p ? u : 2); ++v)
              if (pair_pass(q) && act[q]) from.push_back(static_cast<int>(2 * q) + v);
          if (from.empty() || rng() % 2) continue;
          const int f = from[rng() % from.size()];
          Texture twin = list.textures[static_cast<std::size_t>(f)];
          for (auto& b : twin.texels) b = static_cast<std::uint8_t>(rng() >> 56);
          list.textures[2 * p + u] = std::move(twin);
          const std::vector<TexCoord>& src = f % 2 ? list.passes[f / 2].texcoord1 : list.passes[f / 2].texcoord0;
          std::vector<TexCoord>& dst = u ? list.passes[p].texcoord1 : list.passes[p].texcoord0;
          for (std::size_t c = 0; c < 3; ++c) dst[3 * entry[p] + c] = src[3 * entry[f / 2] + c];
          share[p][u] = f;
        }
      // A lookup may share one that shares an address itself: share_address links it to the
      // lookup that makes it.
      std::vector<ExactPass> ep = exact_passes(list, textures);
      for (std::size_t p = 1; p < npass; ++p)
        for (int u = 0; u < 2; ++u)
          if (share[p][u] >= 0) {
            share_address(ep, p, u, share[p][u]);
            ++shared;
          }
      CornerWeights cw[2];
      for (CornerWeights& w : cw)
        for (double& l : w.l) l = rng() % 64 == 0 ? std::numeric_limits<double>::quiet_NaN() : uniform(-0.2, 1.2);
      if (rng() % 8 == 0) cw[1] = cw[0];
      Tap ref[2][8], two[2][8];
      std::uint8_t want[2][4], got[2][4];
      unsigned shaded = 0;
      for (int x = 0; x < 2; ++x) {
        for (auto& b : want[x]) b = static_cast<std::uint8_t>(rng() >> 56);
        std::memcpy(got[x], want[x], 4);
        PixelColor c = load_color(want[x]);
        shaded = 0;
        for (std::size_t p = 0; p < npass; ++p)
          if (act[p]) {
            address_pass(ep[p], entry[p], PixelWeights(cw[x]), g, ref[x] + 2 * p);
            shade_taps(ep[p], ref[x] + 2 * p, g, c);
            shaded += p > 0;
          }
        store_color(c, want[x]);
      }
      const TwoPixelShading how = address_two_avx2(ep.data(), npass, act, entry, cw[0], cw[1], g, two[0], two[1]);
      // The plan, stated independently: a pass may skip shade_two_avx2's checks where it is a
      // bilinear MODULATE pass whose texel rows at both pixels (the reference taps) leave 8
      // loadable bytes, in a grid that filters in 32-bit integers.
      bool pair_ok[2] = {true, true};
      for (std::size_t p = 0; p < npass; ++p) {
        if (!act[p]) continue;
        bool ok = ep[p].bilinear_pair;
        for (int x = 0; x < 2; ++x)
          ok = ok && ref[x][2 * p].p1 - ep[p].tex0.texels <= ep[p].tex0.last_load &&
               ref[x][2 * p + 1].p1 - ep[p].tex1.texels <= ep[p].tex1.last_load;
        pair_ok[p > 0] = pair_ok[p > 0] && ok;
      }
      const TwoPixelShading expected = !g.vector_filter || !pair_ok[1] ? TwoPixelShading::checked
                                       : pair_ok[0] ? TwoPixelShading::pairs
                                                    : TwoPixelShading::pairs_after_first;
      plan_mismatches += how != expected;
      ++plans[static_cast<int>(how)];
      if (how != TwoPixelShading::checked) {
        // The pair shading reads a shared lookup from its source's tap; its own is unwritten
        // (null) until write_shared_taps, which the checked shading below needs.
        std::uint8_t fast[2][4];
        for (int x = 0; x < 2; ++x) std::memcpy(fast[x], got[x], 4);
        const unsigned shaded_fast = shade_two_pairs_avx2(ep.data(), npass, act, two[0], two[1], g,
                                                          how == TwoPixelShading::pairs, false, fast[0], fast[1]);
        mismatches += std::memcmp(want, fast, sizeof want) != 0 || shaded != shaded_fast;
        if (avx512) {  // shade_two_pairs_avx512: the same colours
          for (int x = 0; x < 2; ++x) std::memcpy(fast[x], got[x], 4);
          const unsigned shaded_512 = shade_two_pairs_avx512(ep.data(), npass, act, two[0], two[1], g,
                                                             how == TwoPixelShading::pairs, false, fast[0], fast[1]);
          avx512_mismatches += std::memcmp(want, fast, sizeof want) != 0 || shaded != shaded_512;
          ++avx512_shaded;
        }
        write_shared_taps(ep.data(), npass, act, two[0], two[1]);
      }
      for (int x = 0; x < 2; ++x)
        for (std::size_t p = 0; p < npass; ++p)
          if (act[p])
            tap_mismatches += !same_tap(ref[x][2 * p], two[x][2 * p]) ||
                              (ep[p].modulate && !same_tap(ref[x][2 * p + 1], two[x][2 * p + 1]));
      if (avx512) {  // address_two_avx512: the same verdict and, once the shared ones are written, taps
        Tap five[2][8];
        const TwoPixelShading how5 = address_two_avx512(ep.data(), npass, act, entry, cw[0], cw[1], g, five[0], five[1]);
        if (how5 != TwoPixelShading::checked) write_shared_taps(ep.data(), npass, act, five[0], five[1]);
        bool same = how5 == how;
        for (int x = 0; x < 2; ++x)
          for (std::size_t p = 0; p < npass; ++p)
            if (act[p])
              same = same && same_tap(two[x][2 * p], five[x][2 * p]) &&
                     (!ep[p].modulate || same_tap(two[x][2 * p + 1], five[x][2 * p + 1]));
        avx512_mismatches += !same;
        ++avx512_compared;
      }
      const unsigned shaded_two = shade_two_avx2(ep.data(), npass, act, two[0], two[1], g, got[0], got[1]);
      mismatches += std::memcmp(want, got, sizeof want) != 0 || shaded != shaded_two;
      for (std::size_t p = 0; p < npass; ++p) paired += act[p] && ep[p].bilinear_pair;
      ++compared;
    }
  }
  CHECK(tap_mismatches == 0);
  CHECK(mismatches == 0);
  CHECK(plan_mismatches == 0);
  CHECK(compared == 9000);
  CHECK(avx512_mismatches == 0);
  if (avx512) {
    CHECK(avx512_compared == 9000);
    CHECK(avx512_shaded == plans[1] + plans[2]);
  }
  else MESSAGE("no AVX-512, or LFM_RASTER_ISA=avx2: address_two_avx512 not compared");
  CHECK(paired > 6000);
  CHECK(shared > 2000);
  // Each plan is taken often enough to be compared (`pairs` and `pairs_after_first` against
  // the SSE2 colours above, through shade_two_pairs_avx2).
  MESSAGE("plans: checked " << plans[0] << ", pairs_after_first " << plans[1] << ", pairs " << plans[2]);
  CHECK(plans[1] > 200);
  CHECK(plans[2] > 200);
}
#endif

namespace {

// Pass q's lookup v copied into pass p's lookup u (texture and every texture coordinate).
void copy_lookup(DrawList& list, std::size_t q, int v, std::size_t p, int u) {
  const Pass& from = list.passes[q];
  Pass& to = list.passes[p];
  (u ? to.texture1 : to.texture0) = v ? from.texture1 : from.texture0;
  (u ? to.texcoord1 : to.texcoord0) = v ? from.texcoord1 : from.texcoord0;
}

// A bilinear MODULATE pass after pass 0 over triangles 0, 1 and 2, added, at random texture
// coordinates on a grid of 1/999.
Pass added_pass_over_three(std::mt19937_64& rng, int t0, int t1) {
  Pass p;
  p.triangles = {0, 1, 2};
  p.texture0 = t0;
  p.texture1 = t1;
  p.combine = Combine::modulate;
  p.blend = Blend::add;
  p.depth = DepthMode::equal;
  for (auto* tc : {&p.texcoord0, &p.texcoord1})
    for (int c = 0; c < 9; ++c)
      tc->push_back({static_cast<float>(rng() % 1000) / 999.0f, static_cast<float>(rng() % 1000) / 999.0f});
  return p;
}

std::vector<std::vector<std::int32_t>> entries_of(const DrawList& list) {
  std::vector<std::vector<std::int32_t>> entry_of(list.passes.size());
  REQUIRE(fused_applies(list, entry_of));
  return entry_of;
}

}  // namespace

TEST_CASE("link_reused_lookups links a pass whose two lookups earlier passes made, and no other") {
  // Four bilinear MODULATE passes after pass 0 over the same three triangles (the sign
  // products' layout): pass 3 repeats lookup 1 of pass 1 and lookup 0 of pass 2; pass 4
  // repeats both lookups of pass 1 but one corner of one triangle differs in one bit; pass 5
  // repeats pass 2's lookups in another triangle order (the same lookup at every pixel);
  // pass 6 draws one triangle fewer than its sources (still drawn wherever it is).
  std::mt19937_64 rng(3);
  DrawList list = lfm::gl::random_scene(kSeed, 0);
  list.triangles.resize(3);
  list.passes.resize(1);
  list.passes[0].triangles = {0, 1, 2};
  list.passes[0].depth = DepthMode::less_write;
  list.passes[0].combine = Combine::texture0;
  list.passes[0].texture0 = 0;
  list.passes[0].texcoord0.assign(9, TexCoord{0.5f, 0.5f});
  list.textures.resize(1);
  for (int i = 0; i < 4; ++i) {
    Texture t;
    t.width = t.height = 4 + i;
    t.format = TextureFormat::rgba8;
    t.filter = Filter::bilinear;
    t.texels.resize(static_cast<std::size_t>(t.width) * t.height * 4);
    for (auto& b : t.texels) b = static_cast<std::uint8_t>(rng());
    list.textures.push_back(t);
  }
  auto pass = [&](int t0, int t1) { return added_pass_over_three(rng, t0, t1); };
  list.passes.push_back(pass(1, 2));  // 1
  list.passes.push_back(pass(3, 4));  // 2
  for (int i = 0; i < 4; ++i) list.passes.push_back(pass(1, 1));
  copy_lookup(list, 1, 1, 3, 0);
  copy_lookup(list, 2, 0, 3, 1);
  copy_lookup(list, 1, 0, 4, 0);
  copy_lookup(list, 1, 1, 4, 1);
  std::uint32_t bits;
  std::memcpy(&bits, &list.passes[4].texcoord1[4].t, 4);
  bits ^= 1;
  std::memcpy(&list.passes[4].texcoord1[4].t, &bits, 4);
  copy_lookup(list, 2, 0, 5, 0);
  copy_lookup(list, 2, 1, 5, 1);
  Pass& reordered = list.passes[5];
  reordered.triangles = {2, 0, 1};
  for (auto* tc : {&reordered.texcoord0, &reordered.texcoord1}) std::rotate(tc->begin(), tc->begin() + 6, tc->end());
  copy_lookup(list, 1, 0, 6, 0);
  copy_lookup(list, 2, 1, 6, 1);
  list.passes[6].triangles = {0, 1};
  list.passes[6].texcoord0.resize(6);
  list.passes[6].texcoord1.resize(6);
  REQUIRE(validate(list).empty());
  std::vector<const Texture*> textures;
  for (const Texture& t : list.textures) textures.push_back(&t);
  std::vector<ExactPass> ep = exact_passes(list, textures);
  link_reused_lookups(list, entries_of(list), ep);
  CHECK(!ep[1].reuses());
  CHECK(!ep[2].reuses());
  REQUIRE(ep[3].reuses());
  CHECK(ep[3].from_pass[0] == 1);
  CHECK(ep[3].from_lookup[0] == 1);
  CHECK(ep[3].from_pass[1] == 2);
  CHECK(ep[3].from_lookup[1] == 0);
  CHECK(!ep[4].reuses());  // one bit of one coordinate differs
  REQUIRE(ep[5].reuses());
  CHECK(ep[5].from_pass[0] == 2);
  CHECK(ep[5].from_lookup[0] == 0);
  CHECK(ep[5].from_pass[1] == 2);
  CHECK(ep[5].from_lookup[1] == 1);
  CHECK(!ep[6].reuses());  // a subset of its sources' triangles: another hash, made again (safe)
  // Each source lookup has one slot, and the readers read it.
  CHECK(ep[1].keep_slot[1] == ep[3].from_slot[0]);
  CHECK(ep[2].keep_slot[0] == ep[3].from_slot[1]);
  CHECK(ep[2].keep_slot[0] == ep[5].from_slot[0]);
  CHECK(ep[2].keep_slot[1] == ep[5].from_slot[1]);
  CHECK(ep[1].keep_slot[0] < 0);
  CHECK(ep[2].keep_slot[1] != ep[2].keep_slot[0]);
  // The frame: fused (reusing where the CPU runs the AVX2 pairs) equals plain.
  CHECK(same(execute(list, profile_exact(), {Executor::fused, 1}), execute(list, profile_exact(), {Executor::plain, 1})));
}

TEST_CASE("link_shared_addresses and link_shared_wide link a lookup at the same coordinates in a texture of the same layout, and no other") {
  // Pass 1 samples A (6x6 RGBA) and B (5x5 RGB). Pass 2 samples A2 (A's layout, other texels)
  // at pass 1's unit-0 coordinates: shared with (1, 0); its unit 1 its own. Pass 3 samples a
  // 6x5 texture at those coordinates (another size: its own) and B2 (B's layout) at pass 1's
  // unit-1 coordinates: shared with (1, 1). Pass 4's unit 1 samples A2 at its own unit 0's
  // coordinates (A's layout): shared with (4, 0). Pass 5: A2 at pass 1's coordinates with one
  // bit of one corner changed, and an RGB texture of A's size at them (another format): its own.
  std::mt19937_64 rng(5);
  DrawList list = lfm::gl::random_scene(kSeed, 0);
  list.triangles.resize(3);
  list.passes.resize(1);
  Pass& first = list.passes[0];
  first.triangles = {0, 1, 2};
  first.depth = DepthMode::less_write;
  first.combine = Combine::texture0;
  first.blend = Blend::none;
  first.texture0 = 0;
  first.texcoord0.assign(9, TexCoord{0.5f, 0.5f});
  list.textures.resize(1);
  auto texture = [&](int w, int h, TextureFormat f) {
    Texture t;
    t.width = w;
    t.height = h;
    t.format = f;
    t.filter = Filter::bilinear;
    t.texels.resize(t.texel_bytes());
    for (auto& b : t.texels) b = static_cast<std::uint8_t>(rng());
    list.textures.push_back(t);
    return static_cast<int>(list.textures.size()) - 1;
  };
  const int a = texture(6, 6, TextureFormat::rgba8), b = texture(5, 5, TextureFormat::rgb8);
  const int a2 = texture(6, 6, TextureFormat::rgba8), b2 = texture(5, 5, TextureFormat::rgb8);
  const int other_size = texture(6, 5, TextureFormat::rgba8), other_format = texture(6, 6, TextureFormat::rgb8);
  auto pass = [&](int t0, int t1) {
    list.passes.push_back(added_pass_over_three(rng, t0, t1));
    return &list.passes.back();
  };
  const Pass p1 = *pass(a, b);
  pass(a2, b)->texcoord0 = p1.texcoord0;
  Pass* p3 = pass(other_size, b2);
  p3->texcoord0 = p1.texcoord0;
  p3->texcoord1 = p1.texcoord1;
  Pass* p4 = pass(a, a2);
  p4->texcoord1 = p4->texcoord0;
  Pass* p5 = pass(a2, other_format);
  p5->texcoord0 = p1.texcoord0;
  p5->texcoord1 = p1.texcoord0;
  std::uint32_t bits;
  std::memcpy(&bits, &p5->texcoord0[4].s, 4);
  bits ^= 1;
  std::memcpy(&p5->texcoord0[4].s, &bits, 4);
  REQUIRE(validate(list).empty());
  std::vector<const Texture*> textures;
  for (const Texture& t : list.textures) textures.push_back(&t);
  const std::vector<std::vector<std::int32_t>> entry_of = entries_of(list);
  std::vector<ExactPass> ep = exact_passes(list, textures);
  link_reused_lookups(list, entry_of, ep);
  link_shared_addresses(list, entry_of, ep);
  std::vector<WidePass> wp = wide_passes(list, textures);
  CHECK(link_shared_wide(list, entry_of, wp));
  const int expected[6][2] = {{-1, -1}, {-1, -1}, {2, -1}, {-1, 3}, {-1, 8}, {-1, -1}};  // 2q + v
  for (std::size_t p = 0; p < 6; ++p) {
    CAPTURE(p);
    CHECK(ep[p].shares() == (expected[p][0] >= 0 || expected[p][1] >= 0));
    for (int u = 0; u < 2; ++u) {
      CHECK(wp[p].share[u] == expected[p][u]);
      CHECK(ep[p].share[u] == expected[p][u]);
    }
  }
  // The shift moves a tap from the source's texels to the pass's own.
  CHECK(ep[2].share_shift[0] == list.textures[a2].texels.data() - list.textures[a].texels.data());
  CHECK(ep[3].share_shift[1] == list.textures[b2].texels.data() - list.textures[b].texels.data());
  CHECK(ep[4].share_shift[1] == list.textures[a2].texels.data() - list.textures[a].texels.data());
  // Pass 0 a bilinear MODULATE pass at pass 1's lookups: a source where it is shaded with the
  // others (Blend::none), none where it is blended at once.
  DrawList with_first = list;
  Pass& f0 = with_first.passes[0];
  f0.combine = Combine::modulate;
  f0.texture0 = a;
  f0.texture1 = b;
  f0.texcoord0 = p1.texcoord0;
  f0.texcoord1 = p1.texcoord1;
  DrawList blended = with_first;
  blended.passes[0].blend = Blend::add;
  for (const DrawList* l : {&with_first, &blended}) {
    std::vector<const Texture*> t;
    for (const Texture& x : l->textures) t.push_back(&x);
    std::vector<WidePass> w = wide_passes(*l, t);
    std::vector<ExactPass> e = exact_passes(*l, t);
    link_shared_wide(*l, entries_of(*l), w);
    link_shared_addresses(*l, entries_of(*l), e);
    const bool deferred = l == &with_first;
    CHECK(w[1].share[0] == (deferred ? 0 : -1));
    CHECK(w[1].share[1] == (deferred ? 1 : -1));
    CHECK(e[1].share[0] == (deferred ? 0 : -1));
    CHECK(w[2].share[0] == (deferred ? 0 : 2));  // the earliest source
  }
  // The frames: fused (sharing where the CPU runs the AVX2 and f16c paths) equals plain.
  for (const Profile* profile : {&profile_exact(), &profile_wide()})
    for (const DrawList* l : {&list, &with_first, &blended})
      CHECK_MESSAGE(same(execute(*l, *profile, {Executor::fused, 1}), execute(*l, *profile, {Executor::plain, 1})),
                    profile->name);
}

TEST_CASE("fused == plain on glcheck scenes with LFM's repeated lookups, every profile") {
  // Each scene's passes after pass 0 made bilinear MODULATE passes over pass 0's triangles, as
  // LFM's are, then as many again that repeat random earlier lookups (two per pass, the
  // sign products' pattern) with their own blend and scale: the AVX2 pair shading then reads
  // kept texels instead of filtering again (where the CPU has AVX2; LFM_RASTER_ISA=sse2 and
  // the plain executor make every lookup); then the shared addresses below.
  std::mt19937_64 rng(2727);
  int reusing = 0, sharing = 0, sharing_wide = 0, scenes = 0;
  for (const Profile* profile : all_profiles()) {
    int mismatches = 0;
    for (int i = 0; i < 60; ++i) {
      DrawList list = lfm::gl::random_scene(kSeed, i);
      if (list.passes.size() < 2 || list.passes[0].depth != DepthMode::less_write) continue;
      const Pass first = list.passes[0];
      for (Texture& t : list.textures) t.filter = Filter::bilinear;
      std::vector<Pass> passes{first};
      for (std::size_t p = 1; p < list.passes.size(); ++p) {
        Pass q = list.passes[p];
        q.triangles = first.triangles;
        q.combine = Combine::modulate;
        q.depth = DepthMode::equal;
        if (q.texture1 < 0) q.texture1 = q.texture0;
        for (auto* tc : {&q.texcoord0, &q.texcoord1}) {
          tc->resize(3 * first.triangles.size());
          for (TexCoord& c : *tc) c = {static_cast<float>(rng() % 4096) / 3000.0f - 0.1f, static_cast<float>(rng() % 4096) / 3000.0f - 0.1f};
        }
        passes.push_back(q);
      }
      const std::size_t made = passes.size();
      list.passes = passes;
      for (std::size_t r = 1; r < made; ++r) {
        Pass q = list.passes[1 + rng() % (made - 1)];
        q.blend = static_cast<Blend>(1 + rng() % 2);
        q.rgb_scale = 1 << (rng() % 3);
        list.passes.push_back(q);
        for (int u = 0; u < 2; ++u) copy_lookup(list, 1 + rng() % (made - 1), static_cast<int>(rng() % 2), list.passes.size() - 1, u);
      }
      // As many again at earlier lookups' coordinates, most in a twin of the texture (its
      // layout, other texels): the same address in another texture, which the AVX2 and f16c
      // paths address once.
      const std::size_t repeated = list.passes.size();
      for (std::size_t r = 1; r < made; ++r) {
        Pass q = list.passes[1 + rng() % (repeated - 1)];
        q.blend = static_cast<Blend>(1 + rng() % 2);
        list.passes.push_back(q);
        for (int u = 0; u < 2; ++u) {
          copy_lookup(list, 1 + rng() % (repeated - 1), static_cast<int>(rng() % 2), list.passes.size() - 1, u);
          if (rng() % 4 == 0) continue;
          int& t = u ? list.passes.back().texture1 : list.passes.back().texture0;
          Texture twin = list.textures[static_cast<std::size_t>(t)];
          for (auto& b : twin.texels) b = static_cast<std::uint8_t>(rng());
          list.textures.push_back(std::move(twin));
          t = static_cast<int>(list.textures.size()) - 1;
        }
      }
      REQUIRE(validate(list).empty());
      if (profile == all_profiles().front()) {
        std::vector<const Texture*> textures;
        for (const Texture& t : list.textures) textures.push_back(&t);
        std::vector<ExactPass> ep = exact_passes(list, textures);
        link_reused_lookups(list, entries_of(list), ep);
        link_shared_addresses(list, entries_of(list), ep);
        for (const ExactPass& e : ep) reusing += e.reuses(), sharing += e.shares();
        std::vector<WidePass> wp = wide_passes(list, textures);
        link_shared_wide(list, entries_of(list), wp);
        for (const WidePass& w : wp) sharing_wide += (w.share[0] >= 0) + (w.share[1] >= 0);
        ++scenes;
      }
      const Framebuffer plain = execute(list, *profile, {Executor::plain, 1});
      mismatches += !same(plain, execute(list, *profile, {Executor::fused, 1})) +
                    !same(plain, execute(list, *profile, {Executor::fused, 2}));
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
  }
  CHECK(scenes > 20);
  CHECK(reusing > 2 * scenes);
  CHECK(sharing > scenes);
  CHECK(sharing_wide > 2 * scenes);
}

TEST_CASE("a frame rendered into a reused framebuffer equals a fresh one, whatever it held") {
  // One framebuffer carried from scene to scene (other sizes, other clear colours, a black
  // clear that is one fill and a coloured one that is a pattern), every profile, both
  // executors: execute's overload replaces every byte of colour, depth and write counts.
  for (const Profile* profile : all_profiles()) {
    Framebuffer reused;
    int mismatches = 0, sizes_changed = 0;
    for (int i = 0; i < 40; ++i) {
      DrawList list = lfm::gl::random_scene(kSeed, i);
      if (i % 3 == 0) list.clear_color = {0, 0, 0, 0};
      if (i % 3 == 1) list.clear_color = {9, 200, 31, 128};
      const Executor ex = i % 2 ? Executor::plain : Executor::fused;
      sizes_changed += reused.width != list.width || reused.height != list.height;
      execute(list, *profile, reused, {ex, 1 + i % 2});
      mismatches += !same(reused, execute(list, *profile, {ex, 1}));
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
    CHECK(sizes_changed > 1);
  }
}
