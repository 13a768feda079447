// Stage TileToImage: the factors of every light-field matrix (factor_light_field.h) quantized
// to 8 bits and packed into texture atlases, plus the pass plan that renders them: a Bundle
// (bundle.h). LFM paper (Chen et al. 2002), section 4 "Rendering" and figure 6.
//
// Surface atlases. Slot j of triangle t (vertex-centred: the matrix of vertex t[j]; triangle-
// centred: t's own) holds the rows of that matrix that belong to t: one value per texel of the
// normalized triangle (resampling.h layout), already weighted by the hat function. Its block is
// (S + 2) x (S + 2) texels: texel (i, j) of the normalized triangle is atlas texel
// (bx + i, by + j) where (bx, by) = Bundle::surface_blocks[t][j]; the block's other texels are
// filled so that bilinear filtering inside the triangle sees only the triangle's own values:
//  - i + j = S with i, j >= 1 (reached by bilinear filtering along the hypotenuse): the linear
//    extrapolation V(i-1, j) + V(i, j-1) - V(i-1, j-1), so bilinear filtering of a function
//    linear over the texel triangle reproduces it up to the hypotenuse (for NMF clamped at 0,
//    so that the bundle stays additive: slot 0's hat weight is 0 on the hypotenuse, and the
//    extrapolation can dip below it; measured cost with render_float: at most 0.38 LSB at the
//    default size classes);
//  - every other texel outside the triangle (the 1-texel gutter, the corner beyond): the value
//    of the nearest texel (clamp i, j to [0, S - 1], then lower the larger of the two until
//    i + j <= S - 1).
// Blocks are packed in shelves, sorted by S (largest first), then triangle, then slot; the
// atlas width is the smallest multiple of 4 at least sqrt(total block area) and the widest
// block. Every term's atlases use the same layout.
//
// View atlases. Owner o's view map (the used cells of its N x N grid, view_resampling.h; N is
// the owner's own with `--view-res auto`) is a tile of (N + 2) x (N + 2) texels at
// Bundle::view_tiles[o]: grid cell (i, j) is texel (tx + 1 + i, ty + 1 + j). The 1-texel border
// and the cells outside the unit disk hold the value of the nearest used cell (squared
// distance between cell centres, ties: lower cell index), so bilinear filtering near the
// disk's edge blends only real data. An owner without views has a zero tile (version 1) or
// none (version 2). Tiles of one size are laid out row by row, ceil(sqrt(owners)) per row;
// tiles of several sizes in shelves like the surface blocks (by rank, then size, then owner).
//
// Scales. For owner o, term k, channel c let a = max |surface column| and b = max |view column|.
// The product s_k * (G / 255) * (H / 255) of the stored bytes G, H must equal surface x view,
// where s_k in {1, 2, 4} is term k's RGB_SCALE (one per pass, so one per term): the surface
// column is stored multiplied by alpha = sqrt(b / (a s_k)) and the view column by
// beta = sqrt(a / (b s_k)). Both factors then peak at the same fraction sqrt(a b / s_k) of the
// byte range, which spends the two factors' 8 bits equally (the product's relative
// quantization error is the sum of the two factors'). s_k is the smallest of 1, 2, 4 with
// a b <= s_k for every owner and channel; when a b exceeds 4 the values above 1 are clipped
// (Bundle::clamped_values counts the clipped factor values: normalized-triangle texels and used
// view cells; Bundle::clamped_extrapolated the clipped hypotenuse extrapolations, which can
// leave [-1, 1] even where no factor value does; copied texels repeat a counted value).
//
// Signs. Each stored factor is split into its positive part max(v, 0) and negative part
// max(-v, 0), quantized separately: byte = round(255 clamp(part, 0, 1)) (round half up, in
// double). A part that is zero everywhere in a term is absent (no file, no passes). NMF factors
// have no negative parts.
//
// Pass plan. Pass 0 is the depth pre-pass. Then every term k (ascending), every slot j: the
// additive passes pos x pos and neg x neg (FUNC_ADD); then every term and slot again: the
// subtractive passes pos x neg and neg x pos (FUNC_REVERSE_SUBTRACT). Additions come first
// because the framebuffer clamps after every pass: the light field lies in [0, 1] and the
// positive products dominate it, so subtracting from a partial sum clamped at 0 would lose
// more than adding into one clamped at 1.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/resampling/resampling.h"
#include "ref/scene/frames.h"

#include <functional>
#include <vector>

namespace lfm {

inline constexpr std::array<int, 3> kRgbScales = {1, 2, 4};

struct TilingOptions {
  bool keep_float = true;  // keep Atlas::values (needed to write float atlases, --float)
  // Layout grain: every view tile and surface block takes a multiple of `align` texels per
  // side (the texels beyond it copy its last row and column), so that with 4 (and an atlas
  // padded to 4, compress.h) no BC1 block holds two owners' data. 1: packed tight.
  int align = 1;
  // Threads filling the atlases (raster/parallel.h); the atlases do not depend on it.
  int threads = 1;
  // Called once every term's surface atlases are filled, before any view atlas is made: from
  // then on the tiling reads only the factors' view columns, so a caller that owns the factors
  // may free their surface columns here (lfm process does: its peak memory, "Memory" in
  // ref/pipeline/README.md). The atlases do not depend on it.
  std::function<void()> surface_factors_done;
};

// Throws std::invalid_argument when the factors do not belong to the light field, and
// std::runtime_error when an atlas would exceed raster::kMaxTextureSize (naming the atlas and
// what to lower: --sizes or --view-res).
Bundle TileToImage(const ResampledLightField& lf, const VertexFrames& frames,
                   const LightFieldFactors& factors, const TilingOptions& options = {});

// Texel (i, j) of the (S + 2)^2 block, i, j in [-1, S]: which normalized-triangle texels give
// its value (the fill rule above). Returns the weights of up to three texel indices.
struct BlockTexelSource {
  int count = 0;
  std::array<int, 3> texel{0, 0, 0};
  std::array<float, 3> weight{0, 0, 0};
};
BlockTexelSource block_texel_source(int i, int j, int size);

// The nearest used cell of every texel of an (N + 2)^2 view tile (row-major, texel (u, v) of
// the tile at index v * (N + 2) + u), as a column index into used_view_cells(N).
std::vector<int> view_tile_sources(int resolution);

// The smallest RGB_SCALE with max_product <= scale (4 when none is).
int rgb_scale_for(double max_product);

}  // namespace lfm
