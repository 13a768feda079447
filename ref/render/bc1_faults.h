// The seeded BC1 decode faults of `lfm render --fault` and the kit's reference driver
// (render.h RenderFault bc1_*): the EXT_texture_compression_s3tc decode (raster/bc1.h
// ext_spec) broken in one way each, as a decoder is typically broken, so that a check of a
// renderer on compressed bundles is shown to catch it (ref/conform/SPEC.md "BC1 atlases").
// render.cpp decodes a faulted bundle's BC1 atlases here and hands the draw list RGB8 texels.
#pragma once

#include <cstdint>
#include <vector>

namespace lfm {

// render.h's RenderFault, named here without including render.h (which includes this file's
// users): is_bc1_fault and bc1_fault_of are defined in render.cpp.
enum class RenderFault;
enum class Bc1Fault { none, thirds_rounding, no_three_colour, blocks_transposed };
bool is_bc1_fault(RenderFault f);
Bc1Fault bc1_fault_of(RenderFault f);  // Bc1Fault::none for every other fault

// The texels (width * height * 3, row 0 at t = 0) of a width x height BC1 texture (sizes
// multiples of 4) decoded by the EXT formula with `fault`; Bc1Fault::none gives the formula
// itself, integer for integer raster::decode_bc1(..., Bc1Decode::ext_spec).
std::vector<std::uint8_t> faulty_bc1_texels(const std::uint8_t* blocks, int width, int height, Bc1Fault fault);

}  // namespace lfm
