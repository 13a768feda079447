// The seeded BC1 decode faults of `lfm render --fault` and the kit's reference driver
// (render.h RenderFault bc1_*): the EXT_texture_compression_s3tc decode (raster/bc1.h
// ext_spec) broken in one way each, as a decoder is typically broken, so that a check of a
// renderer on compressed bundles is shown to catch it (ref/conform/SPEC.md "BC1 atlases").
// render.cpp decodes a faulted bundle's BC1 atlases here and hands the draw list RGB8 texels.
#pragma once

#include "ref/render/render.h"

#include <cstdint>
#include <vector>

namespace lfm {

inline bool is_bc1_fault(RenderFault f) {
  return f == RenderFault::bc1_thirds_rounding || f == RenderFault::bc1_no_three_colour ||
         f == RenderFault::bc1_blocks_transposed;
}

// The texels (width * height * 3, row 0 at t = 0) of a width x height BC1 texture (sizes
// multiples of 4) decoded by the EXT formula with `fault`; RenderFault::none gives the
// formula itself, integer for integer raster::decode_bc1(..., Bc1Decode::ext_spec).
std::vector<std::uint8_t> faulty_bc1_texels(const std::uint8_t* blocks, int width, int height, RenderFault fault);

}  // namespace lfm
