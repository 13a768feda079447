// The wide kernel's implementations (raster/wide_kernel.h) agree bit for bit: the sse2 and
// f16c lanes (each where the CPU runs it) against the portable one, which calls the shared
// kernels, on random passes and pixels (every combine, blend, RGB_SCALE, both filters, RGB8 and
// RGBA8, textures down to 1x1, coordinates far outside [0, 1], both half roundings, starting
// colours of every half magnitude); and the fused executor with each one forced
// (LFM_RASTER_ISA) against the plain executor on the cross-check scenes.
#include "raster/execute.h"
#include "raster/half_float.h"
#include "raster/wide_kernel.h"
#include "ref/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace lfm::raster;

namespace {

Texture random_texture(std::mt19937_64& rng) {
  Texture t;
  const int sizes[] = {1, 2, 3, 5, 8, 17, 64};
  t.width = sizes[rng() % 7];
  t.height = sizes[rng() % 7];
  t.format = rng() % 3 == 0 ? TextureFormat::rgba8 : TextureFormat::rgb8;
  t.filter = rng() % 4 == 0 ? Filter::nearest : Filter::bilinear;
  t.texels.resize(t.texel_bytes());
  for (auto& v : t.texels) v = static_cast<std::uint8_t>(rng());
  return t;
}

float random_coord(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> inside(-0.25f, 1.25f), far(-3000.0f, 3000.0f);
  return rng() % 8 == 0 ? far(rng) : inside(rng);
}

bool same_bits(const float* a, const float* b) { return std::memcmp(a, b, 4 * sizeof(float)) == 0; }

// Shading by one implementation, from the same starting colour.
unsigned shade_with(WideIsa isa, WideShading ws, const std::uint8_t* act, const std::size_t* entry,
                    const CornerWeights& cw, float* dst) {
  ws.isa = isa;
  return shade_pixel_wide(ws, act, entry, cw, dst);
}

std::vector<WideIsa> isas_to_check() {
  std::vector<WideIsa> out;
#if defined(__SSE2__)
  out.push_back(WideIsa::sse2);
#endif
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("f16c")) out.push_back(WideIsa::f16c);
#endif
  return out;
}

}  // namespace

TEST_CASE("wide kernel: every implementation this CPU runs equals the portable one") {
  const std::vector<WideIsa> isas = isas_to_check();
  MESSAGE("implementations checked against portable: ", isas.size());
  std::mt19937_64 rng(26);
  int compared = 0, mismatches = 0, shared_units = 0;
  for (int scene = 0; scene < 300; ++scene) {
    DrawList list;
    const int ntex = 1 + static_cast<int>(rng() % 4);
    for (int i = 0; i < ntex; ++i) list.textures.push_back(random_texture(rng));
    const int npass = 1 + static_cast<int>(rng() % 6);
    const int entries = 4;
    for (int p = 0; p < npass; ++p) {
      Pass pass;
      pass.texture0 = static_cast<int>(rng() % ntex);
      pass.texture1 = static_cast<int>(rng() % ntex);
      pass.combine = rng() % 3 == 0 ? Combine::texture0 : Combine::modulate;
      const int scales[] = {1, 2, 4};
      pass.rgb_scale = scales[rng() % 3];
      pass.blend = static_cast<Blend>(rng() % 3);
      for (int k = 0; k < entries; ++k) pass.triangles.push_back(0);
      for (int c = 0; c < 3 * entries; ++c) {
        pass.texcoord0.push_back({random_coord(rng), random_coord(rng)});
        pass.texcoord1.push_back({random_coord(rng), random_coord(rng)});
      }
      list.passes.push_back(pass);
    }
    std::vector<const Texture*> textures;
    for (const Texture& t : list.textures) textures.push_back(&t);
    std::vector<WidePass> passes = wide_passes(list, textures);
    // Every third scene shares addresses (WidePass::share, set here by hand): half the units of
    // a bilinear MODULATE pass after pass 0 take the coordinates, entry for entry, of an
    // earlier unit of such a pass (or unit 0 of their own) whose texture has the same layout;
    // its pixels then use one entry for every pass and draw each source wherever its sharer.
    const bool sharing = scene % 3 == 2;
    if (sharing)
      for (int p = 1; p < npass; ++p)
        for (int u = 0; u < 2 && passes[p].bilinear_pair; ++u) {
          std::vector<int> from;
          for (int q = 0; q <= p; ++q)
            for (int v = 0; v < (q == p ? u : 2); ++v) {
              const Texture &a = *passes[p].tex[u], &b = *passes[q].tex[v];
              if (passes[q].bilinear_pair && a.width == b.width && a.height == b.height &&
                  a.channels() == b.channels())
                from.push_back(2 * q + v);
            }
          if (from.empty() || rng() % 2) continue;
          const int f = from[rng() % from.size()];
          const std::vector<TexCoord>& src = f % 2 ? list.passes[f / 2].texcoord1 : list.passes[f / 2].texcoord0;
          std::vector<TexCoord>& dst = u ? list.passes[p].texcoord1 : list.passes[p].texcoord0;
          std::copy(src.begin(), src.end(), dst.begin());  // in place: passes[p].tc points there
          passes[p].share[u] = f;
          ++shared_units;
        }
    Profile profile = profile_wide();
    profile.to_half = scene % 2 ? HalfRounding::toward_zero : HalfRounding::nearest_even;
    const WideShading ws{.passes = passes.data(), .npass = passes.size(), .profile = &profile,
                         .isa = WideIsa::portable, .shares = sharing};
    for (int pixel = 0; pixel < 64; ++pixel) {
      std::uniform_real_distribution<double> wd(-0.2, 1.2);
      CornerWeights cw{{wd(rng), wd(rng), 0}};
      cw.l[2] = 1.0 - cw.l[0] - cw.l[1];
      std::vector<std::uint8_t> act(npass);
      std::vector<std::size_t> entry(npass);
      for (int p = 0; p < npass; ++p) {
        act[p] = rng() % 5 != 0;
        entry[p] = rng() % entries;
      }
      if (sharing) {
        for (int p = 0; p < npass; ++p) entry[p] = entry[0];
        for (int p = npass - 1; p >= 0; --p)  // a source is drawn wherever its sharer is
          for (int u = 0; u < 2; ++u)
            if (act[p] && passes[p].share[u] >= 0) act[passes[p].share[u] / 2] = 1;
      }
      float start[4];
      for (float& f : start) {
        std::uniform_real_distribution<float> mag(-2.0f, 2.0f);
        f = round_to_half(rng() % 8 == 0 ? mag(rng) * 30000.0f : mag(rng), profile.to_half);
      }
      float want[4];
      std::memcpy(want, start, sizeof want);
      const unsigned want_n = shade_with(WideIsa::portable, ws, act.data(), entry.data(), cw, want);
      for (WideIsa isa : isas) {
        float got[4];
        std::memcpy(got, start, sizeof got);
        const unsigned got_n = shade_with(isa, ws, act.data(), entry.data(), cw, got);
        ++compared;
        if (!same_bits(got, want) || got_n != want_n) ++mismatches;
      }
    }
  }
  CHECK(mismatches == 0);
  CHECK(shared_units > 50);
  MESSAGE("pixels compared: ", compared, ", units sharing addresses: ", shared_units);
}

TEST_CASE("wide kernel: the fused executor with each implementation forced equals the plain executor") {
  const char* names[] = {"portable", "sse2", nullptr};  // nullptr: the CPU's best (f16c where it has it)
  const Profile& wide = profile_wide();
  for (const char* name : names) {
    if (name) setenv("LFM_RASTER_ISA", name, 1);
    else unsetenv("LFM_RASTER_ISA");
    int mismatches = 0;
    for (int i = 0; i < 60; ++i) {
      const DrawList list = lfm::gl::random_scene(1, i);
      const Framebuffer plain = execute(list, wide, {Executor::plain, 1});
      const Framebuffer fused = execute(list, wide, {Executor::fused, 2});
      mismatches += !(plain.color == fused.color && plain.writes == fused.writes && plain.depth == fused.depth);
    }
    const std::string label = name ? name : "default";
    CHECK_MESSAGE(mismatches == 0, label);
  }
  unsetenv("LFM_RASTER_ISA");
}
