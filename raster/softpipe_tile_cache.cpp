#include "raster/softpipe_tile_cache.h"

#include "raster/blend.h"
#include "raster/texture_sample.h"

#include <algorithm>
#include <cstddef>

namespace lfm::raster {

namespace {

// Calls pixel(i) for every pixel of `tile` inside the framebuffer, i its first colour byte.
template <typename Pixel>
void for_tile_pixels(const SoftpipeTileCache& cache, const Profile& p, const Framebuffer& fb,
                     int tile, Pixel&& pixel) {
  const int size = p.float_tile_size;
  const int x0 = (tile % cache.tiles_x) * size, y0 = (tile / cache.tiles_x) * size;
  for (int y = y0; y < std::min(y0 + size, fb.height); ++y)
    for (int x = x0; x < std::min(x0 + size, fb.width); ++x)
      pixel((static_cast<std::size_t>(y) * fb.width + x) * 4);
}

}  // namespace

bool tiles_conflict(const Profile& p, int width, int height) {
  const int tx = (width + p.float_tile_size - 1) / p.float_tile_size;
  const int ty = (height + p.float_tile_size - 1) / p.float_tile_size;
  std::vector<char> used(p.float_tile_slots, 0);
  for (int y = 0; y < ty; ++y)
    for (int x = 0; x < tx; ++x) {
      char& u = used[(x + y * p.float_tile_row_stride) % p.float_tile_slots];
      if (u) return true;
      u = 1;
    }
  return false;
}

SoftpipeTileCache make_softpipe_tile_cache(const Profile& p, int width, int height) {
  SoftpipeTileCache cache;
  cache.emulated = p.blend == BlendArithmetic::float_buffer && tiles_conflict(p, width, height);
  if (cache.emulated) {
    cache.tiles_x = (width + p.float_tile_size - 1) / p.float_tile_size;
    const int tiles_y = (height + p.float_tile_size - 1) / p.float_tile_size;
    cache.state.assign(static_cast<std::size_t>(cache.tiles_x) * tiles_y, TileState::clear);
    cache.slot_tile.assign(p.float_tile_slots, -1);
  }
  return cache;
}

void write_back_tile(SoftpipeTileCache& cache, const Profile& p, const std::vector<float>& color_float,
                     Framebuffer& fb, int tile) {
  for_tile_pixels(cache, p, fb, tile, [&](std::size_t i) {
    for (int c = 0; c < 4; ++c) fb.color[i + c] = float_to_unorm8(p, color_float[i + c]);
  });
  cache.state[tile] = TileState::stored;
}

void touch_tile(SoftpipeTileCache& cache, const Profile& p, std::vector<float>& color_float,
                Framebuffer& fb, int px, int py) {
  const int tx = px / p.float_tile_size, ty = py / p.float_tile_size;
  const int tile = ty * cache.tiles_x + tx;
  if (cache.state[tile] == TileState::cached) return;
  const int slot = (tx + ty * p.float_tile_row_stride) % p.float_tile_slots;
  if (cache.slot_tile[slot] >= 0) write_back_tile(cache, p, color_float, fb, cache.slot_tile[slot]);
  if (cache.state[tile] == TileState::stored)
    for_tile_pixels(cache, p, fb, tile, [&](std::size_t i) {
      for (int c = 0; c < 4; ++c) color_float[i + c] = texel_to_float(fb.color[i + c]);
    });
  // A tile never loaded still holds the float clear colour (color_float's initial value).
  cache.state[tile] = TileState::cached;
  cache.slot_tile[slot] = tile;
}

void flush_tile_cache(SoftpipeTileCache& cache, const Profile& p, const std::vector<float>& color_float,
                      Framebuffer& fb) {
  for (std::size_t t = 0; t < cache.state.size(); ++t)
    if (cache.state[t] == TileState::cached) write_back_tile(cache, p, color_float, fb, static_cast<int>(t));
}

}  // namespace lfm::raster
