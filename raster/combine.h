// Texture combine (ARB_texture_env_combine, GL 1.3 spec 3.8.13): REPLACE with texture 0, or
// MODULATE texture0 x texture1, times RGB_SCALE on the colour channels, clamped to [0, 1].
//
// exact: one rounding of the ideal value, min(255, round(a * b * scale / 255)); alpha is not
//   scaled. round(x / 255) for integer x is (x + 127) / 255: 255 is odd, so no ties
//   (FACTS.md: checked over all 65,536 byte pairs).
// float32: (a * (1/255)) * (b * (1/255)) in float, times the scale; quantized by the blend.
#pragma once

#include "raster/draw_list.h"
#include "raster/profile.h"
#include "raster/texture_sample.h"

#include <algorithm>
#include <cstdint>

namespace lfm::raster {

struct FragmentColor {
  std::uint8_t q[4];  // 8-bit value (ProductRounding::exact)
  float f[4];         // float value in [0, 1] (ProductRounding::float32)
};

// A sampled texel: 8-bit, and as the float the shader sees (texel_to_float, or softpipe's
// float filter result).
struct SampledTexel {
  Texel q;
  float f[4];
};

inline std::uint32_t round_div255(std::uint32_t x) { return (x + 127) / 255; }

inline float saturate(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }  // NaN -> 0

inline FragmentColor combine(const Profile& profile, Combine mode, int rgb_scale,
                             const SampledTexel& t0, const SampledTexel& t1) {
  FragmentColor out{};
  if (profile.product == ProductRounding::exact) {
    for (int c = 0; c < 4; ++c) {
      const std::uint32_t scale = c < 3 ? static_cast<std::uint32_t>(rgb_scale) : 1u;
      const std::uint32_t v = mode == Combine::modulate
                                  ? round_div255(std::uint32_t{t0.q.rgba[c]} * t1.q.rgba[c] * scale)
                                  : std::uint32_t{t0.q.rgba[c]} * scale;
      out.q[c] = static_cast<std::uint8_t>(std::min<std::uint32_t>(v, 255));
    }
    return out;
  }
  // ff_fragment_shader.cpp: MODULATE is one fmul; a scale is a second fmul by
  // (s, s, s, 1) followed by a saturate; the fragment colour is then clamped to [0, 1].
  for (int c = 0; c < 4; ++c) {
    float v = t0.f[c];
    if (mode == Combine::modulate) v = v * t1.f[c];
    if (rgb_scale != 1) v = saturate(v * (c < 3 ? static_cast<float>(rgb_scale) : 1.0f));
    out.f[c] = saturate(v);
  }
  return out;
}

}  // namespace lfm::raster
