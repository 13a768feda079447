// Executing a draw list under a profile: the plain executor (pass by pass, as a GL driver
// does) and the fused executor (visibility resolved once, then all passes evaluated per pixel
// in pass order). Both produce byte-identical framebuffers for any draw list: they share the
// setup, rasterization, interpolation, sampling, combine and blend kernels, and the fused
// executor falls back to pass-by-pass order wherever its shortcut would not be exact.
// Both run on several threads, deterministically: the framebuffer is split into tiles, each
// tile owned by one thread, and within a tile fragments are processed in submission order.
#pragma once

#include "raster/draw_list.h"
#include "raster/framebuffer.h"
#include "raster/profile.h"

namespace lfm::raster {

enum class Executor : std::uint8_t { plain, fused };

struct ExecuteOptions {
  Executor executor = Executor::fused;
  int threads = 0;  // 0: all hardware threads
};

// Throws std::invalid_argument with validate()'s message if the draw list is invalid.
Framebuffer execute(const DrawList& list, const Profile& profile,
                    const ExecuteOptions& options = {});

}  // namespace lfm::raster
