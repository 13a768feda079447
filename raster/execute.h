// Executing a draw list under a profile: the plain executor (pass by pass, as a GL driver
// does) and the fused executor (visibility resolved once, then all passes evaluated per pixel
// in pass order). Both produce byte-identical framebuffers for any draw list: they share the
// setup, rasterization, interpolation, sampling, combine and blend kernels, and the fused
// executor falls back to pass-by-pass order wherever its shortcut would not be exact.
// Both run on several threads, deterministically: the framebuffer is split into bands of rows
// (bands.h), each band owned by one thread at a time, and within a band fragments are
// processed in submission order.
//
// Implements: execute(), the entry point (raster/execute.cpp: validation, the frame, the
// choice between the executors, the read-back). The executors themselves are in
// plain_executor.h and fused_executor.h, their shared data in frame.h.
#pragma once

#include "raster/draw_list.h"
#include "raster/framebuffer.h"
#include "raster/profile.h"

namespace lfm::raster {

enum class Executor : std::uint8_t { plain, fused };

class DecodedTextures;  // raster/decoded_textures.h

struct ExecuteOptions {
  Executor executor = Executor::fused;
  int threads = 0;  // 0: all hardware threads
  // Where the bc1 textures' decodes are kept from frame to frame (owned by the caller, shared
  // by any number of executions at once); null: each execution decodes its own.
  DecodedTextures* decoded = nullptr;
};

// Throws std::invalid_argument with validate()'s message if the draw list is invalid.
Framebuffer execute(const DrawList& list, const Profile& profile,
                    const ExecuteOptions& options = {});

// The same frame rendered into `fb`, whose storage is reused (its contents are replaced,
// whatever its size was): for a caller that renders frame after frame, as a GL application
// renders into the same window (Framebuffer::clear). The bytes are execute()'s.
void execute(const DrawList& list, const Profile& profile, Framebuffer& fb, const ExecuteOptions& options = {});

}  // namespace lfm::raster
