#include "ref/render/frame_stats.h"

#include <stdexcept>
#include <string>

namespace lfm {

FrameStats frame_stats(const raster::DrawList& list, const std::vector<std::int32_t>& visible) {
  FrameStats out;
  // Pixels per visible triangle, once; each pass then sums over the triangles it lists.
  std::vector<long long> pixels_of(list.triangles.size(), 0);
  for (std::size_t i = 0; i < visible.size(); ++i) {
    const std::int32_t t = visible[i];
    if (t < 0) continue;
    if (static_cast<std::size_t>(t) >= pixels_of.size())
      throw std::invalid_argument("frame_stats: pixel " + std::to_string(i) + " shows triangle " +
                                  std::to_string(t) + ", the draw list has " +
                                  std::to_string(pixels_of.size()));
    ++pixels_of[t];
    ++out.covered_pixels;
  }
  for (const raster::Pass& p : list.passes) {
    if (p.depth != raster::DepthMode::equal) continue;
    ++out.term_passes;
    for (const std::uint32_t t : p.triangles)
      if (t < pixels_of.size()) out.fragments += pixels_of[t];
  }
  return out;
}

}  // namespace lfm
