// The GL side of `lfm bench raster` and `lfm bench render`: the same draw list timed through
// OSMesa drivers (gl_render.h GlSession::time_frames), the median of `frames` frames.
#pragma once

#include "raster/draw_list.h"

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace lfm::gl {

// For each driver name D: out["D_s"] (median seconds) and out["D_renderer"], or out["D_error"]
// when the driver cannot be started; and out["ratio_D"] = ours_s / D_s when D_s > 0.
void add_gl_timings(nlohmann::json& out, const raster::DrawList& list, int frames,
                    const std::vector<std::string>& drivers, double ours_s);

}  // namespace lfm::gl
