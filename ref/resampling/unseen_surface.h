// Surface no view saw (README "Surface no view saw"): which views a vertex map holds when its
// ring has a triangle that no view sees whole, and what that triangle's rows of the vertex's
// light-field matrix hold.
#pragma once

#include "ref/resampling/resampling.h"

#include <vector>

namespace lfm {

// The views of a vertex map with an unseen ring triangle: vertex_map_views (resampling.h).

// Unseen triangle t of vertex v's ring as v's matrix reads it: one texture per view of v's
// map (lf.view_maps[v].views.size() x texel_count(size) x 3, in map slot order), every texel
// v's colour in that view, which is the mean over v's seen ring triangles (ascending) of their
// texel at v's corner, in double and rounded once to float. The hat weights then blend t's
// three corners' colours across t, view by view, from the terms of its corners' maps.
std::vector<float> unseen_texture(const ResampledLightField& lf, int vertex, int triangle);

// Every unseen triangle's unseen_texture for each corner whose map has views, at index
// 3 t + corner; empty elsewhere and when triangle-centred (an unseen triangle's own map has no
// views there).
std::vector<std::vector<float>> unseen_textures(const ResampledLightField& lf);

// The views each vertex map would hold, counted from the visibility alone (`lfm visibility
// --rings`, ref/studies/LIBRARY.md "Rings that share few views"), per vertex of `mesh`:
//  - map: vertex_map_views' count (the views that see every seen triangle of the ring, the
//    paper's rule), -1 where no ring triangle is seen (the map has no views and no seen surface);
//  - all_but_one: the views that see all the ring's seen triangles but at most one (and at
//    least one), the partial-ring rule the paper's is measured against, and `missing` the
//    ring triangles those views do not see (matrix columns a partial rule leaves empty).
struct RingViewCounts {
  std::vector<int> seen_ring;  // the ring's seen triangles
  std::vector<int> map, all_but_one;
  std::vector<long long> missing;  // per vertex, summed over its all_but_one views
};
RingViewCounts ring_view_counts(const Mesh& mesh, const Visibility& vis);

}  // namespace lfm
