// The plain executor: a draw list pass by pass over one band of rows, exactly as a GL driver
// executes it. For every pass, its entries in submission order; for every primitive of an
// entry's triangle, its covered pixels in scanline order (rasterize.h); at each, softpipe's
// tile lookup where emulated (softpipe_tile_cache.h), the pass's depth test (GL spec 17.3.4),
// then shade: texture coordinates (interpolate.h), sampling (texture_sample.h), the combine
// (combine.h) and the blend into the framebuffer (blend.h), under any profile.
//
// Implements: the pass loop, the depth test, and shade, the per-fragment pipeline under any
// profile. The fused executor (fused_executor.h) calls shade where its exact kernel does not
// apply, and run_pass for the later passes of a band with a depth tie. Does not implement:
// setup (setup.h), the band split and threads (bands.h), or reading back softpipe's float
// colour buffer (execute.cpp).
#pragma once

#include "raster/draw_list.h"
#include "raster/frame.h"
#include "raster/interpolate.h"
#include "raster/primitive.h"
#include "raster/profile.h"

#include <cstddef>
#include <cstdint>

namespace lfm::raster {

// The depth test of GL spec 17.3.4 for the three modes a pass can name.
inline bool depth_test(DepthMode mode, std::uint32_t z, std::uint32_t& stored) {
  switch (mode) {
    case DepthMode::off: return true;
    case DepthMode::less_write:
      if (z < stored) {
        stored = z;
        return true;
      }
      return false;
    case DepthMode::equal: return z == stored;
  }
  return false;
}

// The fragment of primitive `p` (`prim`) at (px, py), `e` its edge values there (null for
// scanline coverage).
inline Fragment make_fragment(const Frame& frame, std::uint32_t p, const Primitive& prim, int px, int py,
                              const std::int64_t* e) {
  Fragment f{px, py, p, {{0, 0, 0}}};
  // exact_double implies edge_functions coverage (check_profile), so e is never null here.
  if (frame.profile.interpolation == Interpolation::exact_double && e) f.cw = corner_weights(prim, e);
  return f;
}

// Plane interpolation: sets up frame.planes and frame.plane_first, the texture-coordinate
// planes of every primitive in every pass, which shade reads (not needed for exact_double).
void setup_texcoord_planes(Frame& frame);

// Shades one fragment of pass entry `k` and blends it into the framebuffer.
void shade(Frame& frame, const Pass& pass, std::size_t k, const Fragment& f);

// One pass over rows [row0, row1], exactly as a GL driver executes it.
void run_pass(Frame& frame, const Pass& pass, int row0, int row1);

// Every pass of the draw list over rows [row0, row1], in order.
void run_plain_band(Frame& frame, int row0, int row1);

}  // namespace lfm::raster
