// The bytes a frame must touch (raster/README.md "A frame's limit"): the distinct 64-byte lines
// of texel memory that the fused executor's exact kernel reads for one frame, and the
// framebuffer's bytes.
//
// Implements: a separate pass over the frame that visits the same fragments, in the same
// bands, as the fused executor with the exact kernel (raster/fused_executor.cpp: pass 0's
// depth test and winners per band, the later passes at each winner, or pass by pass in a band
// with a depth tie), and addresses each lookup with the kernel's own scalar addressing
// (address_pass, which the AVX2 addressing equals tap for tap, tests/raster_executor_test.cpp).
// It marks the lines of the texels each lookup filters (one texel nearest, four bilinear),
// and apart the lines of the loads the x86-64 kernels make for them (two 8-byte row loads where
// they can) at the addresses the textures have. The kernel itself is not touched, so it runs
// at its own speed; the count is of what it reads.
// Does not implement: the filtering, the colours, other profiles' arithmetic (the plain
// executor and the other kernels address texels their own ways), caches or hardware counters.
#pragma once

#include "raster/draw_list.h"
#include "raster/profile.h"

#include <cstddef>
#include <cstdint>

namespace lfm::bench {

// A cache line of the machines this is measured on (x86-64): the unit a frame's texel reads
// are counted in.
inline constexpr std::size_t kCacheLineBytes = 64;

struct TexelLines {
  std::size_t covered_pixels = 0;  // pixels some fragment of pass 0 wins
  std::size_t pixel_passes = 0;    // fragments shaded, every pass (pass 0's included)
  std::size_t lookups = 0;         // texture lookups (two per MODULATE fragment)
  std::size_t texels = 0;          // texels filtered (four per bilinear lookup), repeats included
  std::size_t lines = 0;           // distinct lines of the texels filtered, all textures
  std::size_t load_lines = 0;      // distinct lines of the kernels' loads, at the textures' addresses
  std::size_t textures_read = 0;   // textures with at least one line read
  std::size_t texture_bytes = 0;   // bytes of every texture the kernel samples (bc1: the decode)
  std::size_t framebuffer_bytes = 0;  // colour, depth and write counts, all cleared and written
  std::size_t tied_bands = 0;         // bands the executor runs pass by pass (a depth tie)
  std::size_t write_mismatches = 0;   // pixels whose fragment count differs from execute()'s
};

// Counts the lines of `list` under `profile`, which must be one the exact kernel runs
// (exact_kernel_applies) and the list one the fused executor takes (plan_fused): otherwise
// std::invalid_argument saying which. `lines` counts a texture's lines from its first byte as
// if it began a line (its bytes' offsets divided by kCacheLineBytes), so it does not depend on
// where an allocator put the texture; `load_lines` counts the lines of the memory the texture
// lies in (the loads' addresses divided by kCacheLineBytes), which does. The frame is also
// executed once (fused, one thread) and its per-pixel fragment counts compared with the
// pass's own: write_mismatches is 0 when the pass visited exactly the executor's fragments.
TexelLines count_texel_lines(const raster::DrawList& list, const raster::Profile& profile);

}  // namespace lfm::bench
