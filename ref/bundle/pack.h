// Packed atlases (`--compress pack`): each atlas coded by what the bundle's layout already
// says about it, instead of as a generic image. A PNG codes every texel of a surface block's
// (S + 2)^2 texels, but only the normalized triangle's S (S + 1) / 2 texels are data: the
// gutter and the corner beyond are copies (tiling.h), the hypotenuse an extrapolation of its
// neighbours; a view tile's border and the cells outside the unit disk are copies of used
// cells. A packed atlas codes the data texels, each predicted from its neighbours inside its
// own triangle or disk, with an adaptive binary range coder (range_coder.h), and the decoder
// makes the rest: the hypotenuse texels by the extrapolation in integers (pack_derive), the
// others by the tiling's copy rule. The texels are quant's (compress.h: each term's bytes
// rounded to multiples of its step), and the coder codes the multiples themselves (byte /
// step), so a step of 16 costs what 16 levels cost.
//
// What pack changes: only the hypotenuse texels. The tiling extrapolates the float factor
// and then quantizes it; pack extrapolates the signed levels (the positive part's minus the
// negative part's) and splits the result into the two parts as the tiling does. Coding the
// tiling's hypotenuse texels instead would be most of the first term's negative surface
// atlas, whose other texels are nearly all 0, for texels that bilinear filtering reaches only
// within half a texel of a hypotenuse. Extrapolating each part on its own, clamped at 0,
// would bias slot 0's hypotenuse upward (its hat weight is 0 there, so its extrapolations
// straddle 0). The measured cost of the signed rule: ref/studies/SWEEP.md "Compression"
// (pack rows beside quant rows of the same steps: 0.000-0.005 dB).
//
// The file (NAME.lfmp; ref/bundle/README.md "Packed atlases" is the specification):
//   magic "LFMPAK1\n" (8 bytes), then little-endian uint32: width, height, kind (0 surface,
//   1 view), term, step, flags (below), payload bytes, the payload's CRC-32 (zlib's crc32,
//   the PNG and gzip polynomial); then the payload: the range coder's bytes.
// The coded texels, in order ("sites", pack_layout):
//   surface atlas of term k: every triangle t ascending, slot j ascending, whose slot owner
//   has a rank above k: texels (i, j') of its normalized triangle, rows j' = 0 .. S - 1, i =
//   0 .. S - 1 - j' (kind triangle);
//   view atlas of term k: every owner o ascending with a rank above k: its used cells in
//   cell order (view_resampling.h used_view_cells; kind view).
// Each site's three channels R, G, B in turn: the level L = byte / step is predicted
// (pack_predict) and the difference coded (pack.cpp: zero flag, sign, Exp-Golomb magnitude,
// each bit with its own adaptive probability chosen by the site's kind, the channel and the
// neighbours' activity). Then every hypotenuse texel is derived and every other texel of a
// block or tile copied (pack_derive); outside every block and tile a texel is 0.
#pragma once

#include "ref/bundle/bundle.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

inline constexpr char kPackMagic[9] = "LFMPAK1\n";
inline constexpr int kPackHeaderBytes = 8 + 8 * 4;
// The header's flags (pack.cpp code_sites): bit 0, the smooth prediction (pack_predict_smooth
// instead of pack_predict). The encoder codes the atlas both ways and keeps the smaller file
// (without, on a tie): on the bunny only the first term's positive surface atlas codes
// smaller with it, the others' texels being noisier (ref/bundle/README.md "Packed atlases").
inline constexpr std::uint32_t kPackSmoothPrediction = 1, kPackFlags = 1;

enum class PackSiteKind : std::uint8_t { triangle = 0, view = 1 };

// A coded texel: its atlas texel index (y * width + x) and its neighbours' (-1: none): the
// left (i - 1), upper (j - 1) and upper-left texels, and the second to the left (i - 2) and
// above (j - 2), when they are data texels of the same block or tile (coded before it).
struct PackSite {
  std::uint32_t at = 0;
  std::int32_t a = -1, b = -1, c = -1;
  std::int32_t a2 = -1, b2 = -1;  // (i - 2, j'), (i, j' - 2) when data texels
  PackSiteKind kind = PackSiteKind::triangle;
};

// A hypotenuse texel (i, j'), i + j' = S, and the three it extrapolates: (i - 1, j'),
// (i, j' - 1) and (i - 1, j' - 1), as tiling.h's rule reads them.
struct PackExtrapolation {
  std::uint32_t at = 0, a = 0, b = 0, c = 0;
};

// The coded texels of term k's surface (surface true) or view atlas, in coding order, the
// hypotenuse texels derived from them, and the copies that complete the atlas: pairs
// {texel, source texel}, each source a coded texel.
struct PackLayout {
  int width = 0, height = 0;
  std::vector<PackSite> sites;
  std::vector<PackExtrapolation> extrapolations;
  std::vector<std::array<std::uint32_t, 2>> copies;
};
PackLayout pack_layout(const Bundle& b, int term, bool surface);

// The texels the decoder makes after the sites, in the positive and negative parts of one
// atlas (either null when the part is absent): at every extrapolation the signed level
// (positive part's byte / step minus the negative part's) a + b - c = v, the positive part
// min(max(v, 0), 255 / step) times the step and the negative part min(max(-v, 0), 255 /
// step) times the step, as the tiling splits a signed value; then every copy in each part.
// The encoder applies it to quant's texels first (compress.h pack_bundle_atlases), so that
// the files decode to the atlases they code.
void pack_derive(const PackLayout& layout, int step, std::uint8_t* pos, std::uint8_t* neg);

// The level predicted for a site from its neighbours' levels: with all three neighbours the
// median edge detector of LOCO-I (JPEG-LS, ITU-T T.87 section 4.3.1): min(a, b) if c >=
// max(a, b), max(a, b) if c <= min(a, b), else a + b - c; with a and b only, (a + b) / 2
// rounded down; with one, it; with none, `dc`: the level of the last site without
// neighbours (the channel's), 0 for the first.
int pack_predict(int a, int b, int c, bool has_a, bool has_b, bool has_c, int dc);
// The smooth prediction (flag kPackSmoothPrediction), for data that varies smoothly (the
// first term's surface maps): with a, b and c the plane a + b - c; with a only (the first
// row) and a2 = the level at (i - 2, j') present (>= 0), the line 2a - a2; with b only and b2
// at (i, j' - 2), 2b - b2; each clamped to [0, max_level]; otherwise pack_predict.
int pack_predict_smooth(int a, int b, int c, bool has_a, bool has_b, bool has_c, int a2, int b2, int dc,
                        int max_level);

// The .lfmp file of atlas `a` (term `term`, its site texels multiples of `step`), laid out as
// `layout` (pack_layout of its bundle, term and kind). Throws std::logic_error when the atlas
// is not the layout's size or a site texel is not a multiple of the step.
std::string pack_atlas_bytes(const PackLayout& layout, int term, bool surface, const Atlas& a, int step);
// Decodes a .lfmp file read from `file` into the site texels of the atlas laid out as `layout`
// (term `term`, surface or view), every other texel 0 (pack_derive completes the pair): every
// header field is checked against the manifest's (the layout's width and height, kind, term,
// step), the payload's size against the file's and its CRC-32 before anything is decoded; a
// payload that decodes past its end or out of range is refused. Errors name `file`.
std::vector<std::uint8_t> unpack_atlas(const PackLayout& layout, int term, bool surface, int step,
                                       const std::string& bytes, const std::string& file);

}  // namespace lfm
