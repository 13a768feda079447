// The tolerance map of a frame of a pass plan (compare/verify.h ToleranceMap): which pixels
// the object covers, how many passes drew each, and which lie on an edge another correct
// rasterizer may resolve differently. It joins the renderer (render/render.h plan_coverage) and
// the comparator (verify.h), which know nothing of each other.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/compare/verify.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"

#include <string>

namespace lfm {

// verify.h's map for a frame of the plan: covered = a visible triangle, passes and ambiguous
// from plan_coverage (an ambiguous pixel gets the largest pass count of its 3x3
// neighbourhood: another correct rasterizer may draw it with the neighbouring triangle's
// passes), background = the bundle's.
// `subpixel_bits`: the implementation's declared vertex snapping precision (render.h
// plan_coverage), kMinSubpixelBits..kDefaultSubpixelBits (more is checked as 8). Below 8 the
// map's `alternatives` are the frame rendered under render.h coarser_rasterizations (so the
// bundle must hold its atlases; std::invalid_argument says so when it does not).
ToleranceMap plan_tolerance_map(const Bundle& bundle, const CameraView& camera, int threads = 0,
                                int subpixel_bits = kDefaultSubpixelBits);

// Throws std::invalid_argument unless kMinSubpixelBits <= bits (the coarsest precision a
// conformant OpenGL ES or Vulkan implementation may declare); `what` names where it came from.
void check_subpixel_bits(int bits, const std::string& what);

}  // namespace lfm
