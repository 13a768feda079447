#include "raster/exact_kernel.h"

#include <algorithm>
#include <limits>

namespace lfm::raster {

bool exact_kernel_applies(const Profile& p) {
  // bilinear_weight_bits <= 11 keeps the weighted sum of four texels (255 * 2^(2n)) within a
  // signed 32-bit int, so an RGB8 texel's alpha of 255 filters to exactly 255.
  constexpr int kMaxKernelWeightBits = 11;
  return p.interpolation == Interpolation::exact_double &&
         p.addressing == TexelAddressing::fixed_point_double &&
         p.bilinear == BilinearBlend::exact_sum && p.product == ProductRounding::exact &&
         p.blend == BlendArithmetic::unorm8_saturate && p.bilinear_weight_bits <= kMaxKernelWeightBits;
}

TexView tex_view(const Texture& t) {
  return TexView{.texels = t.texels.data(),
                 .width = t.width,
                 .height = t.height,
                 .rgba = t.format == TextureFormat::rgba8,
                 .bilinear = t.filter == Filter::bilinear,
                 .size = {static_cast<double>(t.width), static_cast<double>(t.height)},
                 .max_index = {static_cast<double>(t.width - 1), static_cast<double>(t.height - 1)},
                 .last_load = static_cast<std::ptrdiff_t>(t.texels.size()) - 8};
}

std::vector<ExactPass> exact_passes(const DrawList& list, const std::vector<const Texture*>& textures) {
  std::vector<ExactPass> out;
  for (const Pass& pass : list.passes) {
    ExactPass ep;
    ep.tex0 = tex_view(*textures[pass.texture0]);
    ep.modulate = pass.combine == Combine::modulate;
    if (ep.modulate) ep.tex1 = tex_view(*textures[pass.texture1]);
    ep.bilinear_pair = ep.modulate && ep.tex0.bilinear && ep.tex1.bilinear;
    ep.tc0 = pass.texcoord0.data();
    ep.tc1 = pass.texcoord1.data();
    ep.rgb_scale = static_cast<std::uint32_t>(pass.rgb_scale);
    ep.blend = pass.blend;
    ep.mode = 3 * ep.modulate + static_cast<int>(pass.blend);
    const TexView* tv[2] = {&ep.tex0, &ep.tex1};
    for (int u = 0; u < 2; ++u) {
      ep.size4[2 * u] = tv[u]->size[0];
      ep.size4[2 * u + 1] = tv[u]->size[1];
      ep.max4[2 * u] = tv[u]->max_index[0];
      ep.max4[2 * u + 1] = tv[u]->max_index[1];
      ep.stride4[2 * u] = tv[u]->rgba ? 4 : 3;
      ep.stride4[2 * u + 1] = tv[u]->width * ep.stride4[2 * u];
      // Offsets are below 2^31 (a texture's size); a negative last_load (under 8 bytes of
      // texels) allows none of them.
      const std::ptrdiff_t last = std::clamp<std::ptrdiff_t>(tv[u]->last_load, std::numeric_limits<std::int32_t>::min(),
                                                             std::numeric_limits<std::int32_t>::max());
      for (int q = 0; q < 4; ++q) ep.last8[2 * q + u] = static_cast<std::int32_t>(last);
    }
    out.push_back(ep);
  }
  return out;
}

}  // namespace lfm::raster
