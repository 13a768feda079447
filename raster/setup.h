// Triangle setup: clipping in homogeneous space, the viewport transform, and what coverage
// and interpolation need per primitive (snapped edge functions or softpipe's scanline edges,
// the pass-independent depth and 1/w planes). Runs once per triangle per frame: positions
// are shared by all passes, so every pass rasterizes the same primitives (GL spec appendix
// A, rule 2: the same fragments in every pass).
//
// One draw-list triangle becomes zero or more primitives: zero when it is clipped away, has
// zero area, or has a non-finite coordinate (dropped, as GL drops such triangles); several
// when clipping cuts it into a polygon. Vertices created by clipping are kept as recipes
// (out + t * (in - out) of two earlier vertices of the same triangle), so every pass can
// interpolate its own per-corner attributes at them exactly as the modelled hardware does.
#pragma once

#include "raster/draw_list.h"
#include "raster/primitive.h"
#include "raster/profile.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lfm::raster {

struct SetupResult {
  std::vector<Primitive> primitives;
  // primitives of draw-list triangle t are [first[t], first[t + 1]).
  std::vector<std::uint32_t> first;
  std::vector<ClipRecipe> recipes;
  std::size_t dropped_nonfinite = 0, dropped_zero_area = 0, dropped_clipped = 0;
};

SetupResult setup_triangles(const DrawList& list, const Profile& profile);

// Sample point of pixel index `p` on the subpixel grid.
inline std::int64_t sample_point(const Profile& profile, int p) {
  return (static_cast<std::int64_t>(p) << profile.subpixel_bits) +
         static_cast<std::int64_t>(profile.pixel_centre *
                                   static_cast<float>(1 << profile.subpixel_bits));
}

}  // namespace lfm::raster
