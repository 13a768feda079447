// The fused executor: visibility resolved once, then all passes evaluated per pixel in pass
// order. It applies when pass 0 resolves visibility (LESS with depth writes) and every later
// pass is an EQUAL pass over triangles of pass 0, each at most once (fused_applies): then the
// fragments of a later pass at a pixel are exactly the pass-0 winner's, and shading the
// winner's entries pass by pass gives what the plain executor gives. Where another fragment
// had the winner's depth (a tie, which an EQUAL pass would also accept), the band's later
// passes run pass by pass instead (run_pass), so the result is the plain executor's bit for
// bit for any draw list.
//
// Implements: the plan made once per frame, and the band drivers: one for any profile (the
// shared kernels through shade, plain_executor.h) and one for the exact model's arithmetic
// (the exact kernel, exact_kernel.h; software-pipelined over a band's covered pixels, with
// the AVX2 variants chosen at run time) and one for the `wide` model's (wide_kernel.h). Does
// not implement: the choice between plain and fused (execute.cpp; softpipe's emulated tile
// cache needs the plain order), the per-pixel arithmetic (exact_kernel_pixel.h,
// wide_kernel.h, plain_executor.h), the band split (bands.h).
#pragma once

#include "raster/draw_list.h"
#include "raster/exact_kernel.h"
#include "raster/frame.h"
#include "raster/profile.h"
#include "raster/wide_kernel.h"

#include <cstdint>
#include <string>
#include <vector>

namespace lfm::raster {

// What the fused executor works out once per frame.
struct FusedPlan {
  // entry_of[p][t]: draw-list triangle t's entry in pass p >= 1, -1 where pass p does not
  // draw it (entry_of[0] is empty).
  std::vector<std::vector<std::int32_t>> entry_of;
  // The exact kernel applies (exact_kernel_applies): the passes as it reads them, and per
  // draw-list triangle its entry in every pass after pass 0, entry_by_triangle[t * (passes -
  // 1) + p - 1] (-1 where pass p does not draw it), so that one pixel's passes read one row.
  bool exact_kernel = false;
  std::vector<ExactPass> exact_passes;
  std::vector<std::int32_t> entry_by_triangle;
  // The wide kernel applies (wide_kernel_applies): the passes as it reads them, and the
  // implementation chosen for this CPU (entry_by_triangle is filled for it too).
  bool wide_kernel = false;
  std::vector<WidePass> wide_passes;
  WideIsa wide_isa = WideIsa::portable;
  bool wide_shares = false;  // link_shared_wide found units to share (the f16c path only)
};

// True when the fused shortcut applies to `list` (see above); fills entry_of for the passes
// after pass 0 as far as it gets.
bool fused_applies(const DrawList& list, std::vector<std::vector<std::int32_t>>& entry_of);

// True when the fused shortcut applies to `list`; then `plan` holds what the bands need
// (`textures`: the frame's, Frame::textures).
bool plan_fused(const DrawList& list, const Profile& profile,
                const std::vector<const Texture*>& textures, FusedPlan& plan);

// The fused executor over rows [row0, row1] for any profile.
void run_fused_band_shared_kernels(Frame& frame, const std::vector<std::vector<std::int32_t>>& entry_of,
                                   int row0, int row1);

// The fused executor over rows [row0, row1] for profiles exact_kernel_applies to. Pass 0's
// fragments that pass the depth test are shaded as they come, as in the plain executor,
// except when pass 0 does not blend: then only the last one at each pixel (the winner)
// decides its colour, and it is shaded with the later passes.
void run_fused_band_exact_kernel(Frame& frame, const std::vector<ExactPass>& passes,
                                 const std::vector<std::int32_t>& entry_by_triangle, int row0, int row1);

// The fused executor over rows [row0, row1] for profiles wide_kernel_applies to, as
// run_fused_band_exact_kernel does it with the wide kernel.
void run_fused_band_wide_kernel(Frame& frame, const WideShading& shading,
                                const std::vector<std::int32_t>& entry_by_triangle, int row0, int row1);

// The fused executor over rows [row0, row1] under `plan` (the exact or wide kernel where one
// applies).
void run_fused_band(Frame& frame, const FusedPlan& plan, int row0, int row1);

// The kernel the fused executor takes for `profile` on this CPU (under LFM_RASTER_ISA), as the
// benchmarks report it beside their times: "exact avx512", "exact avx2", "exact sse2" or
// "exact portable" where exact_kernel_applies, "wide f16c", "wide sse2" or "wide portable"
// where wide_kernel_applies, else "shared".
std::string fused_kernel_name(const Profile& profile);

}  // namespace lfm::raster
