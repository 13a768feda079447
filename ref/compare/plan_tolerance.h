// The tolerance map of a frame of a pass plan (compare/verify.h ToleranceMap): which pixels
// the object covers, how many passes drew each, and which lie on an edge another correct
// rasterizer may resolve differently. It joins the renderer (render/render.h plan_coverage) and
// the comparator (verify.h), which know nothing of each other.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/compare/verify.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"

#include <filesystem>
#include <string>

namespace lfm {

// verify.h's map for a frame of the plan: covered = a visible triangle, passes and ambiguous
// from plan_coverage (an ambiguous pixel gets the largest pass count of its 3x3
// neighbourhood: another correct rasterizer may draw it with the neighbouring triangle's
// passes), background = the bundle's.
// `subpixel_bits`: the implementation's vertex snapping precision (render.h plan_coverage).
ToleranceMap plan_tolerance_map(const Bundle& bundle, const CameraView& camera, int threads = 0,
                                int subpixel_bits = kDefaultSubpixelBits);

// plan_tolerance_map for a bundle read from disk (geometry and plan only, no atlases) and one
// of its cameras by name, at width x height.
ToleranceMap bundle_tolerance_map(const std::filesystem::path& bundle, const std::string& camera,
                                  int width, int height);

}  // namespace lfm
