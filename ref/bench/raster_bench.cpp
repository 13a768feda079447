#include "ref/bench/raster_bench.h"

#include "raster/execute.h"
#include "raster/fused_executor.h"
#include "raster/profile.h"
#include "ref/bench/raster_frames.h"
#include "ref/bench/timing.h"

#include <nlohmann/json.hpp>

namespace lfm::bench {

RasterBench run_raster_bench(const RasterBenchOptions& o) {
  RasterBench b;
  b.list = lfm_like_frame(o.size, o.triangles, o.passes);
  const raster::Profile profile = raster::parse_profile(o.profile);
  nlohmann::json& out = b.result;
  out["size"] = o.size;
  out["triangles"] = b.list.triangles.size();
  out["passes"] = b.list.passes.size();
  out["frames"] = o.frames;
  out["profile"] = profile.name;
  out["fused_kernel"] = raster::fused_kernel_name(profile);  // which ISA the times are of
  // Each executor renders frame after frame into one framebuffer, as llvmpipe and softpipe
  // render into one OSMesa buffer (raster::execute's overload that reuses the storage).
  raster::Framebuffer fused_fb, plain_fb;
  const double fused = median(time_runs(o.frames, [&] {
    raster::execute(b.list, profile, fused_fb, {raster::Executor::fused, o.threads});
  }));
  const double plain = median(time_runs(o.frames, [&] {
    raster::execute(b.list, profile, plain_fb, {raster::Executor::plain, o.threads});
  }));
  out["fused_s"] = fused;
  out["plain_s"] = plain;
  b.fused_s = fused;
  b.fused_equals_plain = fused_fb.color == plain_fb.color && fused_fb.writes == plain_fb.writes;
  out["fused_equals_plain"] = b.fused_equals_plain;
  std::size_t covered = 0;
  for (auto w : fused_fb.writes) covered += w > 0;
  out["covered_pixels"] = covered;
  return b;
}

}  // namespace lfm::bench
