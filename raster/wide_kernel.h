// The wide kernel: the fused executor's shading for the `wide` model's arithmetic (exact_double
// interpolation, softpipe's float_weights addressing and float filter, float32 products, an
// RGBA16F colour buffer: half_float blending). The same operations, in the same order, as
// texcoord_exact (interpolate.h), sample_texture's float_weights path (texture_sample.h:
// sample_bilinear_softpipe, texel_to_float), combine's float32 path (combine.h) and
// blend_half (blend.h), with the pass state resolved once per frame and a pixel's float colour
// kept in registers over all of its passes. Its results are those of the shared kernels bit for
// bit.
//
// Three implementations, chosen at run time (wide_kernel_isa): `portable` calls the shared
// kernels themselves (the reference the others are tested against); `sse2` filters a pass's
// two lookups in 4-float lanes (SSE lanes round exactly as scalar float operations do; the
// build has no -ffast-math and no FMA, so every multiply and add rounds on its own) and rounds
// to half with float_to_half lane by lane; `f16c` is the same code compiled for AVX2 CPUs with
// F16C, whose vcvtps2ph rounds 4 lanes to half as float_to_half does (both rounding modes;
// tests/raster_half_float_test.cpp compares them over 16.7 million floats).
// LFM_RASTER_ISA=portable or =sse2 forces the others (tests/CMakeLists.txt runs the executor
// test each way).
//
// Implements (this header, wide_kernel.cpp, wide_kernel_sse2.cpp, wide_kernel_f16c.cpp): when
// the kernel applies, the passes as it reads them, and the shading of a pixel's active passes.
// Does not implement: the band driver (fused_executor.cpp), setup, coverage, depth or the
// winner of a pixel.
#pragma once

#include "raster/draw_list.h"
#include "raster/exact_kernel.h"
#include "raster/interpolate.h"
#include "raster/profile.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lfm::raster {

// The wide kernel needs these profile fields; every other field only matters for setup,
// coverage, depth and the read-back, which the kernel leaves to the shared code.
bool wide_kernel_applies(const Profile& p);

enum class WideIsa : std::uint8_t { portable, sse2, f16c };

// The best implementation this CPU runs, unless LFM_RASTER_ISA says `portable` or `sse2`.
WideIsa wide_kernel_isa();

// One pass as the wide kernel reads it.
struct WidePass {
  const Texture* tex[2] = {nullptr, nullptr};  // texture 1 only for MODULATE
  TexView view[2];
  const TexCoord* tc[2] = {nullptr, nullptr};  // texcoord0, texcoord1: three per entry
  Combine combine = Combine::texture0;
  int rgb_scale = 1;
  Blend blend = Blend::none;
  // (width0, height0, width1, height1) as floats, as sample_bilinear_softpipe multiplies by
  // them, and the same as integers.
  float size4[4] = {0, 0, 0, 0};
  std::int32_t isize4[4] = {0, 0, 0, 0};
  // For the f16c path's vector addressing: the largest indices (width0 - 1, height0 - 1, ...),
  // (bytes per texel, bytes per row) of each unit, and the last byte offset of each unit from
  // which 4 bytes can be loaded, four times for unit 0 then four times for unit 1 (the lanes
  // of the offsets it is compared with).
  std::int32_t max4[4] = {0, 0, 0, 0};
  std::int32_t stride4[4] = {0, 0, 0, 0};
  std::int32_t last8[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  bool bilinear_pair = false;  // MODULATE with both units bilinear: the f16c path's vector pass
  // Unit u's addressing is lookup share[u] (2q + v: unit v of pass q) of the same pixel's
  // (link_shared_wide): the same texel offsets and weights, made once; -1: its own.
  int share[2] = {-1, -1};
};

// The passes of `list` as the wide kernel reads them, sampling `textures` (Frame::textures).
std::vector<WidePass> wide_passes(const DrawList& list, const std::vector<const Texture*>& textures);

// Finds, for the f16c path, the bilinear MODULATE passes whose units repeat the addresses of
// earlier units (shared_address_sources: a texture of the same layout, the same texture
// coordinates wherever the pass draws; pass 0 a source only where it is shaded with the others,
// Blend::none) and links them (WidePass::share). Returns whether any unit shares.
bool link_shared_wide(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                      std::vector<WidePass>& passes);

// What one frame's wide shading needs.
struct WideShading {
  const WidePass* passes = nullptr;
  std::size_t npass = 0;
  const Profile* profile = nullptr;
  WideIsa isa = WideIsa::portable;
  bool shares = false;  // some unit shares another's addressing (link_shared_wide)
};

// Shades every active pass p (act[p] != 0) of one pixel, at entry entry[p] with corner
// weights `cw`, in pass order, into the pixel's float colour `dst` (binary16 values, as the
// frame's colour_float holds them). Returns the writes of passes after pass 0.
unsigned shade_pixel_wide(const WideShading& w, const std::uint8_t* act, const std::size_t* entry,
                          const CornerWeights& cw, float* dst);

// The implementations shade_pixel_wide dispatches to (wide_kernel.cpp, wide_kernel_f16c.cpp).
unsigned shade_pixel_wide_portable(const WideShading& w, const std::uint8_t* act, const std::size_t* entry,
                                   const CornerWeights& cw, float* dst);
unsigned shade_pixel_wide_sse2(const WideShading& w, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst);
unsigned shade_pixel_wide_f16c(const WideShading& w, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst);

}  // namespace lfm::raster
