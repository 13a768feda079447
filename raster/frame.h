// The frame: everything both executors read and write while one draw list is executed under
// one profile (the draw list, the profile, setup's primitives, the framebuffer and the state
// that some profiles add to it), and the fragment they pass between rasterization and shading.
//
// Implements: the data only. Does not implement: building a frame (execute.cpp:
// make_frame), nor anything done to it (plain_executor.h, fused_executor.h,
// softpipe_tile_cache.h).
#pragma once

#include "raster/decoded_textures.h"
#include "raster/draw_list.h"
#include "raster/framebuffer.h"
#include "raster/interpolate.h"
#include "raster/profile.h"
#include "raster/setup.h"
#include "raster/softpipe_tile_cache.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace lfm::raster {

// One fragment: its pixel, its primitive and, for exact interpolation, its corner weights.
struct Fragment {
  int px, py;
  std::uint32_t prim;
  CornerWeights cw;
};

struct Frame {
  const DrawList& list;
  const Profile& profile;
  SetupResult setup;
  Framebuffer fb;
  std::vector<float> color_float{};  // has_float_colour_buffer(profile) only
  // Plane interpolation: per pass, the texture-coordinate planes of every primitive of every
  // entry; entry k's primitives start at plane_first[pass][k].
  std::vector<std::vector<TexcoordPlanes>> planes{};
  std::vector<std::vector<std::uint32_t>> plane_first{};
  // softpipe's colour tile cache, emulated when two tiles of the framebuffer share a slot
  // (then fragments run in submission order on one thread).
  SoftpipeTileCache tile_cache{};
  // The textures as the kernels sample them, one per draw-list texture: the list's own, and
  // for each bc1 texture its rgb8 decode under profile.bc1_decode (held in `decoded`, made
  // once per execution, or found in the caller's DecodedTextures, as GL decodes a block and
  // then filters the texels).
  std::vector<std::shared_ptr<const Texture>> decoded{};
  std::vector<const Texture*> textures{};
};

// The textures of `list` as `profile` samples them (Frame::textures, pointing into `decoded`
// or the list); bc1 textures are found in `cache` where it holds them, the others decoded on up
// to `threads` threads (and added to `cache` when there is one).
void resolve_textures(const DrawList& list, const Profile& profile,
                      std::vector<std::shared_ptr<const Texture>>& decoded, std::vector<const Texture*>& textures,
                      int threads = 1, DecodedTextures* cache = nullptr);

}  // namespace lfm::raster
