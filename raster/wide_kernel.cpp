#include "raster/wide_kernel.h"

#include "raster/blend.h"
#include "raster/combine.h"
#include "raster/exact_kernel_avx2.h"
#include "raster/texture_sample.h"

#include <cstdlib>
#include <cstring>
#if defined(__SSE2__)
#include <cpuid.h>
#endif

namespace lfm::raster {

bool wide_kernel_applies(const Profile& p) {
  // float_weights addressing ignores bilinear, texcoord_frac_bits and bilinear_weight_bits
  // (sample_texture); half_float blending holds no 8-bit colour between passes.
  return p.interpolation == Interpolation::exact_double && p.addressing == TexelAddressing::float_weights &&
         p.product == ProductRounding::float32 && p.blend == BlendArithmetic::half_float;
}

WideIsa wide_kernel_isa() {
  const char* isa = std::getenv("LFM_RASTER_ISA");
  if (isa && std::strcmp(isa, "portable") == 0) return WideIsa::portable;
#if defined(__SSE2__)
  if (isa && std::strcmp(isa, "sse2") == 0) return WideIsa::sse2;
#if defined(LFM_RASTER_AVX2)
  // F16C through cpuid (leaf 1, ecx): clang before 15 has no "f16c" for __builtin_cpu_supports.
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (__builtin_cpu_supports("avx2") && __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C) != 0)
    return WideIsa::f16c;
#endif
  return WideIsa::sse2;
#else
  return WideIsa::portable;
#endif
}

std::vector<WidePass> wide_passes(const DrawList& list, const std::vector<const Texture*>& textures) {
  std::vector<WidePass> out;
  for (const Pass& pass : list.passes) {
    WidePass wp;
    wp.combine = pass.combine;
    const bool modulate = pass.combine == Combine::modulate;
    wp.tex[0] = textures[pass.texture0];
    wp.tex[1] = modulate ? textures[pass.texture1] : wp.tex[0];  // unit 1's lanes unused otherwise
    for (int u = 0; u < 2; ++u) {
      wp.view[u] = tex_view(*wp.tex[u]);
      wp.size4[2 * u] = static_cast<float>(wp.tex[u]->width);
      wp.size4[2 * u + 1] = static_cast<float>(wp.tex[u]->height);
      wp.isize4[2 * u] = wp.tex[u]->width;
      wp.isize4[2 * u + 1] = wp.tex[u]->height;
      wp.max4[2 * u] = wp.tex[u]->width - 1;
      wp.max4[2 * u + 1] = wp.tex[u]->height - 1;
      wp.stride4[2 * u] = wp.view[u].rgba ? 4 : 3;
      wp.stride4[2 * u + 1] = wp.tex[u]->width * wp.stride4[2 * u];
      for (int q = 0; q < 4; ++q) wp.last8[4 * u + q] = static_cast<std::int32_t>(wp.view[u].last_load + 4);
    }
    wp.bilinear_pair = modulate && wp.view[0].bilinear && wp.view[1].bilinear;
    wp.tc[0] = pass.texcoord0.data();
    wp.tc[1] = modulate ? pass.texcoord1.data() : pass.texcoord0.data();
    wp.rgb_scale = pass.rgb_scale;
    wp.blend = pass.blend;
    out.push_back(wp);
  }
  return out;
}

unsigned shade_pixel_wide_portable(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                                   const CornerWeights& cw, float* dst) {
  // The shared kernels themselves, as the plain executor's shade calls them.
  const Profile& profile = *ws.profile;
  unsigned shaded = 0;
  for (std::size_t p = 0; p < ws.npass; ++p) {
    if (!act[p]) continue;
    const WidePass& wp = ws.passes[p];
    const std::size_t k = entry[p];
    const FragmentTexcoord c0 = texcoord_exact(cw, wp.tc[0] + 3 * k);
    SampledTexel t0;
    t0.q = sample_texture(*wp.tex[0], profile, c0.s, c0.t, t0.f);
    SampledTexel t1{{{255, 255, 255, 255}}, {1, 1, 1, 1}};
    if (wp.combine == Combine::modulate) {
      const FragmentTexcoord c1 = texcoord_exact(cw, wp.tc[1] + 3 * k);
      t1.q = sample_texture(*wp.tex[1], profile, c1.s, c1.t, t1.f);
    }
    blend_half(profile, wp.blend, combine(profile, wp.combine, wp.rgb_scale, t0, t1), dst);
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  return shaded;
}

unsigned shade_pixel_wide(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                          const CornerWeights& cw, float* dst) {
  switch (ws.isa) {
    case WideIsa::f16c: return shade_pixel_wide_f16c(ws, act, entry, cw, dst);
    case WideIsa::sse2: return shade_pixel_wide_sse2(ws, act, entry, cw, dst);
    default: return shade_pixel_wide_portable(ws, act, entry, cw, dst);
  }
}

bool link_shared_wide(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                      std::vector<WidePass>& passes) {
  std::vector<char> pair(passes.size());
  for (std::size_t p = 0; p < passes.size(); ++p) pair[p] = passes[p].bilinear_pair;
  const std::vector<int> from = shared_address_sources(list, entry_of, pair);
  bool any = false;
  for (std::size_t p = 1; p < passes.size(); ++p)
    for (int u = 0; u < 2; ++u) {
      passes[p].share[u] = from[2 * p + u];
      any |= from[2 * p + u] >= 0;
    }
  return any;
}

}  // namespace lfm::raster
