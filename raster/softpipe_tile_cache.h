// softpipe's colour tile cache (sp_tile_cache.c), emulated for BlendArithmetic::float_buffer.
// softpipe blends into float tiles of float_tile_size x float_tile_size pixels kept in a cache
// of float_tile_slots slots, tile (x, y) in slot (x + float_tile_row_stride * y) %
// float_tile_slots (sp_tile_cache.h: TILE_SIZE 64, NUM_ENTRIES 50, stride 5). When two tiles
// of the framebuffer share a slot, touching one evicts the other: the evicted tile is stored
// as 8-bit values (to_unorm8) and later reloaded from them, so its colour is rounded mid-frame.
// In raster/, "tile" means only this cache tile; threads split the frame into bands (bands.h).
//
// Implements: the slot mapping; the lookup of sp_find_cached_tile (write the slot's tile back
// as 8 bits, load the new one from 8 bits, or with the float clear colour if it was never
// loaded); the flush of every cached tile when the frame is read back (glFinish). Does not
// implement: anything when no two tiles share a slot (nothing is evicted, the colour stays
// float until read back, and execute.cpp converts the float buffer once); when a tile is
// touched (the plain executor touches it for every rasterized fragment, see run_pass); the
// thread order (the caller runs the whole frame as one band while the cache is emulated).
#pragma once

#include "raster/framebuffer.h"
#include "raster/profile.h"

#include <cstdint>
#include <vector>

namespace lfm::raster {

// Where a tile's colour is: never loaded (still the float clear colour), in its cache slot as
// float, or stored in the framebuffer as 8-bit values.
enum class TileState : std::uint8_t { clear, cached, stored };

struct SoftpipeTileCache {
  bool emulated = false;  // two tiles of the framebuffer share a slot
  int tiles_x = 0;        // tiles per framebuffer row
  std::vector<TileState> state;  // per tile, row by row
  std::vector<int> slot_tile;    // tile held by each cache slot, -1 for none
};

// True when two tiles of a width x height framebuffer map to the same cache slot.
bool tiles_conflict(const Profile& p, int width, int height);

// The cache for a width x height frame under `p`: emulated (every tile clear, every slot
// empty) when `p` blends into a float buffer and two of its tiles share a slot, else unused.
SoftpipeTileCache make_softpipe_tile_cache(const Profile& p, int width, int height);

// Writes tile `tile` back as 8-bit values (fb.color from color_float) and marks it stored.
void write_back_tile(SoftpipeTileCache& cache, const Profile& p, const std::vector<float>& color_float,
                     Framebuffer& fb, int tile);

// Moves the colour tile holding (px, py) into softpipe's cache (sp_tile_cache.c
// sp_find_cached_tile): the tile in its slot is written back as 8-bit values, and the new
// tile is read from 8-bit values, or set to the float clear colour if it was never loaded.
void touch_tile(SoftpipeTileCache& cache, const Profile& p, std::vector<float>& color_float,
                Framebuffer& fb, int px, int py);

// glFinish flushes the cache: every cached tile is written back.
void flush_tile_cache(SoftpipeTileCache& cache, const Profile& p, const std::vector<float>& color_float,
                      Framebuffer& fb);

}  // namespace lfm::raster
