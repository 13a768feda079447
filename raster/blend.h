// Blending with source and destination factors ONE (GL spec 17.3.6): FUNC_ADD dst + src,
// FUNC_REVERSE_SUBTRACT dst - src, or no blending (src replaces dst).
//
// unorm8_saturate (exact, llvmpipe): the fragment colour is first quantized to 8 bits, then
//   the sum saturates at 255 and the difference at 0 (FACTS.md: equal to the float blend
//   equations followed by clamping, for every byte pair).
// float_clamp (softpipe): dst / 255 +- src in float, clamped to [0, 1], quantized once.
// float_buffer (softpipe's tiles) and half_float (an RGBA16F buffer): blend_float and
//   blend_half below, on the frame's float colour buffer.
#pragma once

#include "raster/combine.h"
#include "raster/half_float.h"
#include "raster/profile.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace lfm::raster {

inline std::uint8_t float_to_unorm8(const Profile& profile, float v) {
  if (!(v > 0.0f)) return 0;  // also NaN
  if (v >= 1.0f) return 255;
  if (profile.to_unorm8 == FloatToUnorm8::truncate_half)
    return static_cast<std::uint8_t>(static_cast<int>(v * 255.0f + 0.5f));
  return static_cast<std::uint8_t>(std::lrint(v * 255.0f));
}

inline void blend(const Profile& profile, Blend mode, const FragmentColor& src, std::uint8_t* dst) {
  const bool exact_src = profile.product == ProductRounding::exact;
  if (mode == Blend::none || profile.blend == BlendArithmetic::unorm8_saturate) {
    for (int c = 0; c < 4; ++c) {
      const int s = exact_src ? src.q[c] : float_to_unorm8(profile, src.f[c]);
      int v = s;
      if (mode == Blend::add) v = std::min(255, dst[c] + s);
      else if (mode == Blend::reverse_subtract) v = std::max(0, dst[c] - s);
      dst[c] = static_cast<std::uint8_t>(v);
    }
    return;
  }
  for (int c = 0; c < 4; ++c) {
    const float s = exact_src ? texel_to_float(src.q[c]) : src.f[c];
    const float d = texel_to_float(dst[c]);
    dst[c] = float_to_unorm8(profile, mode == Blend::add ? d + s : d - s);
  }
}

// BlendArithmetic::float_buffer: the destination stays float (softpipe sp_quad_blend.c:
// blend_single_add_one_one clamps src, adds, clamps; REVERSE_SUBTRACT likewise; no blending
// stores the clamped source).
inline void blend_float(Blend mode, const FragmentColor& src, float* dst) {
  for (int c = 0; c < 4; ++c) {
    const float s = saturate(src.f[c]);
    if (mode == Blend::none) dst[c] = s;
    else if (mode == Blend::add) dst[c] = saturate(s + dst[c]);
    else dst[c] = saturate(dst[c] - s);
  }
}

// BlendArithmetic::half_float: the destination holds binary16 values (as floats); nothing is
// clamped (a float colour buffer), every result is rounded to half.
inline void blend_half(const Profile& profile, Blend mode, const FragmentColor& src, float* dst) {
  const HalfRounding r = profile.to_half;
  for (int c = 0; c < 4; ++c) {
    const float s = src.f[c];
    if (mode == Blend::none) dst[c] = round_to_half(s, r);
    else if (mode == Blend::add) dst[c] = round_to_half(dst[c] + s, r);
    else dst[c] = round_to_half(dst[c] - s, r);
  }
}

}  // namespace lfm::raster
