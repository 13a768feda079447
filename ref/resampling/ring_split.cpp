#include "ref/resampling/ring_split.h"

#include <algorithm>
#include <array>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace lfm {

namespace {

std::vector<int> intersect(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> both;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  return both;
}

// A sheet shares its views well enough: `common` of them against its least-seen face's `fewest`.
bool shares(std::size_t common, int fewest, double share) {
  return static_cast<double>(common) >= share * static_cast<double>(fewest);
}

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

Mesh split_unshared_rings(const Mesh& mesh, const Visibility& vis, double share, RingSplitReport* report) {
  if (vis.triangles != static_cast<int>(mesh.triangles.size()))
    throw std::invalid_argument("split_unshared_rings: the visibility's triangle count differs from the mesh's");
  std::vector<std::vector<int>> views(mesh.triangles.size());
  for (int t = 0; t < vis.triangles; ++t) views[t] = vis.views_of_triangle(t);
  RingSplitReport r;
  constexpr int kUnseen = std::numeric_limits<int>::max();  // a sheet of unseen triangles only
  const SheetLabeller sheets = [&](int, const std::vector<int>& ring, std::vector<int>& label) {
    const int n = static_cast<int>(ring.size());
    std::vector<int> common;
    int fewest = kUnseen, seen = 0;
    for (int t : ring) {
      if (views[t].empty()) continue;
      common = seen++ == 0 ? views[t] : intersect(common, views[t]);
      fewest = std::min(fewest, static_cast<int>(views[t].size()));
    }
    if (seen < 2 || shares(common.size(), fewest, share)) return;
    ++r.rings_poor;
    // The pairs of ring positions whose triangles share an edge at v, with their shared views
    // (-1 where one is unseen: those pairs come last).
    std::vector<std::tuple<int, int, int>> pairs;  // (-shared views, i, j)
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        int corners = 0;
        for (int a : mesh.triangles[ring[i]])
          for (int b : mesh.triangles[ring[j]]) corners += a == b;
        if (corners < 2) continue;  // they meet at v only
        const std::vector<int>& a = views[ring[i]];
        const std::vector<int>& b = views[ring[j]];
        const int both = a.empty() || b.empty() ? -1 : static_cast<int>(intersect(a, b).size());
        pairs.emplace_back(-both, i, j);
      }
    std::sort(pairs.begin(), pairs.end());
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    std::vector<std::vector<int>> sheet_views(n);
    std::vector<int> sheet_fewest(n);
    for (int i = 0; i < n; ++i) {
      sheet_views[i] = views[ring[i]];
      sheet_fewest[i] = views[ring[i]].empty() ? kUnseen : static_cast<int>(views[ring[i]].size());
    }
    for (const auto& [neg, i, j] : pairs) {
      const int a = find(parent, i), b = find(parent, j);
      if (a == b) continue;
      std::vector<int> joined;
      if (sheet_fewest[a] == kUnseen) joined = sheet_views[b];
      else if (sheet_fewest[b] == kUnseen) joined = sheet_views[a];
      else {
        joined = intersect(sheet_views[a], sheet_views[b]);
        if (!shares(joined.size(), std::min(sheet_fewest[a], sheet_fewest[b]), share)) continue;
      }
      const int keep = std::min(a, b), drop = std::max(a, b);
      parent[drop] = keep;
      sheet_views[keep] = std::move(joined);
      sheet_fewest[keep] = std::min(sheet_fewest[a], sheet_fewest[b]);
      sheet_views[drop].clear();
    }
    for (int i = 0; i < n; ++i) label[i] = find(parent, i);
  };
  CreaseReport cr;
  Mesh out = split_sheets(mesh, sheets, &cr);
  r.vertices_split = cr.vertices_split;
  r.vertices_added = cr.vertices_added;
  if (report) *report = r;
  return out;
}

}  // namespace lfm
