// Draw-list files: a portable file format for raster::DrawList, so that another implementation
// (a GPU renderer's test harness, a script in another language) can render exactly the frames
// raster/ renders (`lfm export-draws` writes them, `lfm draw` renders one, `lfm glcheck --draws`
// pushes one through real OpenGL). The format is defined below, byte for byte; it depends on
// nothing of this machine (no native structs, no native byte order).
//
// FORMAT, version 1 (extension .drawlist)
//
// A text header, then a binary payload that starts on the byte after the header's last line.
//
// Header: ASCII lines, each ended by one LF (0x0A, no CR), tokens separated by one space
// (0x20), no other spaces. Exactly these ten lines, in this order:
//   lfm-drawlist 1          magic word and format version
//   framebuffer W H         framebuffer width and height in pixels (1..16384)
//   viewport X Y W H        glViewport(X, Y, W, H); depth range [0, 1]
//   clear_color R G B A     RGBA8 clear colour, 0..255 each
//   clear_depth D           depth clear value in [0, 1]
//   positions NP            number of clip-space positions
//   triangles NT            number of triangles
//   textures NX             number of textures
//   passes NS               number of passes
//   end
// Integers are decimal, without '+' and without leading zeros; only X and Y may have a '-'.
// Counts are at most 4294967295. D is a decimal number (optional fraction and exponent, as in
// C) read as the nearest IEEE binary32 value. Writers emit it with 9 significant digits, which
// is exact (every binary32 value has a 9-digit decimal that reads back to it) and leaves any
// reader exact, even one that reads a double and then rounds it to binary32 (Python's
// struct.pack('<f', float(text))): 9 digits lie far closer to the value than half a binary32
// step, so the double rounding cannot land on a tie.
//
// Payload: little-endian, packed (no padding, no alignment). Field types:
//   u8   one byte
//   u32  4 bytes, unsigned, least significant byte first
//   i32  4 bytes, two's complement, least significant byte first
//   f32  an IEEE 754 binary32 value: its 32-bit pattern stored as a u32 (so -0, infinities,
//        denormals and NaN payloads survive bit for bit)
// Sections follow one another in this order, each holding its count of records:
//   1. positions: NP records of 16 bytes
//        f32 x, f32 y, f32 z, f32 w          clip-space position
//   2. triangles: NT records of 12 bytes
//        u32 v0, u32 v1, u32 v2              indices into positions (< NP), corner order
//   3. textures: NX records
//        u32 width, u32 height               1..16384 each
//        u8 format                           0 = rgb8, 1 = rgba8 (C = 3 or 4 channels),
//                                            2 = bc1 (GL_COMPRESSED_RGB_S3TC_DXT1_EXT)
//        u8 filter                           0 = nearest, 1 = bilinear (clamp-to-edge, no mipmaps)
//        width * height * C bytes            texels: row 0 first, row 0 at t = 0 (the bottom
//                                            row, glTexImage2D's order), left to right,
//                                            channels interleaved R, G, B (, A)
//        or, for bc1, ceil(width / 4) * ceil(height / 4) * 8 bytes: blocks, block row 0
//                                            (texel rows 0-3) first, left to right, each
//                                            block as raster/bc1.h describes
//   4. passes: NS records, drawn in this order
//        u32 n                               number of triangles the pass draws
//        i32 texture0                        index into textures (< NX)
//        i32 texture1                        index into textures; read only when combine = 1
//                                            (otherwise any value, -1 by convention)
//        u8 combine                          0 = texture0 alone, 1 = texture0 x texture1 (MODULATE)
//        u8 rgb_scale                        1, 2 or 4 (RGB_SCALE; alpha is not scaled)
//        u8 blend                            0 = none, 1 = ONE/ONE FUNC_ADD,
//                                            2 = ONE/ONE FUNC_REVERSE_SUBTRACT (dst - src)
//        u8 depth                            0 = off, 1 = LESS with writes, 2 = EQUAL, no writes
//        u32 m0                              texcoord0 entries: must be 3 n
//        u32 m1                              texcoord1 entries: 3 n when combine = 1, otherwise
//                                            any (unused; 0 by convention)
//        n x u32                             indices into triangles (< NT), drawn in this order
//        m0 x (f32 s, f32 t)                 unit 0 coordinates, 3 per drawn triangle, in the
//                                            triangle's corner order; finite
//        m1 x (f32 s, f32 t)                 unit 1 coordinates, likewise
// The file ends right after the last pass: trailing bytes are an error.
// Semantics are those of raster/draw_list.h (raster/README.md "Draw lists"): window y up, framebuffer
// rows bottom first; a list in a file always satisfies raster::validate().
//
// Size of a file: header (about 120 bytes) + 16 NP + 12 NT + sum over textures of
// (10 + width height C) + sum over passes of (24 + 4 n + 8 m0 + 8 m1) bytes.
#pragma once

#include "raster/draw_list.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm::raster {

inline constexpr int kDrawListFormatVersion = 1;
inline constexpr const char* kDrawListMagic = "lfm-drawlist";
inline constexpr const char* kDrawListExtension = ".drawlist";

// The file's bytes. Throws std::invalid_argument with validate()'s message when the list is
// invalid: a file never holds a list that cannot be executed.
std::vector<std::uint8_t> encode_draw_list(const DrawList& list);

// Reads the bytes of a file. Checks every count against the bytes present before allocating,
// every enum and field, and the whole list with validate(); throws std::runtime_error naming
// `name_for_errors`, the header line or the section and element, and what is wrong (for
// example "x.drawlist: pass 3: texcoord0 has 12 entries, expected 18 (3 per triangle)").
// Never crashes on arbitrary bytes.
DrawList decode_draw_list(const std::uint8_t* data, std::size_t size,
                          const std::string& name_for_errors);

// Writes atomically: to a temporary name in the same folder, then renamed over `path`.
// Throws std::invalid_argument for an invalid list, std::runtime_error naming the path when the
// file cannot be written.
void write_draw_list(const DrawList& list, const std::string& path);

// Throws std::runtime_error naming the path when it cannot be read or is not a valid file.
DrawList read_draw_list(const std::string& path);

}  // namespace lfm::raster
