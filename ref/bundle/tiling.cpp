#include "ref/bundle/tiling.h"

#include "raster/draw_list.h"
#include "raster/parallel.h"
#include "ref/base/huge_pages.h"
#include "ref/bundle/owner_frames.h"
#include "ref/factorization/adaptive_rank.h"
#include "ref/resampling/view_resampling.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>

namespace lfm {

namespace {

std::uint8_t quantize(double v) {
  const double c = std::clamp(v, 0.0, 1.0);
  return static_cast<std::uint8_t>(std::floor(c * 255.0 + 0.5));
}

// Values above this count as clipped (a float rounding above 1 is not a clip).
constexpr double kClipSlack = 1e-6;

struct Shelf {
  int width = 0, height = 0;
  std::vector<std::array<int, 2>> origins;  // per block, in input order
};

// Shelf packing of square blocks given in packing order.
Shelf pack_shelves(const std::vector<int>& sides) {
  double area = 0;
  int widest = 0;
  for (int s : sides) {
    area += static_cast<double>(s) * s;
    widest = std::max(widest, s);
  }
  int width = std::max(widest, static_cast<int>(std::ceil(std::sqrt(area))));
  width = (width + 3) / 4 * 4;
  Shelf out;
  out.width = width;
  out.origins.resize(sides.size());
  int x = 0, y = 0, shelf_h = 0;
  for (std::size_t k = 0; k < sides.size(); ++k) {
    if (x + sides[k] > width) {
      y += shelf_h;
      x = 0;
      shelf_h = 0;
    }
    out.origins[k] = {x, y};
    x += sides[k];
    shelf_h = std::max(shelf_h, sides[k]);
  }
  out.height = y + shelf_h;
  return out;
}

void check_atlas_size(const char* what, int w, int h) {
  if (w > raster::kMaxTextureSize || h > raster::kMaxTextureSize)
    throw std::runtime_error(std::string("TileToImage: the ") + what + " atlas would be " +
                             std::to_string(w) + "x" + std::to_string(h) + " texels, above " +
                             std::to_string(raster::kMaxTextureSize) +
                             "; use smaller size classes (--sizes) or a lower --view-res");
}

// The atlases are fresh memory (about 700 MB on the bunny), made on transparent huge pages
// (ref/base/huge_pages.h): 512 times fewer page faults, the texels the same.
Atlas make_atlas(int w, int h, bool keep_float) {
  Atlas a;
  a.width = w;
  a.height = h;
  assign_zeros_on_huge_pages(a.rgb, static_cast<std::size_t>(w) * h * 3);
  if (keep_float) assign_zeros_on_huge_pages(a.values, static_cast<std::size_t>(w) * h * 3);
  return a;
}

bool all_zero(const Atlas& a) {
  return std::all_of(a.rgb.begin(), a.rgb.end(), [](std::uint8_t v) { return v == 0; }) &&
         std::all_of(a.values.begin(), a.values.end(), [](float v) { return v == 0.0f; });
}

}  // namespace

BlockTexelSource block_texel_source(int i, int j, int size) {
  BlockTexelSource s;
  if (i >= 0 && j >= 0 && i + j <= size - 1) {
    s.count = 1;
    s.texel[0] = texel_index(i, j, size);
    s.weight[0] = 1;
    return s;
  }
  if (i >= 1 && j >= 1 && i + j == size && i <= size - 1 && j <= size - 1) {
    s.count = 3;
    s.texel = {texel_index(i - 1, j, size), texel_index(i, j - 1, size),
               texel_index(i - 1, j - 1, size)};
    s.weight = {1, 1, -1};
    return s;
  }
  int ci = std::clamp(i, 0, size - 1), cj = std::clamp(j, 0, size - 1);
  while (ci + cj > size - 1) {
    if (ci >= cj) --ci;
    else --cj;
  }
  s.count = 1;
  s.texel[0] = texel_index(ci, cj, size);
  s.weight[0] = 1;
  return s;
}

std::vector<int> view_tile_sources(int resolution) {
  const int n = resolution, t = n + 2;
  const std::vector<int> used = used_view_cells(n);
  std::vector<int> col_of(static_cast<std::size_t>(n) * n, -1);
  for (std::size_t k = 0; k < used.size(); ++k) col_of[used[k]] = static_cast<int>(k);
  std::vector<int> out(static_cast<std::size_t>(t) * t, -1);
  for (int v = 0; v < t; ++v)
    for (int u = 0; u < t; ++u) {
      const int i = u - 1, j = v - 1;
      if (i >= 0 && j >= 0 && i < n && j < n && col_of[j * n + i] >= 0) {
        out[v * t + u] = col_of[j * n + i];
        continue;
      }
      long best = -1;
      int best_col = -1;
      for (std::size_t k = 0; k < used.size(); ++k) {
        const long di = (used[k] % n) - i, dj = (used[k] / n) - j;
        const long d = di * di + dj * dj;
        if (best < 0 || d < best) {
          best = d;
          best_col = static_cast<int>(k);
        }
      }
      out[v * t + u] = best_col;
    }
  return out;
}

int rgb_scale_for(double max_product) {
  for (int s : kRgbScales)
    if (max_product <= s) return s;
  return kRgbScales.back();
}

Bundle TileToImage(const ResampledLightField& lf, const VertexFrames& frames,
                   const LightFieldFactors& factors, const TilingOptions& options) {
  const bool vc = lf.partition == Partition::vertex_centred;
  const int nt = static_cast<int>(lf.mesh.triangles.size());
  const int owners = matrix_count(lf);
  if (static_cast<int>(factors.owners.size()) != owners || factors.partition != lf.partition)
    throw std::invalid_argument("TileToImage: the factors do not belong to this light field (" +
                                std::to_string(factors.owners.size()) + " owners, expected " +
                                std::to_string(owners) + ")");
  if (vc && static_cast<int>(frames.normals.size()) != static_cast<int>(lf.mesh.vertices.size()))
    throw std::invalid_argument("TileToImage: frames do not belong to this mesh");
  const int K = factors.rank;
  // Per owner: its view map's N (one N for every owner unless `--view-res auto`).
  const bool per_owner_n = lf.view_resolution == kViewResolutionAuto;
  std::vector<int> res(owners), tile(owners);
  for (int o = 0; o < owners; ++o) {
    res[o] = per_owner_n ? lf.view_maps[o].resolution : lf.view_resolution;
    tile[o] = res[o] + 2;
  }
  // Layout sides: tiles and blocks rounded up to a multiple of options.align, so that with 4
  // every tile and block starts on a BC1 block and no BC1 block mixes two of them (the
  // texels added beyond a tile or block repeat its last row and column).
  const int align = std::max(1, options.align);
  auto aligned = [&](int side) { return (side + align - 1) / align * align; };
  std::vector<int> lay(owners);
  for (int o = 0; o < owners; ++o) lay[o] = aligned(tile[o]);

  Bundle b;
  b.method = std::string(factor::to_string(factors.method));
  b.rank = K;
  b.partition = vc ? "vertex-centred" : "triangle-centred";
  b.slots = vc ? 3 : 1;
  b.mesh = lf.mesh;
  b.view_resolution = per_owner_n ? *std::max_element(res.begin(), res.end()) : lf.view_resolution;
  b.sizes = lf.sizes;
  b.factor_rel_error = factors.rel_error;

  // Frames per owner.
  b.frames.resize(owners);
  for (int o = 0; o < owners; ++o) {
    const OwnerAxes a = owner_axes(frames, vc, static_cast<std::size_t>(o));
    b.frames[o] = {a.x, a.y, a.z};
  }

  // Owner ranks: K for every owner at a fixed rank, each owner's own when adaptive. In version 2
  // an owner's rank is at most its map's cell count, the most a matrix of that many columns
  // has: an owner without views gets rank 0 and stores nothing, a one-cell map (one view) at
  // most rank 1. The bundle is version 2 (bundle.h) when a target chose the ranks, or when
  // `--view-res auto` gave the owners different resolutions or an owner fewer cells than K;
  // otherwise it is version 1, byte for byte the bundle of that one N.
  std::vector<int> rank(owners, K), factor_rank(owners, K), cell_rank(owners, K);
  bool uneven = false;
  for (int o = 0; o < owners; ++o) {
    factor_rank[o] = factors.owners[o].rank;
    if (factor_rank[o] < 0 || factor_rank[o] > K || (!factors.target.active() && factor_rank[o] != K))
      throw std::invalid_argument("TileToImage: owner " + std::to_string(o) + " has rank " +
                                  std::to_string(factor_rank[o]) + " (the factorization's rank is " +
                                  std::to_string(K) + ")");
    cell_rank[o] = std::min(factor_rank[o], static_cast<int>(lf.view_maps[o].cells.size()));
    if (per_owner_n && (res[o] != res[0] || cell_rank[o] < K)) uneven = true;
  }
  const bool adaptive = factors.target.active() || uneven;
  for (int o = 0; o < owners; ++o) rank[o] = adaptive ? cell_rank[o] : factor_rank[o];
  if (adaptive) {
    b.owner_ranks = rank;
    b.owner_view_resolutions = res;
    if (factors.target.active()) b.rank_target = to_string(factors.target);
  }

  // Owner of each triangle slot and the row offset of the triangle in that owner's matrix.
  std::vector<std::array<int, 3>> slot_owner(nt), slot_row(nt);
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < b.slots; ++j) {
      const int o = vc ? lf.mesh.triangles[t][j] : t;
      slot_owner[t][j] = o;
      int off = 0;
      if (vc)
        for (int u : lf.rings[o]) {
          if (u == t) break;
          off += lf.textures[u].texels();
        }
      slot_row[t][j] = off;
    }
  for (int o = 0; o < owners; ++o) {
    const ViewMap& vm = lf.view_maps[o];
    if (vm.resolution != res[o] || (!vm.cells.empty() && vm.cells != used_view_cells(res[o])))
      throw std::invalid_argument("TileToImage: owner " + std::to_string(o) +
                                  "'s view map does not use the disk cells of its grid");
    for (int c = 0; c < kLightFieldChannels; ++c)
      if (factors.owners[o].view[c].rows() != static_cast<Eigen::Index>(vm.cells.size()) ||
          factors.owners[o].surface[c].cols() != factor_rank[o] ||
          factors.owners[o].view[c].cols() != factor_rank[o])
        throw std::invalid_argument("TileToImage: owner " + std::to_string(o) +
                                    "'s factors do not match its matrix");
  }

  // Surface layout: the slots of owners with a rank, by rank (highest first), then size
  // (largest first), then triangle and slot, so that term k's slots are a prefix.
  b.triangle_size.resize(nt);
  std::vector<std::array<int, 2>> order;  // (triangle, slot)
  for (int t = 0; t < nt; ++t) {
    b.triangle_size[t] = lf.textures[t].size;
    for (int j = 0; j < b.slots; ++j)
      if (rank[slot_owner[t][j]] > 0) order.push_back({t, j});
  }
  std::stable_sort(order.begin(), order.end(), [&](const auto& p, const auto& q) {
    const int rp = rank[slot_owner[p[0]][p[1]]], rq = rank[slot_owner[q[0]][q[1]]];
    if (rp != rq) return rp > rq;
    return b.triangle_size[p[0]] > b.triangle_size[q[0]];
  });
  std::vector<int> sides;
  for (const auto& p : order) sides.push_back(aligned(b.triangle_size[p[0]] + 2));
  const Shelf shelf = pack_shelves(sides);
  check_atlas_size("surface", shelf.width, shelf.height);
  b.surface_atlas_width = shelf.width;
  b.surface_atlas_height = std::max(1, shelf.height);
  b.surface_blocks.assign(nt, {{{-1, -1}, {-1, -1}, {-1, -1}}});
  std::vector<int> surface_height(K, 0);  // per term: below the last block it holds
  for (std::size_t k = 0; k < order.size(); ++k) {
    b.surface_blocks[order[k][0]][order[k][1]] = {shelf.origins[k][0] + 1, shelf.origins[k][1] + 1};
    const int r = rank[slot_owner[order[k][0]][order[k][1]]];
    for (int q = 0; q < r; ++q) surface_height[q] = std::max(surface_height[q], shelf.origins[k][1] + sides[k]);
  }

  // View layout: the owners with a rank, by rank (highest first), then tile (largest first),
  // then owner. Tiles of one size: rows of ceil(sqrt(owners)) tiles; of several sizes
  // (`--view-res auto`): shelves, as the surface blocks.
  std::vector<int> tiled;
  for (int o = 0; o < owners; ++o)
    if (rank[o] > 0) tiled.push_back(o);
  std::stable_sort(tiled.begin(), tiled.end(), [&](int p, int q) {
    return rank[p] != rank[q] ? rank[p] > rank[q] : tile[p] > tile[q];
  });
  std::vector<int> tile_sides;
  for (int o : tiled) tile_sides.push_back(lay[o]);
  const bool one_size = std::adjacent_find(tile_sides.begin(), tile_sides.end(), std::not_equal_to<>()) ==
                        tile_sides.end();
  b.view_tiles.assign(owners, {-1, -1});
  std::vector<int> view_height(K, 0);
  auto place = [&](int o, int x, int y) {
    b.view_tiles[o] = {x, y};
    for (int q = 0; q < rank[o]; ++q) view_height[q] = std::max(view_height[q], y + lay[o]);
  };
  if (one_size) {
    const int side = tile_sides.empty() ? aligned(b.view_resolution + 2) : tile_sides.front();
    const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(tiled.size())))));
    b.view_atlas_width = cols * side;
    b.view_atlas_height = std::max(1, (static_cast<int>(tiled.size()) + cols - 1) / cols) * side;
    for (std::size_t i = 0; i < tiled.size(); ++i)
      place(tiled[i], static_cast<int>(i % cols) * side, static_cast<int>(i) / cols * side);
  } else {
    const Shelf vshelf = pack_shelves(tile_sides);
    b.view_atlas_width = vshelf.width;
    b.view_atlas_height = std::max(1, vshelf.height);
    for (std::size_t i = 0; i < tiled.size(); ++i) place(tiled[i], vshelf.origins[i][0], vshelf.origins[i][1]);
  }
  check_atlas_size("view-map", b.view_atlas_width, b.view_atlas_height);

  // Scales: per term, the RGB_SCALE; per owner, term and channel, alpha and beta.
  std::vector<double> alpha(static_cast<std::size_t>(owners) * K * 3, 0.0), beta(alpha.size(), 0.0);
  auto at = [&](int o, int k, int c) { return (static_cast<std::size_t>(o) * K + k) * 3 + c; };
  b.terms.resize(K);
  // a = max |surface column|, b = max |view column| of every owner and channel of term k
  // (0, 0 for an owner without views).
  std::vector<std::array<double, 2>> peaks(static_cast<std::size_t>(owners) * 3);
  for (int k = 0; k < K; ++k) {
    double max_product = 0;
    for (int o = 0; o < owners; ++o)
      for (int c = 0; c < 3; ++c) {
        const auto& of = factors.owners[o];
        auto& p = peaks[static_cast<std::size_t>(o) * 3 + c];
        p = {0, 0};
        if (of.surface[c].rows() == 0 || of.view[c].rows() == 0 || rank[o] <= k) continue;
        p = {of.surface[c].col(k).cwiseAbs().maxCoeff(), of.view[c].col(k).cwiseAbs().maxCoeff()};
        max_product = std::max(max_product, p[0] * p[1]);
      }
    const int s = rgb_scale_for(max_product);
    b.terms[k].rgb_scale = s;
    for (int o = 0; o < owners; ++o)
      for (int c = 0; c < 3; ++c) {
        const auto [a, bb] = peaks[static_cast<std::size_t>(o) * 3 + c];
        if (a == 0 || bb == 0) continue;
        alpha[at(o, k, c)] = std::sqrt(bb / (a * s));
        beta[at(o, k, c)] = std::sqrt(a / (bb * s));
      }
  }

  // Fill the atlases. Every triangle slot's block and every owner's tile are texels of their
  // own (the packing never overlaps them), so the triangles and the owners are filled in
  // parallel; the clip counts are kept per triangle (owner) and summed in order.
  int clamped = 0, clamped_extrapolated = 0;
  const int threads = std::max(1, options.threads);
  std::vector<std::array<int, 2>> counts(static_cast<std::size_t>(std::max(nt, owners)));
  std::map<int, std::vector<int>> tile_src;  // per N: view_tile_sources
  for (int n : res)
    if (!tile_src.count(n)) tile_src[n] = view_tile_sources(n);
  // What a stored value is: a factor value, a hypotenuse extrapolation, or a copy of one of
  // those (a copy's clipping was already counted with its source).
  enum class Kind { own, extrapolated, copy };
  auto store = [&](std::array<int, 2>& clips, Atlas* parts, int w, int x, int y, int c, double v, Kind kind) {
    if (v > 1 + kClipSlack || v < -1 - kClipSlack) {
      if (kind == Kind::own) ++clips[0];
      else if (kind == Kind::extrapolated) ++clips[1];
    }
    const std::size_t idx = (static_cast<std::size_t>(y) * w + x) * 3 + c;
    const double pos = std::max(v, 0.0), neg = std::max(-v, 0.0);
    parts[0].values[idx] = static_cast<float>(pos);
    parts[1].values[idx] = static_cast<float>(neg);
    parts[0].rgb[idx] = quantize(pos);
    parts[1].rgb[idx] = quantize(neg);
  };
  auto sum_counts = [&](int n) {
    for (int i = 0; i < n; ++i) {
      clamped += counts[i][0];
      clamped_extrapolated += counts[i][1];
    }
  };
  // A filled atlas pair (positive, negative part): an all-zero part is dropped, the others
  // named and, without keep_float, stripped of their float values.
  const char* sign_name[2] = {"pos", "neg"};
  auto finish_pair = [&](Atlas* pair, const char* kind, int k) {
    for (int sg = 0; sg < 2; ++sg) {
      Atlas& a = pair[sg];
      if (a.height == 0 || all_zero(a)) {
        a = Atlas{};
        continue;
      }
      if (!options.keep_float) a.values.clear();
      a.file = std::string(kind) + "_" + std::to_string(k) + "_" + sign_name[sg] + ".png";
    }
  };
  // Every term's surface atlases first, then the view atlases: the surface factors, the
  // largest of the factors, are read by the first loop only, so surface_factors_done can free
  // them before the view atlases are made (ref/pipeline/README.md "Memory"). Each atlas's
  // texels are the same whichever order the terms and atlases are filled in.
  for (int k = 0; k < K; ++k) {
    BundleTerm& term = b.terms[k];
    term.surface_size = {b.surface_atlas_width, adaptive ? surface_height[k] : b.surface_atlas_height};
    // The term's atlases made (zero-filled) on every thread: the zeroing is the first touch of
    // fresh pages (about 250 MB a term on the bunny, 0.3 s of page faults on one thread).
    parallel_for(2, threads, [&](int sg) {
      term.surface[sg] = make_atlas(term.surface_size[0], term.surface_size[1], true);
    });
    parallel_for(nt, threads, [&](int t) {
      std::array<int, 2>& clips = counts[t];
      clips = {0, 0};
      const int S = b.triangle_size[t];
      for (int j = 0; j < b.slots; ++j) {
        const int o = slot_owner[t][j], r0 = slot_row[t][j];
        if (rank[o] <= k) continue;
        const auto& of = factors.owners[o];
        const auto [bx, by] = b.surface_blocks[t][j];
        const int last = aligned(S + 2) - 2;  // S, or beyond it when aligned: a copy of S's
        for (int jj = -1; jj <= last; ++jj)
          for (int ii = -1; ii <= last; ++ii) {
            const BlockTexelSource src = block_texel_source(std::min(ii, S), std::min(jj, S), S);
            for (int c = 0; c < 3; ++c) {
              double v = 0;
              if (of.surface[c].rows() > 0)  // (an owner without texels has no rows)
                for (int q = 0; q < src.count; ++q)
                  v += src.weight[q] * static_cast<double>(of.surface[c](r0 + src.texel[q], k));
              const bool own = ii >= 0 && jj >= 0 && ii + jj <= S - 1;
              const bool beyond = ii > S || jj > S;
              store(clips, term.surface.data(), b.surface_atlas_width, bx + ii, by + jj, c,
                    (factors.method == factor::Method::nmf ? std::max(v, 0.0) : v) * alpha[at(o, k, c)],
                    own ? Kind::own : src.count > 1 && !beyond ? Kind::extrapolated : Kind::copy);
            }
          }
      }
    });
    sum_counts(nt);
    finish_pair(term.surface.data(), "surface", k);
  }
  if (options.surface_factors_done) options.surface_factors_done();
  for (int k = 0; k < K; ++k) {
    BundleTerm& term = b.terms[k];
    term.view_size = {b.view_atlas_width, adaptive ? view_height[k] : b.view_atlas_height};
    parallel_for(2, threads, [&](int sg) {
      term.view[sg] = make_atlas(term.view_size[0], term.view_size[1], true);
    });
    parallel_for(owners, threads, [&](int o) {
      std::array<int, 2>& clips = counts[o];
      clips = {0, 0};
      if (rank[o] <= k) return;
      const auto& of = factors.owners[o];
      const auto [tx, ty] = b.view_tiles[o];
      const int N = res[o], side = tile[o];
      const std::vector<int>& src = tile_src.at(N);
      for (int v = 0; v < lay[o]; ++v)
        for (int u = 0; u < lay[o]; ++u)
          for (int c = 0; c < 3; ++c) {
            // Beyond the tile (aligned layout): a copy of its last row and column.
            const int cell = src[std::min(v, side - 1) * side + std::min(u, side - 1)];
            const double val = of.view[c].rows() > 0
                                   ? static_cast<double>(of.view[c](cell, k)) *
                                         beta[at(o, k, c)]
                                   : 0.0;
            const int i = u - 1, j = v - 1;
            const bool own = u < side && v < side && i >= 0 && j >= 0 && i < N && j < N &&
                             view_cell_used(j * N + i, N);
            store(clips, term.view.data(), b.view_atlas_width, tx + u, ty + v, c, val, own ? Kind::own : Kind::copy);
          }
    });
    sum_counts(owners);
    finish_pair(term.view.data(), "view", k);
  }
  b.clamped_values = clamped;
  b.clamped_extrapolated = clamped_extrapolated;

  // Pass plan.
  b.passes.push_back(BundlePass{BundlePass::Kind::depth, 0, 0, Sign::pos, Sign::pos,
                                raster::Blend::none});
  auto add_pass = [&](int k, int j, Sign s, Sign v, raster::Blend blend) {
    if (!b.terms[k].surface[static_cast<int>(s)].present() ||
        !b.terms[k].view[static_cast<int>(v)].present())
      return;
    if (adaptive && pass_triangles(b, k, j).empty()) return;  // no triangle has the term
    b.passes.push_back(BundlePass{BundlePass::Kind::term, k, j, s, v, blend});
  };
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < b.slots; ++j) {
      add_pass(k, j, Sign::pos, Sign::pos, raster::Blend::add);
      add_pass(k, j, Sign::neg, Sign::neg, raster::Blend::add);
    }
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < b.slots; ++j) {
      add_pass(k, j, Sign::pos, Sign::neg, raster::Blend::reverse_subtract);
      add_pass(k, j, Sign::neg, Sign::pos, raster::Blend::reverse_subtract);
    }
  return b;
}

}  // namespace lfm
