#include "ref/gl/gl_bench.h"

#include "ref/bench/timing.h"
#include "ref/gl/gl_render.h"

#include <nlohmann/json.hpp>

#include <exception>

namespace lfm::gl {

void add_gl_timings(nlohmann::json& out, const raster::DrawList& list, int frames,
                    const std::vector<std::string>& drivers, double ours_s) {
  for (const std::string& name : drivers) {
    try {
      GlSession session(driver_by_name(name));
      out[name + "_s"] = bench::median(session.time_frames(list, frames));
      out[name + "_renderer"] = session.renderer();
    } catch (const std::exception& e) {
      out[name + "_error"] = e.what();
    }
  }
  for (const std::string& name : drivers)
    if (out.contains(name + "_s") && out[name + "_s"].get<double>() > 0)
      out["ratio_" + name] = ours_s / out[name + "_s"].get<double>();
}

}  // namespace lfm::gl
