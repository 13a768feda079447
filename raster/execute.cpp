#include "raster/execute.h"

#include "raster/blend.h"
#include "raster/combine.h"
#include "raster/interpolate.h"
#include "raster/setup.h"
#include "raster/texture_sample.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <thread>

namespace lfm::raster {

namespace {

// The framebuffer is split into bands of rows; one thread owns a band at a time, and within a
// band fragments are processed in submission order, so the result never depends on threads.
constexpr int kBandRows = 16;

constexpr std::uint8_t kTileClear = 0, kTileCached = 1, kTileStored = 2;

// Moves the colour tile holding (px, py) into softpipe's cache (sp_tile_cache.c
// sp_find_cached_tile): the tile in its slot is written back as 8-bit values, and the new
// tile is read from 8-bit values, or set to the float clear colour if it was never loaded.
void touch_tile(struct Frame& frame, int px, int py);

// One fragment: its pixel, its primitive and, for exact interpolation, its corner weights.
struct Fragment {
  int px, py;
  std::uint32_t prim;
  CornerWeights cw;
};

struct Frame {
  const DrawList& list;
  const Profile& profile;
  SetupResult setup;
  Framebuffer fb;
  std::vector<float> color_float;  // BlendArithmetic::float_buffer only
  std::int64_t one = 0;            // one pixel in subpixel units
  // Plane interpolation: per pass, the texture-coordinate planes of every primitive of every
  // entry; entry k's primitives start at plane_first[pass][k].
  std::vector<std::vector<TexcoordPlanes>> planes;
  std::vector<std::vector<std::uint32_t>> plane_first;
  // softpipe's colour tile cache, simulated when two tiles of the framebuffer share a slot
  // (then fragments run in submission order on one thread).
  bool tile_cache = false;
  int tiles_x = 0;
  std::vector<std::uint8_t> tile_state;  // kTileClear, kTileCached, kTileStored
  std::vector<int> slot_tile;            // tile held by each cache slot, -1 for none
};

// Visits every pixel of `prim` in rows [row0, row1] that its coverage model covers, in
// scanline order, with the three unbiased edge values there (edge_functions only).
template <typename Visit>
void rasterize(const Frame& frame, const Primitive& prim, int row0, int row1, Visit&& visit) {
  const int y0 = std::max(prim.y0, row0), y1 = std::min(prim.y1, row1);
  if (y0 > y1) return;
  if (frame.profile.coverage == Coverage::edge_functions) {
    const std::int64_t X0 = sample_point(frame.profile, prim.x0);
    std::int64_t step[3];
    for (int i = 0; i < 3; ++i) step[i] = prim.edge[i].a * frame.one;
    for (int py = y0; py <= y1; ++py) {
      const std::int64_t Y = sample_point(frame.profile, py);
      std::int64_t e[3];
      for (int i = 0; i < 3; ++i) e[i] = edge_value(prim.edge[i], X0, Y);
      for (int px = prim.x0; px <= prim.x1; ++px) {
        if (e[0] >= prim.edge[0].bias && e[1] >= prim.edge[1].bias && e[2] >= prim.edge[2].bias)
          visit(px, py, e);
        for (int i = 0; i < 3; ++i) e[i] += step[i];
      }
    }
    return;
  }
  // softpipe sp_setup.c subtriangle(): the lower part between emaj and ebot, then the upper
  // part between emaj (its start advanced by the lower part's lines) and etop.
  const int sy1 = static_cast<int>(prim.ebot.sy);
  const int sy2 = static_cast<int>(prim.etop.sy);
  const float emaj_sx2 = prim.emaj.sx + static_cast<float>(prim.ebot.lines) * prim.emaj.dxdy;
  for (int py = y0; py <= y1; ++py) {
    const ScanEdge* other;
    float maj_sx;
    int y;
    if (py - sy1 < prim.ebot.lines && py >= sy1) {
      other = &prim.ebot;
      maj_sx = prim.emaj.sx;
      y = py - sy1;
    } else if (py >= sy2 && py - sy2 < prim.etop.lines) {
      other = &prim.etop;
      maj_sx = emaj_sx2;
      y = py - sy2;
    } else {
      continue;
    }
    const float fy = static_cast<float>(y);
    const float maj_x = maj_sx + fy * prim.emaj.dxdy;
    const float other_x = other->sx + fy * other->dxdy;
    const float lx = prim.emaj_left ? maj_x : other_x;
    const float rx = prim.emaj_left ? other_x : maj_x;
    auto to_int = [](float v) {  // C's (int) truncation, kept in range
      return static_cast<int>(std::clamp(v, -1e9f, 1e9f));
    };
    const int left = std::max(to_int(lx), prim.x0);
    const int right = std::min(to_int(rx), prim.x1 + 1);
    for (int px = left; px < right; ++px) visit(px, py, nullptr);
  }
}

void texcoord_at(const Frame& frame, const Pass& pass, std::size_t k, const Fragment& f, int unit,
                 double& s, double& t) {
  const Primitive& prim = frame.setup.primitives[f.prim];
  FragmentTexcoord tc{};
  if (frame.profile.interpolation == Interpolation::exact_double) {
    tc = texcoord_exact(f.cw, unit == 0 ? &pass.texcoord0[3 * k] : &pass.texcoord1[3 * k]);
  } else {
    const std::size_t pass_index = static_cast<std::size_t>(&pass - frame.list.passes.data());
    const TexcoordPlanes& tp =
        frame.planes[pass_index][frame.plane_first[pass_index][k] +
                                 (f.prim - frame.setup.first[prim.triangle])];
    tc = frame.profile.interpolation == Interpolation::plane_llvmpipe
             ? texcoord_llvmpipe(prim, tp, unit, f.px, f.py)
             : texcoord_softpipe(prim, tp, unit, f.px, f.py);
  }
  s = tc.s;
  t = tc.t;
}

SampledTexel sample_unit(const Frame& frame, const Texture& tex, double s, double t) {
  SampledTexel out;
  if (frame.profile.addressing == TexelAddressing::float_weights) {
    out.q = sample_texture(tex, frame.profile, s, t, out.f);
  } else {
    out.q = sample_texture(tex, frame.profile, s, t);
    if (frame.profile.product == ProductRounding::float32)
      for (int c = 0; c < 4; ++c) out.f[c] = texel_to_float(out.q.rgba[c]);
  }
  return out;
}

// Shades one fragment of pass entry `k` and blends it into the framebuffer.
void shade(Frame& frame, const Pass& pass, std::size_t k, const Fragment& f) {
  const DrawList& list = frame.list;
  double s, t;
  texcoord_at(frame, pass, k, f, 0, s, t);
  const SampledTexel t0 = sample_unit(frame, list.textures[pass.texture0], s, t);
  SampledTexel t1{{{255, 255, 255, 255}}, {1, 1, 1, 1}};
  if (pass.combine == Combine::modulate) {
    texcoord_at(frame, pass, k, f, 1, s, t);
    t1 = sample_unit(frame, list.textures[pass.texture1], s, t);
  }
  const FragmentColor color = combine(frame.profile, pass.combine, pass.rgb_scale, t0, t1);
  const std::size_t i = static_cast<std::size_t>(f.py) * frame.fb.width + f.px;
  if (frame.profile.blend == BlendArithmetic::float_buffer) {
    blend_float(pass.blend, color, &frame.color_float[i * 4]);
  }
  else
    blend(frame.profile, pass.blend, color, &frame.fb.color[i * 4]);
  std::uint8_t& n = frame.fb.writes[i];
  if (n < 255) ++n;
}

template <typename Pixel>
void for_tile_pixels(const Frame& frame, int tile, Pixel&& pixel) {
  const int size = frame.profile.float_tile_size;
  const int x0 = (tile % frame.tiles_x) * size, y0 = (tile / frame.tiles_x) * size;
  for (int y = y0; y < std::min(y0 + size, frame.fb.height); ++y)
    for (int x = x0; x < std::min(x0 + size, frame.fb.width); ++x)
      pixel((static_cast<std::size_t>(y) * frame.fb.width + x) * 4);
}

void write_back_tile(Frame& frame, int tile) {
  for_tile_pixels(frame, tile, [&](std::size_t i) {
    for (int c = 0; c < 4; ++c) frame.fb.color[i + c] = float_to_unorm8(frame.profile, frame.color_float[i + c]);
  });
  frame.tile_state[tile] = kTileStored;
}

void touch_tile(Frame& frame, int px, int py) {
  const Profile& p = frame.profile;
  const int tx = px / p.float_tile_size, ty = py / p.float_tile_size;
  const int tile = ty * frame.tiles_x + tx;
  if (frame.tile_state[tile] == kTileCached) return;
  const int slot = (tx + ty * p.float_tile_row_stride) % p.float_tile_slots;
  if (frame.slot_tile[slot] >= 0) write_back_tile(frame, frame.slot_tile[slot]);
  if (frame.tile_state[tile] == kTileStored)
    for_tile_pixels(frame, tile, [&](std::size_t i) {
      for (int c = 0; c < 4; ++c) frame.color_float[i + c] = texel_to_float(frame.fb.color[i + c]);
    });
  // A tile never loaded still holds the float clear colour (color_float's initial value).
  frame.tile_state[tile] = kTileCached;
  frame.slot_tile[slot] = tile;
}

// True when two tiles of a width x height framebuffer map to the same cache slot.
bool tiles_conflict(const Profile& p, int width, int height) {
  const int tx = (width + p.float_tile_size - 1) / p.float_tile_size;
  const int ty = (height + p.float_tile_size - 1) / p.float_tile_size;
  std::vector<char> used(p.float_tile_slots, 0);
  for (int y = 0; y < ty; ++y)
    for (int x = 0; x < tx; ++x) {
      char& u = used[(x + y * p.float_tile_row_stride) % p.float_tile_slots];
      if (u) return true;
      u = 1;
    }
  return false;
}

// The depth test of GL spec 17.3.4 for the three modes a pass can name.
inline bool depth_test(DepthMode mode, std::uint32_t z, std::uint32_t& stored) {
  switch (mode) {
    case DepthMode::off: return true;
    case DepthMode::less_write:
      if (z < stored) {
        stored = z;
        return true;
      }
      return false;
    case DepthMode::equal: return z == stored;
  }
  return false;
}

Fragment make_fragment(const Frame& frame, std::uint32_t p, const Primitive& prim, int px, int py,
                       const std::int64_t* e) {
  Fragment f{px, py, p, {{0, 0, 0}}};
  if (frame.profile.interpolation == Interpolation::exact_double) f.cw = corner_weights(prim, e);
  return f;
}

// One pass over rows [row0, row1], exactly as a GL driver executes it.
void run_pass(Frame& frame, const Pass& pass, int row0, int row1) {
  for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
    const std::uint32_t tri = pass.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      rasterize(frame, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        // softpipe looks the colour tile up for every rasterized quad, also those the depth
        // test then kills (sp_quad_blend.c fetches the tile of a batch's first quad); measured:
        // touching only for passing fragments leaves whole tiles off by one.
        if (frame.tile_cache) touch_tile(frame, px, py);
        if (pass.depth != DepthMode::off) {
          std::uint32_t& stored = frame.fb.depth[static_cast<std::size_t>(py) * frame.fb.width + px];
          if (!depth_test(pass.depth, fragment_depth(frame.profile, prim, e, px, py), stored)) return;
        }
        shade(frame, pass, k, make_fragment(frame, p, prim, px, py, e));
      });
    }
  }
}

// Runs `work(band)` for every band on `threads` threads; bands are independent.
template <typename Work>
void for_each_band(int bands, int threads, Work&& work) {
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int b = next.fetch_add(1); b < bands; b = next.fetch_add(1)) work(b);
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

// The fused shortcut applies when pass 0 resolves visibility (LESS with writes) and every
// later pass is an EQUAL pass over triangles of pass 0, each at most once: then the fragments
// of a later pass at a pixel are exactly the pass-0 winner's, unless another fragment had the
// winner's depth (a tie), in which case that band is executed pass by pass.
bool fused_applies(const DrawList& list, std::vector<std::vector<std::int32_t>>& entry_of) {
  if (list.passes.empty() || list.passes[0].depth != DepthMode::less_write) return false;
  std::vector<char> in_pass0(list.triangles.size(), 0);
  for (std::uint32_t t : list.passes[0].triangles) in_pass0[t] = 1;
  entry_of.assign(list.passes.size(), {});
  for (std::size_t p = 1; p < list.passes.size(); ++p) {
    const Pass& pass = list.passes[p];
    if (pass.depth != DepthMode::equal) return false;
    entry_of[p].assign(list.triangles.size(), -1);
    for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
      const std::uint32_t t = pass.triangles[k];
      if (!in_pass0[t] || entry_of[p][t] >= 0) return false;
      entry_of[p][t] = static_cast<std::int32_t>(k);
    }
  }
  return true;
}

void run_fused_band(Frame& frame, const std::vector<std::vector<std::int32_t>>& entry_of, int row0,
                    int row1) {
  const DrawList& list = frame.list;
  const int width = frame.fb.width;
  const std::size_t n = static_cast<std::size_t>(row1 - row0 + 1) * width;
  // Per pixel of the band: the fragment that won pass 0.
  std::vector<Fragment> winner(n, Fragment{0, 0, ~0u, {{0, 0, 0}}});
  bool tie = false;
  const Pass& first = list.passes[0];
  for (std::size_t k = 0; k < first.triangles.size(); ++k) {
    const std::uint32_t tri = first.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      rasterize(frame, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        std::uint32_t& stored = frame.fb.depth[static_cast<std::size_t>(py) * width + px];
        const std::uint32_t z = fragment_depth(frame.profile, prim, e, px, py);
        if (z == stored) tie = true;  // an EQUAL pass would accept this fragment too
        if (!depth_test(DepthMode::less_write, z, stored)) return;
        const Fragment f = make_fragment(frame, p, prim, px, py, e);
        winner[static_cast<std::size_t>(py - row0) * width + px] = f;
        shade(frame, first, k, f);
      });
    }
  }
  if (tie) {
    for (std::size_t p = 1; p < list.passes.size(); ++p) run_pass(frame, list.passes[p], row0, row1);
    return;
  }
  for (const Fragment& f : winner) {
    if (f.prim == ~0u) continue;
    const std::uint32_t tri = frame.setup.primitives[f.prim].triangle;
    for (std::size_t p = 1; p < list.passes.size(); ++p) {
      const std::int32_t k = entry_of[p][tri];
      if (k >= 0) shade(frame, list.passes[p], static_cast<std::size_t>(k), f);
    }
  }
}

void setup_pass_planes(Frame& frame) {
  const DrawList& list = frame.list;
  frame.planes.resize(list.passes.size());
  frame.plane_first.resize(list.passes.size());
  for (std::size_t p = 0; p < list.passes.size(); ++p) {
    const Pass& pass = list.passes[p];
    auto& planes = frame.planes[p];
    auto& first = frame.plane_first[p];
    first.resize(pass.triangles.size());
    for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
      const std::uint32_t tri = pass.triangles[k];
      first[k] = static_cast<std::uint32_t>(planes.size());
      for (std::uint32_t q = frame.setup.first[tri]; q < frame.setup.first[tri + 1]; ++q) {
        const Primitive& prim = frame.setup.primitives[q];
        TexcoordPlanes tp;
        for (int unit = 0; unit < 2; ++unit) {
          const std::vector<TexCoord>& tc = unit == 0 ? pass.texcoord0 : pass.texcoord1;
          if (tc.size() < 3 * (k + 1)) continue;
          const float cs[3] = {tc[3 * k].s, tc[3 * k + 1].s, tc[3 * k + 2].s};
          const float ct[3] = {tc[3 * k].t, tc[3 * k + 1].t, tc[3 * k + 2].t};
          float vs[3], vt[3];
          primitive_vertex_values(prim, frame.setup.recipes, cs, vs);
          primitive_vertex_values(prim, frame.setup.recipes, ct, vt);
          tp.s[unit] = perspective_plane(frame.profile, prim, vs);
          tp.t[unit] = perspective_plane(frame.profile, prim, vt);
        }
        planes.push_back(tp);
      }
    }
  }
}

}  // namespace

Framebuffer execute(const DrawList& list, const Profile& profile, const ExecuteOptions& options) {
  if (std::string error = validate(list); !error.empty()) throw std::invalid_argument(error);
  if (std::string error = check_profile(profile); !error.empty())
    throw std::invalid_argument("profile " + profile.name + ": " + error);
  Frame frame{list, profile, setup_triangles(list, profile),
              Framebuffer(list.width, list.height, list.clear_color.data(),
                          depth_to_unorm(list.clear_depth)),
              {}, std::int64_t{1} << profile.subpixel_bits, {}, {}};
  if (profile.blend == BlendArithmetic::float_buffer) {
    // The clear colour as glClearColor(c / 255.0f) leaves it in softpipe's float tiles.
    frame.color_float.resize(frame.fb.color.size());
    for (std::size_t i = 0; i < frame.color_float.size(); ++i)
      frame.color_float[i] = static_cast<float>(list.clear_color[i % 4]) / 255.0f;
  }
  if (profile.interpolation != Interpolation::exact_double) setup_pass_planes(frame);
  frame.tile_cache = profile.blend == BlendArithmetic::float_buffer &&
                     tiles_conflict(profile, list.width, list.height);
  if (frame.tile_cache) {
    frame.tiles_x = (list.width + profile.float_tile_size - 1) / profile.float_tile_size;
    const int tiles_y = (list.height + profile.float_tile_size - 1) / profile.float_tile_size;
    frame.tile_state.assign(static_cast<std::size_t>(frame.tiles_x) * tiles_y, kTileClear);
    frame.slot_tile.assign(profile.float_tile_slots, -1);
  }
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // With the tile cache simulated, the whole frame is one band: fragments in submission order.
  const int band_rows = frame.tile_cache ? list.height : kBandRows;
  const int bands = (list.height + band_rows - 1) / band_rows;
  threads = std::max(1, std::min(threads, bands));
  std::vector<std::vector<std::int32_t>> entry_of;
  const bool fused = options.executor == Executor::fused && !frame.tile_cache &&
                     fused_applies(list, entry_of);
  for_each_band(bands, threads, [&](int band) {
    const int row0 = band * band_rows;
    const int row1 = std::min(list.height - 1, row0 + band_rows - 1);
    if (fused) {
      run_fused_band(frame, entry_of, row0, row1);
    } else {
      for (const Pass& pass : list.passes) run_pass(frame, pass, row0, row1);
    }
  });
  if (frame.tile_cache) {
    // glFinish flushes the cache: every cached tile is written back.
    for (std::size_t t = 0; t < frame.tile_state.size(); ++t)
      if (frame.tile_state[t] == kTileCached) write_back_tile(frame, static_cast<int>(t));
  } else if (profile.blend == BlendArithmetic::float_buffer) {
    for (std::size_t i = 0; i < frame.color_float.size(); ++i)
      frame.fb.color[i] = float_to_unorm8(profile, frame.color_float[i]);
  }
  return std::move(frame.fb);
}

}  // namespace lfm::raster
