// Texture sampling: nearest and bilinear, clamp-to-edge, RGB8/RGBA8 (GL spec 8.14, 8.15).
//
// fixed_point_double addressing (exact profile; D3D11's 8 subtexel bits):
//   nearest:  i = floor(s * size), clamped to [0, size - 1]
//   bilinear: u = s * size - 1/2 rounded to nearest on a grid of 2^texcoord_frac_bits;
//             i0 = floor(u), i1 = i0 + 1, each clamped; the fraction's top
//             bilinear_weight_bits bits are the weight. exact_sum then rounds the weighted
//             sum of the four texels once.
#pragma once

#include "raster/draw_list.h"
#include "raster/profile.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace lfm::raster {

// Texture coordinates beyond this magnitude sample the same edge texels; clamping first keeps
// the fixed-point conversion in range.
inline constexpr double kTexcoordClamp = 1 << 20;

struct Texel {
  std::uint8_t rgba[4];
};

inline Texel fetch_texel(const Texture& tex, int i, int j) {
  const int c = tex.channels();
  const std::uint8_t* p = tex.texels.data() + (static_cast<std::size_t>(j) * tex.width + i) * c;
  return Texel{{p[0], p[1], p[2], c == 4 ? p[3] : std::uint8_t{255}}};
}

// floor(x) as an integer, for |x| < 2^62 (std::floor is a library call on baseline x86-64).
inline std::int64_t floor_to_int(double x) {
  const auto i = static_cast<std::int64_t>(x);
  return i - static_cast<std::int64_t>(x < static_cast<double>(i));
}

inline int clamp_index(std::int64_t i, int size) {
  return static_cast<int>(std::clamp<std::int64_t>(i, 0, size - 1));
}

inline int nearest_index(double s, int size) {
  const double u = std::clamp(s, -kTexcoordClamp, kTexcoordClamp) * size;
  return clamp_index(floor_to_int(u), size);
}

// Fixed-point texel coordinate with `frac_bits` fractional bits for the bilinear footprint.
inline std::int64_t bilinear_fixed(double s, int size, int frac_bits) {
  const double u = std::clamp(s, -kTexcoordClamp, kTexcoordClamp) * size - 0.5;
  // Scaling by 2^frac_bits is exact; floor(x + 1/2) rounds half up.
  return floor_to_int(u * static_cast<double>(std::int64_t{1} << frac_bits) + 0.5);
}

inline float texel_to_float(std::uint8_t v) {
  // util_format / lp_build_unsigned_norm_to_float: v * (1.0f / 255), one multiply
  // (0x3B808081); not v / 255.0f, which differs for 126 of the 256 values.
  return static_cast<float>(v) * (1.0f / 255.0f);
}

// softpipe's float footprint (sp_tex_sample.c img_filter_2d_linear, wrap_linear_clamp_to_edge).
inline void sample_bilinear_softpipe(const Texture& tex, float s, float t, float out[4]) {
  auto wrap = [](float coord, int size, int& i0, int& i1, float& w) {
    float u = coord * static_cast<float>(size);
    u = u < 0.0f ? 0.0f : (u > static_cast<float>(size) ? static_cast<float>(size) : u);
    u = u - 0.5f;
    const float fl = std::floor(u);
    i0 = static_cast<int>(fl);
    i1 = i0 + 1;
    if (i0 < 0) i0 = 0;
    if (i1 >= size) i1 = size - 1;
    w = u - fl;
  };
  int x0, x1, y0, y1;
  float xw, yw;
  wrap(std::isnan(s) ? 0.0f : s, tex.width, x0, x1, xw);
  wrap(std::isnan(t) ? 0.0f : t, tex.height, y0, y1, yw);
  const Texel t0 = fetch_texel(tex, x0, y0), t1 = fetch_texel(tex, x1, y0);
  const Texel t2 = fetch_texel(tex, x0, y1), t3 = fetch_texel(tex, x1, y1);
  for (int c = 0; c < 4; ++c) {
    const float a = texel_to_float(t0.rgba[c]), b = texel_to_float(t1.rgba[c]);
    const float d = texel_to_float(t2.rgba[c]), e = texel_to_float(t3.rgba[c]);
    const float r0 = a + xw * (b - a), r1 = d + xw * (e - d);
    out[c] = r0 + yw * (r1 - r0);
  }
}

inline int nearest_index_float(float s, int size) {
  const float u = s * static_cast<float>(size);
  if (!(u >= 0.0f)) return 0;  // also NaN
  if (u >= static_cast<float>(size)) return size - 1;
  return clamp_index(static_cast<std::int64_t>(std::floor(u)), size);
}

// llvmpipe's fixed-point coordinate: rint(s * (float)(size * 256)) - 128, in 8.8 fixed point.
inline std::int64_t bilinear_fixed_float(float s, int size) {
  const float u = s * static_cast<float>(size * 256);
  const float lim = 1u << 30;
  const float c = std::isnan(u) ? 0.0f : (u < -lim ? -lim : (u > lim ? lim : u));
  return std::lrint(c) - 128;
}

// Samples a texture. The result is 8-bit for fixed-point addressing; softpipe's float
// addressing fills `out_float` instead (and returns the texel rounded, for inspection only).
inline Texel sample_texture(const Texture& tex, const Profile& profile, double s, double t,
                            float* out_float = nullptr) {
  if (profile.addressing == TexelAddressing::float_weights) {
    float f[4];
    if (tex.filter == Filter::nearest) {
      const Texel x = fetch_texel(tex, nearest_index_float(static_cast<float>(s), tex.width),
                                  nearest_index_float(static_cast<float>(t), tex.height));
      for (int c = 0; c < 4; ++c) f[c] = texel_to_float(x.rgba[c]);
    } else {
      sample_bilinear_softpipe(tex, static_cast<float>(s), static_cast<float>(t), f);
    }
    Texel r;
    for (int c = 0; c < 4; ++c) {
      if (out_float) out_float[c] = f[c];
      r.rgba[c] = static_cast<std::uint8_t>(std::lrint(std::clamp(f[c], 0.0f, 1.0f) * 255.0f));
    }
    return r;
  }
  const bool in_float = profile.addressing == TexelAddressing::fixed_point_float;
  if (tex.filter == Filter::nearest) {
    if (in_float)
      return fetch_texel(tex, nearest_index_float(static_cast<float>(s), tex.width),
                         nearest_index_float(static_cast<float>(t), tex.height));
    return fetch_texel(tex, nearest_index(s, tex.width), nearest_index(t, tex.height));
  }
  const int f = in_float ? 8 : profile.texcoord_frac_bits;
  const int n = profile.bilinear_weight_bits;
  const std::int64_t U = in_float ? bilinear_fixed_float(static_cast<float>(s), tex.width)
                                  : bilinear_fixed(s, tex.width, f);
  const std::int64_t V = in_float ? bilinear_fixed_float(static_cast<float>(t), tex.height)
                                  : bilinear_fixed(t, tex.height, f);
  const std::int64_t iu = U >> f, iv = V >> f;  // arithmetic shift: floor
  const int wu = static_cast<int>((U & ((std::int64_t{1} << f) - 1)) >> (f - n));
  const int wv = static_cast<int>((V & ((std::int64_t{1} << f) - 1)) >> (f - n));
  const int i0 = clamp_index(iu, tex.width), i1 = clamp_index(iu + 1, tex.width);
  const int j0 = clamp_index(iv, tex.height), j1 = clamp_index(iv + 1, tex.height);
  const Texel t00 = fetch_texel(tex, i0, j0), t10 = fetch_texel(tex, i1, j0);
  const Texel t01 = fetch_texel(tex, i0, j1), t11 = fetch_texel(tex, i1, j1);
  const int one = 1 << n;
  Texel out;
  if (profile.bilinear == BilinearBlend::lerp_llvmpipe) {
    // Two 1D lerps in integers, each rounded: a + (((b - a) * w + 2^(n-1)) >> n).
    auto lerp = [n](int a, int b, int w) { return a + (((b - a) * w + (1 << (n - 1))) >> n); };
    for (int c = 0; c < 4; ++c) {
      const int r0 = lerp(t00.rgba[c], t10.rgba[c], wu);
      const int r1 = lerp(t01.rgba[c], t11.rgba[c], wu);
      out.rgba[c] = static_cast<std::uint8_t>(lerp(r0, r1, wv));
    }
    return out;
  }
  // In 64 bits: with 12 weight bits the four weights sum to 2^24 and 255 x 2^24 exceeds int.
  const std::int64_t w00 = std::int64_t{one - wu} * (one - wv), w10 = std::int64_t{wu} * (one - wv);
  const std::int64_t w01 = std::int64_t{one - wu} * wv, w11 = std::int64_t{wu} * wv;
  const std::int64_t half = std::int64_t{1} << (2 * n - 1);
  for (int c = 0; c < 4; ++c)
    out.rgba[c] = static_cast<std::uint8_t>(
        (t00.rgba[c] * w00 + t10.rgba[c] * w10 + t01.rgba[c] * w01 + t11.rgba[c] * w11 + half) >>
        (2 * n));
  return out;
}

}  // namespace lfm::raster
