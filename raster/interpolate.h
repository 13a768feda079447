// Attribute and depth interpolation at a fragment, for each Interpolation model.
//
// exact_double (the exact profile): screen-space barycentrics b_i = E_i / area2 from the
//   integer edge functions (exact), perspective-corrected in double,
//     lambda_i = (b_i / w_i) / sum_j (b_j / w_j)           (GL spec 14.6.1, eq. 14.9)
//   and mapped through the primitive's corner weights to the draw-list triangle's corners, so
//   every pass interpolates its own per-corner coordinates with the same weights. Depth is
//   screen-linear, z = sum_i b_i z_i (eq. 14.10), rounded to nearest on the 24-bit grid.
// plane_llvmpipe / plane_softpipe: float plane equations set up from the primitive's float
//   window positions, exactly as those drivers compute and evaluate them (see profile.h).
#pragma once

#include "raster/draw_list.h"
#include "raster/framebuffer.h"
#include "raster/primitive.h"
#include "raster/profile.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace lfm::raster {

// Perspective-correct weights of the draw-list triangle's three corners at one fragment.
struct CornerWeights {
  double l[3];
};

inline CornerWeights corner_weights(const Primitive& prim, const std::int64_t e[3]) {
  const double area = static_cast<double>(prim.area2);
  double q[3];
  for (int i = 0; i < 3; ++i)
    q[i] = (static_cast<double>(e[i]) / area) * static_cast<double>(prim.oow[i]);
  const double sum = q[0] + q[1] + q[2];
  CornerWeights out{{0, 0, 0}};
  for (int i = 0; i < 3; ++i) {
    const double li = q[i] / sum;
    for (int k = 0; k < 3; ++k) out.l[k] += li * prim.corner_weight[i][k];
  }
  return out;
}

// Round half to even for |x| < 2^51 without a library call: adding and subtracting 1.5 * 2^52
// leaves the nearest integer (IEEE round-to-nearest-even; no -ffast-math in this build).
inline double round_half_even(double x) {
  constexpr double kMagic = 6755399441055744.0;  // 1.5 * 2^52
  volatile double t = x + kMagic;  // volatile: keep the two roundings apart under any optimizer
  return t - kMagic;
}

inline std::uint32_t unorm24_from_double(double z) {
  if (!(z > 0.0)) return 0;  // also NaN
  if (z >= 1.0) return kDepthMax;
  const double scaled = round_half_even(z * static_cast<double>(kDepthMax));
  if (!(scaled > 0)) return 0;
  if (scaled >= static_cast<double>(kDepthMax)) return kDepthMax;
  return static_cast<std::uint32_t>(scaled);
}

// glClearDepth's value on the depth grid (util_pack_z: lrint(z * 0xffffff), 1.0 exactly max).
inline std::uint32_t depth_to_unorm(float z) { return unorm24_from_double(z); }

// Plane evaluation at pixel (px, py), in each driver's operation order.
inline float eval_llvmpipe(const Plane& p, int px, int py) {
  // lp_bld_interp.c attribs_update_simple: two llvm.fmuladd, fused on a CPU with FMA.
  return std::fma(p.dady, static_cast<float>(py), std::fma(p.dadx, static_cast<float>(px), p.a0));
}
inline float eval_softpipe(const Plane& p, int px, int py) {
  // tgsi_exec.c eval_linear_coef: at the 2x2 quad's even origin, then + dadx, + dady.
  float a = (p.a0 + p.dadx * static_cast<float>(px & ~1)) + p.dady * static_cast<float>(py & ~1);
  if (px & 1) a = a + p.dadx;
  if (py & 1) a = a + p.dady;
  return a;
}

// The plane through three per-vertex values given in the primitive's setup order.
inline Plane attribute_plane(const Profile& profile, const Primitive& prim, const float* a) {
  Plane out;
  const float* k = prim.k;
  if (profile.interpolation == Interpolation::plane_llvmpipe) {
    // lp_state_setup.c calc_coef4: k = x0c, y0c, dx20/area, dy20/area, dx01/area, dy01/area.
    const float da01 = a[0] - a[1], da20 = a[2] - a[0];
    out.dadx = da01 * k[3] - da20 * k[5];
    out.dady = da20 * k[4] - da01 * k[2];
    out.a0 = a[0] - (out.dadx * k[0] + out.dady * k[1]);
  } else {
    // sp_setup.c tri_linear_coeff on the y-sorted vertices: k = ebot.dx, ebot.dy, emaj.dx,
    // emaj.dy, 1/area, vmin.x - 0.5, vmin.y - 0.5.
    const float m0 = a[prim.sorted[0]], m1 = a[prim.sorted[1]], m2 = a[prim.sorted[2]];
    const float botda = m1 - m0, majda = m2 - m0;
    const float pa = k[1] * majda - botda * k[3];
    const float pb = k[2] * botda - majda * k[0];
    out.dadx = pa * k[4];
    out.dady = pb * k[4];
    out.a0 = m0 - (out.dadx * k[5] + out.dady * k[6]);
  }
  return out;
}

// A perspective-interpolated attribute's plane: of a_i * (1 / w_i) (llvmpipe
// apply_perspective_corr, softpipe tri_persp_coeff).
inline Plane perspective_plane(const Profile& profile, const Primitive& prim, const float* a) {
  const float m[3] = {a[0] * prim.oow[0], a[1] * prim.oow[1], a[2] * prim.oow[2]};
  return attribute_plane(profile, prim, m);
}

inline std::uint32_t fragment_depth(const Profile& profile, const Primitive& prim,
                                    const std::int64_t* e, int px, int py) {
  switch (profile.interpolation) {
    case Interpolation::exact_double: {
      const double z = (static_cast<double>(e[0]) * prim.zw[0] +
                        static_cast<double>(e[1]) * prim.zw[1] +
                        static_cast<double>(e[2]) * prim.zw[2]) /
                       static_cast<double>(prim.area2);
      return unorm24_from_double(z);
    }
    case Interpolation::plane_llvmpipe: {
      // lp_bld_depth.c: clamp to [0, 1], then cvtps2dq(z * 16777215.0f), round half to even.
      float z = eval_llvmpipe(prim.z_plane, px, py) + 0.0f;
      z = z < 0.0f ? 0.0f : (z > 1.0f ? 1.0f : z);
      if (std::isnan(z)) z = 0.0f;
      return static_cast<std::uint32_t>(std::lrint(z * static_cast<float>(kDepthMax)));
    }
    case Interpolation::plane_softpipe: {
      // sp_quad_depth_test.c convert_quad_depth: (unsigned)(z * scale), truncation. On x86-64
      // GCC converts through a 64-bit signed integer, so a negative product wraps to a large
      // value (no clamp: depth clamping is off), and the test then compares that value.
      const float v = eval_softpipe(prim.z_plane, px, py) * static_cast<float>(kDepthMax);
      if (std::isnan(v)) return 0;
      const float lim = 9.2e18f;  // keep the conversion defined
      const auto wide = static_cast<std::int64_t>(v < -lim ? -lim : (v > lim ? lim : v));
      return static_cast<std::uint32_t>(wide);
    }
  }
  return 0;
}

// The texture-coordinate planes of one primitive in one pass, for both texture units.
struct TexcoordPlanes {
  Plane s[2], t[2];
};

// A texture coordinate at a fragment, as the modelled implementation computes it.
struct FragmentTexcoord {
  double s, t;
};

inline FragmentTexcoord texcoord_exact(const CornerWeights& cw, const TexCoord corner[3]) {
  return {cw.l[0] * corner[0].s + cw.l[1] * corner[1].s + cw.l[2] * corner[2].s,
          cw.l[0] * corner[0].t + cw.l[1] * corner[1].t + cw.l[2] * corner[2].t};
}

// llvmpipe: attribute = plane(a/w) * (1 / plane(1/w)); then the projective lookup divides by
// q, itself interpolated from q = 1 the same way (nir_lower_tex lower_txp: s * frcp(q)).
inline FragmentTexcoord texcoord_llvmpipe(const Primitive& prim, const TexcoordPlanes& tp,
                                          int unit, int px, int py) {
  const float w = eval_llvmpipe(prim.w_plane, px, py);
  const float oow = 1.0f / w;
  const float s = eval_llvmpipe(tp.s[unit], px, py) * oow;
  const float t = eval_llvmpipe(tp.t[unit], px, py) * oow;
  const float q = w * oow;  // the plane of 1 * (1/w) is the w plane, bit for bit
  const float rq = 1.0f / q;
  return {s * rq, t * rq};
}

// softpipe: attribute = plane(a/w) / plane(1/w) per pixel of the quad; q = W / W = 1.
inline FragmentTexcoord texcoord_softpipe(const Primitive& prim, const TexcoordPlanes& tp,
                                          int unit, int px, int py) {
  const float w = eval_softpipe(prim.w_plane, px, py);
  const float s = eval_softpipe(tp.s[unit], px, py) / w;
  const float t = eval_softpipe(tp.t[unit], px, py) / w;
  const float q = w / w;
  return {s / q, t / q};
}

// Values of one per-corner attribute at a primitive's three vertices (setup order), with
// vertices created by clipping interpolated as Mesa's clipper does: out + t * (in - out).
inline void primitive_vertex_values(const Primitive& prim, const std::vector<ClipRecipe>& recipes,
                                    const float corner[3], float out[3]) {
  for (int i = 0; i < 3; ++i) {
    std::uint16_t v = prim.vertex[i];
    if (v < 3) {
      out[i] = corner[v];
      continue;
    }
    // Recipes only refer to earlier vertices: evaluate the chain up to v in order.
    float values[64];
    values[0] = corner[0];
    values[1] = corner[1];
    values[2] = corner[2];
    for (std::uint16_t r = 3; r <= v; ++r) {
      const ClipRecipe& c = recipes[prim.recipe_base + r - 3];
      values[r] = values[c.out] + c.t * (values[c.in] - values[c.out]);
    }
    out[i] = values[v];
  }
}

}  // namespace lfm::raster
