#include "raster/plain_executor.h"

#include "raster/blend.h"
#include "raster/combine.h"
#include "raster/rasterize.h"
#include "raster/softpipe_tile_cache.h"
#include "raster/texture_sample.h"

#include <vector>

namespace lfm::raster {

namespace {

// Texture coordinate (s, t) of texture unit `unit` for fragment `f` of pass entry `k`.
void texcoord_at(const Frame& frame, const Pass& pass, std::size_t k, const Fragment& f, int unit,
                 double& s, double& t) {
  const Primitive& prim = frame.setup.primitives[f.prim];
  FragmentTexcoord tc{};
  if (frame.profile.interpolation == Interpolation::exact_double) {
    tc = texcoord_exact(f.cw, unit == 0 ? &pass.texcoord0[3 * k] : &pass.texcoord1[3 * k]);
  } else {
    const std::size_t pass_index = static_cast<std::size_t>(&pass - frame.list.passes.data());
    const TexcoordPlanes& tp =
        frame.planes[pass_index][frame.plane_first[pass_index][k] +
                                 (f.prim - frame.setup.first[prim.triangle])];
    tc = frame.profile.interpolation == Interpolation::plane_llvmpipe
             ? texcoord_llvmpipe(prim, tp, unit, f.px, f.py)
             : texcoord_softpipe(prim, tp, unit, f.px, f.py);
  }
  s = tc.s;
  t = tc.t;
}

// One texture unit's lookup, with the float texel the combine reads where the profile has one.
SampledTexel sample_unit(const Frame& frame, const Texture& tex, double s, double t) {
  SampledTexel out;
  if (frame.profile.addressing == TexelAddressing::float_weights) {
    out.q = sample_texture(tex, frame.profile, s, t, out.f);
  } else {
    out.q = sample_texture(tex, frame.profile, s, t);
    if (frame.profile.product == ProductRounding::float32)
      for (int c = 0; c < 4; ++c) out.f[c] = texel_to_float(out.q.rgba[c]);
  }
  return out;
}

}  // namespace

void setup_texcoord_planes(Frame& frame) {
  const DrawList& list = frame.list;
  frame.planes.resize(list.passes.size());
  frame.plane_first.resize(list.passes.size());
  for (std::size_t p = 0; p < list.passes.size(); ++p) {
    const Pass& pass = list.passes[p];
    auto& planes = frame.planes[p];
    auto& first = frame.plane_first[p];
    first.resize(pass.triangles.size());
    for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
      const std::uint32_t tri = pass.triangles[k];
      first[k] = static_cast<std::uint32_t>(planes.size());
      for (std::uint32_t q = frame.setup.first[tri]; q < frame.setup.first[tri + 1]; ++q) {
        const Primitive& prim = frame.setup.primitives[q];
        TexcoordPlanes tp;
        for (int unit = 0; unit < 2; ++unit) {
          const std::vector<TexCoord>& tc = unit == 0 ? pass.texcoord0 : pass.texcoord1;
          if (tc.size() < 3 * (k + 1)) continue;
          const float cs[3] = {tc[3 * k].s, tc[3 * k + 1].s, tc[3 * k + 2].s};
          const float ct[3] = {tc[3 * k].t, tc[3 * k + 1].t, tc[3 * k + 2].t};
          float vs[3], vt[3];
          primitive_vertex_values(prim, frame.setup.recipes, cs, vs);
          primitive_vertex_values(prim, frame.setup.recipes, ct, vt);
          tp.s[unit] = perspective_plane(frame.profile, prim, vs);
          tp.t[unit] = perspective_plane(frame.profile, prim, vt);
        }
        planes.push_back(tp);
      }
    }
  }
}

void shade(Frame& frame, const Pass& pass, std::size_t k, const Fragment& f) {
  double s, t;
  texcoord_at(frame, pass, k, f, 0, s, t);
  const SampledTexel t0 = sample_unit(frame, *frame.textures[pass.texture0], s, t);
  SampledTexel t1{{{255, 255, 255, 255}}, {1, 1, 1, 1}};
  if (pass.combine == Combine::modulate) {
    texcoord_at(frame, pass, k, f, 1, s, t);
    t1 = sample_unit(frame, *frame.textures[pass.texture1], s, t);
  }
  const FragmentColor color = combine(frame.profile, pass.combine, pass.rgb_scale, t0, t1);
  const std::size_t i = static_cast<std::size_t>(f.py) * frame.fb.width + f.px;
  if (frame.profile.blend == BlendArithmetic::float_buffer)
    blend_float(pass.blend, color, &frame.color_float[i * 4]);
  else if (frame.profile.blend == BlendArithmetic::half_float)
    blend_half(frame.profile, pass.blend, color, &frame.color_float[i * 4]);
  else
    blend(frame.profile, pass.blend, color, &frame.fb.color[i * 4]);
  std::uint8_t& n = frame.fb.writes[i];
  if (n < 255) ++n;
}

void run_pass(Frame& frame, const Pass& pass, int row0, int row1) {
  for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
    const std::uint32_t tri = pass.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      rasterize(frame.profile, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        // softpipe looks the colour tile up for every rasterized quad, also those the depth
        // test then kills (sp_quad_blend.c fetches the tile of a batch's first quad); measured:
        // touching only for passing fragments leaves whole tiles off by one.
        if (frame.tile_cache.emulated)
          touch_tile(frame.tile_cache, frame.profile, frame.color_float, frame.fb, px, py);
        if (pass.depth != DepthMode::off) {
          std::uint32_t& stored = frame.fb.depth[static_cast<std::size_t>(py) * frame.fb.width + px];
          if (!depth_test(pass.depth, fragment_depth(frame.profile, prim, e, px, py), stored)) return;
        }
        shade(frame, pass, k, make_fragment(frame, p, prim, px, py, e));
      });
    }
  }
}

void run_plain_band(Frame& frame, int row0, int row1) {
  for (const Pass& pass : frame.list.passes) run_pass(frame, pass, row0, row1);
}

}  // namespace lfm::raster
