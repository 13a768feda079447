// BC1 (S3TC DXT1, GL_COMPRESSED_RGB_S3TC_DXT1_EXT, opaque) decoding, in each of the ways the
// implementations this project checks decode it.
//
// A BC1 texture of width x height texels is ceil(width / 4) * ceil(height / 4) blocks of 8
// bytes, block rows in t order (block row 0 holds texel rows 0-3, GL's upload order), blocks
// left to right within a row. A block is color0, color1 (RGB565, little-endian uint16: red in
// bits 11-15, green 5-10, blue 0-4) and 32 bits of 2-bit indices (little-endian), texel (i, j)
// of the block (i across, j in t) at bits 2 * (4 * j + i). Index 0 is color0, 1 is color1;
// when color0 > color1 (as unsigned integers) index 2 is 2/3 color0 + 1/3 color1 and index 3
// 1/3 color0 + 2/3 color1; otherwise (the 3-colour mode, equal endpoints included) index 2 is
// the midpoint and index 3 black. Texels of the last block row or column beyond the texture's
// size are padding: they are decoded and never sampled.
//
// The implementations differ in the 565-to-888 expansion and in the rounding of the 1/3, 2/3
// and 1/2 colours (raster/README.md "BC1 textures", each variant's source beside it below).
//
// Implements: decoding a block and a texture. Does not implement: encoding (ref/bundle,
// libsquish), sampling (the executors sample the decoded texels as rgb8, execute.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace lfm::raster {

enum class Bc1Decode : std::uint8_t {
  // EXT_texture_compression_s3tc: color0 and color1 are unpacked as UNSIGNED_SHORT_5_6_5, to
  // reals c / 31 and c / 63; the 1/3, 2/3 and 1/2 colours are real combinations of them; each
  // channel becomes 8 bits once, rounded to nearest (round(255 v); the spec leaves halves open,
  // this rule rounds them up: the midpoint of 5-bit values summing to 31 is 127.5 -> 128).
  ext_spec,
  // Mesa 22.3 util/format (src/util/format/texcompress_s3tc_tmp.h dxt135_decode_imageblock,
  // what softpipe's fetch calls): endpoints expanded by bit replication ((r << 3) | (r >> 2)),
  // then (2 c0 + c1) / 3, (c0 + 2 c1) / 3 and (c0 + c1) / 2 in integers, truncated.
  mesa_softpipe,
  // Mesa 22.3 gallivm (src/gallium/auxiliary/gallivm/lp_bld_format_s3tc.c, llvmpipe's
  // generated fetch): endpoints by bit replication; lp_build_lerp23 with d = c1 - c0 in 16 bits
  // and x = 85 * d: index 2 = c0 + (x >> 8), index 3 = c0 + ((x >> 7) & 255), logical shifts
  // of the 16-bit product and 8-bit wrapping adds; the midpoint by pavgb, (c0 + c1 + 1) >> 1
  // (the path with SSE2 and 4 texels at a time).
  mesa_llvmpipe,
  // SwiftShader (src/Device/BC_Decoder.cpp BC_color::decode): bit replication, (2 c0 + c1) / 3,
  // (c0 + 2 c1) / 3, (c0 + c1) >> 1 in integers (black, opaque, for index 3 in 3-colour mode).
  swiftshader,
  // NVIDIA GPUs, as rgbcx documents them (bc1_approx_mode cBC1NVidia, unpack_bc1_nv): red and
  // blue from the 5-bit values, ((2 r0 + r1) * 22) / 8 and ((r0 + r1) * 33) / 8; green from
  // the replicated 8-bit values, (256 g0 + d / 4 + 128 + 80 d) / 256 and
  // (256 g0 + d / 4 + 128 + 128 d) / 256 with d = g1 - g0 (C's truncating division).
  nvidia,
  // AMD GPUs, as rgbcx documents them (cBC1AMD, unpack_bc1_amd): replicated 8-bit endpoints,
  // (43 c0 + 21 c1 + 32) >> 6 and (c0 + c1 + 1) >> 1.
  amd,
};

// Bytes of the blocks of a width x height BC1 texture: ceil(width / 4) * ceil(height / 4) * 8.
inline std::size_t bc1_bytes(int width, int height) {
  return static_cast<std::size_t>((width + 3) / 4) * static_cast<std::size_t>((height + 3) / 4) * 8;
}

// The 16 texels of one block, texel (i, j) at rgb[4 * j + i].
void decode_bc1_block(const std::uint8_t block[8], Bc1Decode decode, std::uint8_t rgb[16][3]);

// A width x height texture's texels, width * height * 3 bytes, row 0 at t = 0 (as an rgb8
// texture holds them). `blocks` holds bc1_bytes(width, height) bytes.
std::vector<std::uint8_t> decode_bc1(const std::uint8_t* blocks, int width, int height,
                                     Bc1Decode decode);

// The value's name as profiles spell it ("ext_spec", ...), and every value in order.
const char* bc1_decode_name(Bc1Decode decode);
const std::vector<Bc1Decode>& all_bc1_decodes();
// Throws std::invalid_argument naming the known values if `name` is not one of them.
Bc1Decode parse_bc1_decode(std::string_view name);

}  // namespace lfm::raster
