// An LFM-like frame for `lfm bench raster`: a closed mesh of a few thousand small triangles
// seen in perspective, drawn in 9 product passes (surface map x view map, both bilinear RGB8)
// with ONE/ONE additive blending: pass 0 resolves depth (LESS, writes), passes 1..8 are EQUAL,
// as LFM renders 3 vertex slots x 3 terms. Every triangle corner has its own coordinates in
// each pass, as in LFM's atlases.
#pragma once

#include "raster/draw_list.h"

#include <cstdint>

namespace lfm::bench {

// `size` x `size` pixels; about `triangles` triangles (a deformed sphere, lat-long grid).
raster::DrawList lfm_like_frame(int size, int triangles, int passes = 9, std::uint64_t seed = 1);

}  // namespace lfm::bench
