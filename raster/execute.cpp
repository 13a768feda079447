#include "raster/execute.h"

#include "raster/blend.h"
#include "raster/combine.h"
#include "raster/interpolate.h"
#include "raster/setup.h"
#include "raster/texture_sample.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

namespace lfm::raster {

namespace {

// The framebuffer is split into bands of rows; one thread owns a band at a time, and within a
// band fragments are processed in submission order, so the result never depends on threads.
constexpr int kBandRows = 16;

// Per-thread scratch lives in whole cache lines of its own: two threads' small buffers that
// shared a line would make every write of one evict the other's copy (false sharing). With
// glibc's allocator where the buffers landed depended on unrelated earlier allocations, so
// the 2-thread fused frame took 30% longer or not depending on the command line's length.
constexpr std::size_t kCacheLine = 64;

template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  static std::size_t bytes(std::size_t n) { return (n * sizeof(T) + kCacheLine - 1) / kCacheLine * kCacheLine; }
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(bytes(n), std::align_val_t{kCacheLine}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t{kCacheLine}); }
  template <typename U>
  bool operator==(const CacheLineAllocator<U>&) const { return true; }
};
template <typename T>
using ScratchVector = std::vector<T, CacheLineAllocator<T>>;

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
// rasterize for Coverage::edge_functions (the edge values are never null).
template <typename Visit>
void rasterize_edges(const Frame& frame, const Primitive& prim, int row0, int row1, Visit&& visit) {
  const int y0 = std::max(prim.y0, row0), y1 = std::min(prim.y1, row1);
  if (y0 > y1) return;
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
}

template <typename Visit>
void rasterize(const Frame& frame, const Primitive& prim, int row0, int row1, Visit&& visit) {
  if (frame.profile.coverage == Coverage::edge_functions) {
    rasterize_edges(frame, prim, row0, row1, visit);
    return;
  }
  const int y0 = std::max(prim.y0, row0), y1 = std::min(prim.y1, row1);
  if (y0 > y1) return;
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
  // exact_double implies edge_functions coverage (check_profile), so e is never null here.
  if (frame.profile.interpolation == Interpolation::exact_double && e) f.cw = corner_weights(prim, e);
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

// ---- The fused executor's kernel for the exact model's arithmetic ----
// The same operations, in the same order, as texcoord_exact, sample_texture
// (fixed_point_double addressing, exact_sum bilinear), combine (exact products) and blend
// (unorm8_saturate) above, with every profile and pass choice resolved once per frame instead
// of once per fragment, and a pixel's colour kept in registers over all of its passes.

// The exact kernel needs these profile fields; every other field only matters for setup,
// coverage and depth, which the kernel leaves to the shared code.
bool exact_kernel_applies(const Profile& p) {
  // bilinear_weight_bits <= 11 keeps the weighted sum of four texels (255 * 2^(2n)) within a
  // signed 32-bit int, so an RGB8 texel's alpha of 255 filters to exactly 255.
  constexpr int kMaxKernelWeightBits = 11;
  return p.interpolation == Interpolation::exact_double &&
         p.addressing == TexelAddressing::fixed_point_double &&
         p.bilinear == BilinearBlend::exact_sum && p.product == ProductRounding::exact &&
         p.blend == BlendArithmetic::unorm8_saturate && p.bilinear_weight_bits <= kMaxKernelWeightBits;
}

struct TexView {
  const std::uint8_t* texels = nullptr;
  int width = 0, height = 0;
  bool rgba = false, bilinear = false;
  double size[2] = {0, 0};       // width, height
  double max_index[2] = {0, 0};  // width - 1, height - 1
  // The last byte offset from which 8 bytes can be loaded (negative for tiny textures).
  std::ptrdiff_t last_load = -1;
};

// One pass as the exact kernel reads it.
struct ExactPass {
  TexView tex0, tex1;
  const TexCoord* tc0 = nullptr;  // the pass's texcoord0, three per entry
  const TexCoord* tc1 = nullptr;
  bool modulate = false;
  std::uint32_t rgb_scale = 1;
  Blend blend = Blend::none;
  int mode = 0;  // 3 * modulate + blend: selects shade_taps_mode
  // Both textures side by side, for addressing a MODULATE pass's two lookups at once:
  // (width0, height0, width1, height1), the largest indices, and (bytes per texel, bytes per
  // row) of each.
  double size4[4] = {0, 0, 0, 0};
  double max4[4] = {0, 0, 0, 0};
  std::int32_t stride4[4] = {0, 0, 0, 0};
};

TexView tex_view(const Texture& t) {
  return TexView{t.texels.data(),
                 t.width,
                 t.height,
                 t.format == TextureFormat::rgba8,
                 t.filter == Filter::bilinear,
                 {static_cast<double>(t.width), static_cast<double>(t.height)},
                 {static_cast<double>(t.width - 1), static_cast<double>(t.height - 1)},
                 static_cast<std::ptrdiff_t>(t.texels.size()) - 8};
}

// The fixed-point texel grid: texcoord_frac_bits f and bilinear_weight_bits n, with the
// powers of two the vectorized addressing multiplies by (all exact).
struct Grid {
  int f, n;
  double scale, inv_scale, inv_weight_step;  // 2^f, 2^-f, 2^-(f - n)
  bool vector_filter;                         // filter_vec's float step is exact: n <= 8
  explicit Grid(const Profile& p)
      : f(p.texcoord_frac_bits),
        n(p.bilinear_weight_bits),
        scale(static_cast<double>(std::int64_t{1} << f)),
        inv_scale(1.0 / scale),
        inv_weight_step(1.0 / static_cast<double>(std::int64_t{1} << (f - n))),
        vector_filter(n <= 8) {}
};

// One texture lookup split in two: where its texels are and with which weights (computed from
// the texture coordinate), then the filtering. Splitting lets the executor work out every
// lookup of a pixel, and start loading its texels, before it filters the previous pixel's.
struct Tap {
  const std::uint8_t* p0 = nullptr;  // texel (i0, j0)
  const std::uint8_t* p1 = nullptr;  // texel (i0, j1)
  std::uint32_t di = 0;              // bytes from texel i0 to texel i1 of the same row
  int wu = 0, wv = 0;                // bilinear weights of i1 and j1 (nearest: 0, 0)
};

// The addressing half of sample_texture for fixed_point_double addressing; `f` is
// texcoord_frac_bits, `n` bilinear_weight_bits.
inline Tap address_exact(const TexView& tex, double s, double t, int f, int n) {
  const int ch = tex.rgba ? 4 : 3;
  const std::size_t row = static_cast<std::size_t>(tex.width) * ch;
  Tap tap;
  if (!tex.bilinear) {
    // Nearest filtering is the bilinear sum with all weight on texel (i0, j0): with weights
    // 0, 0, (v * 2^2n + 2^(2n-1)) >> 2n is v.
    const int i = nearest_index(s, tex.width), j = nearest_index(t, tex.height);
    tap.p0 = tap.p1 = tex.texels + j * row + static_cast<std::size_t>(i) * ch;
    return tap;
  }
  const std::int64_t U = bilinear_fixed(s, tex.width, f);
  const std::int64_t V = bilinear_fixed(t, tex.height, f);
  const std::int64_t iu = U >> f, iv = V >> f;  // arithmetic shift: floor
  tap.wu = static_cast<int>((U & ((std::int64_t{1} << f) - 1)) >> (f - n));
  tap.wv = static_cast<int>((V & ((std::int64_t{1} << f) - 1)) >> (f - n));
  const int i0 = clamp_index(iu, tex.width), i1 = clamp_index(iu + 1, tex.width);
  const int j0 = clamp_index(iv, tex.height), j1 = clamp_index(iv + 1, tex.height);
  tap.p0 = tex.texels + j0 * row + static_cast<std::size_t>(i0) * ch;
  tap.p1 = tex.texels + j1 * row + static_cast<std::size_t>(i0) * ch;
  tap.di = static_cast<std::uint32_t>((i1 - i0) * ch);
  return tap;
}

inline void prefetch_tap(const Tap& tap) {
  __builtin_prefetch(tap.p0);
  __builtin_prefetch(tap.p1);
}

// The filtering half: exact_sum blending of the four texels, one rounding. An RGB8 texel's
// alpha is 255, and the weights sum to 2^(2n), so its filtered alpha is 255.
inline void filter_exact(const Tap& tap, bool rgba, int n, std::uint32_t out[4]) {
  const int one = 1 << n;
  const int w00 = (one - tap.wu) * (one - tap.wv), w10 = tap.wu * (one - tap.wv);
  const int w01 = (one - tap.wu) * tap.wv, w11 = tap.wu * tap.wv;
  const int half = 1 << (2 * n - 1);
  const std::uint8_t *p00 = tap.p0, *p10 = tap.p0 + tap.di;
  const std::uint8_t *p01 = tap.p1, *p11 = tap.p1 + tap.di;
  for (int c = 0; c < 3; ++c)
    out[c] = static_cast<std::uint32_t>(
        (p00[c] * w00 + p10[c] * w10 + p01[c] * w01 + p11[c] * w11 + half) >> (2 * n));
  out[3] = rgba ? static_cast<std::uint32_t>(
                      (p00[3] * w00 + p10[3] * w10 + p01[3] * w01 + p11[3] * w11 + half) >> (2 * n))
                : 255u;
}

// The lookups of pass entry `k` at corner weights `cw` (texture 1's only for MODULATE).
#if defined(__SSE2__)
// The same computations on (s, t) as one pair of doubles (SSE2 lanes round exactly as scalar
// double operations do).

// floor(x) for |x| < 2^51, in double: adding and subtracting 1.5 * 2^52 rounds to the nearest
// integer, and that is one too high where it exceeds x.
inline __m128d floor_pd(__m128d x) {
  const __m128d magic = _mm_set1_pd(6755399441055744.0);  // 1.5 * 2^52
  const __m128d r = _mm_sub_pd(_mm_add_pd(x, magic), magic);
  return _mm_sub_pd(r, _mm_and_pd(_mm_cmpgt_pd(r, x), _mm_set1_pd(1.0)));
}

// std::clamp(v, lo, hi) per lane, NaN passed through as std::clamp does: maxpd(a, b) is
// a > b ? a : b and minpd(a, b) is a < b ? a : b.
inline __m128d clamp_pd(__m128d v, __m128d lo, __m128d hi) {
  return _mm_min_pd(hi, _mm_max_pd(lo, v));
}

// texcoord_exact: ((l0 * c0) + (l1 * c1)) + (l2 * c2) on (s, t).
inline __m128d texcoord_pd(const __m128d l[3], const TexCoord* corner) {
  auto load = [](const TexCoord& c) {
    return _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&c))));
  };
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(l[0], load(corner[0])), _mm_mul_pd(l[1], load(corner[1]))),
                    _mm_mul_pd(l[2], load(corner[2])));
}

// address_exact on (s, t). Bilinear: bilinear_fixed's U = floor(u * 2^f + 1/2) stays a double
// (|U| < 2^51 after the texcoord clamp), U >> f is floor(U / 2^f), and the fraction's top n
// bits are (U - 2^f floor(U / 2^f)) / 2^(f - n) truncated; all exact in double.
inline Tap address_pd(const TexView& tex, __m128d st, const Grid& g) {
  const int f = g.f, n = g.n;
  if (!tex.bilinear) {
    double v[2];
    _mm_storeu_pd(v, st);
    return address_exact(tex, v[0], v[1], f, n);
  }
  const __m128d lim = _mm_set1_pd(kTexcoordClamp);
  const __m128d x = clamp_pd(st, _mm_sub_pd(_mm_setzero_pd(), lim), lim);
  const __m128d u = _mm_sub_pd(_mm_mul_pd(x, _mm_loadu_pd(tex.size)), _mm_set1_pd(0.5));
  const __m128d y = _mm_add_pd(_mm_mul_pd(u, _mm_set1_pd(g.scale)), _mm_set1_pd(0.5));
  if (_mm_movemask_pd(_mm_cmpunord_pd(y, y))) {  // NaN: the scalar code's conversions
    double v[2];
    _mm_storeu_pd(v, st);
    return address_exact(tex, v[0], v[1], f, n);
  }
  const __m128d U = floor_pd(y);
  const __m128d I = floor_pd(_mm_mul_pd(U, _mm_set1_pd(g.inv_scale)));
  const __m128d frac = _mm_sub_pd(U, _mm_mul_pd(I, _mm_set1_pd(g.scale)));
  const __m128i w = _mm_cvttpd_epi32(_mm_mul_pd(frac, _mm_set1_pd(g.inv_weight_step)));
  const __m128d zero = _mm_setzero_pd(), hi = _mm_loadu_pd(tex.max_index);
  const __m128i i0 = _mm_cvttpd_epi32(clamp_pd(I, zero, hi));
  const __m128i i1 = _mm_cvttpd_epi32(clamp_pd(_mm_add_pd(I, _mm_set1_pd(1.0)), zero, hi));
  const int ch = tex.rgba ? 4 : 3;
  const std::size_t row = static_cast<std::size_t>(tex.width) * ch;
  const int x0 = _mm_cvtsi128_si32(i0), y0 = _mm_cvtsi128_si32(_mm_srli_si128(i0, 4));
  const int x1 = _mm_cvtsi128_si32(i1), y1 = _mm_cvtsi128_si32(_mm_srli_si128(i1, 4));
  Tap tap;
  tap.wu = _mm_cvtsi128_si32(w);
  tap.wv = _mm_cvtsi128_si32(_mm_srli_si128(w, 4));
  tap.p0 = tex.texels + y0 * row + static_cast<std::size_t>(x0) * ch;
  tap.p1 = tex.texels + y1 * row + static_cast<std::size_t>(x0) * ch;
  tap.di = static_cast<std::uint32_t>((x1 - x0) * ch);
  return tap;
}
#endif

// A pixel's corner weights, as the lookups read them.
struct PixelWeights {
#if defined(__SSE2__)
  __m128d l[3];
  explicit PixelWeights(const CornerWeights& cw)
      : l{_mm_set1_pd(cw.l[0]), _mm_set1_pd(cw.l[1]), _mm_set1_pd(cw.l[2])} {}
#else
  CornerWeights cw;
  explicit PixelWeights(const CornerWeights& w) : cw(w) {}
#endif
};

// The lookups of pass entry `k` at a pixel (texture 1's only for MODULATE).
[[gnu::always_inline]] inline void address_pass(const ExactPass& ep, std::size_t k, const PixelWeights& pw, const Grid& g,
                         Tap taps[2]) {
  [[maybe_unused]] const int f = g.f, n = g.n;
#if defined(__SSE2__)
  taps[0] = address_pd(ep.tex0, texcoord_pd(pw.l, ep.tc0 + 3 * k), g);
  if (ep.modulate) taps[1] = address_pd(ep.tex1, texcoord_pd(pw.l, ep.tc1 + 3 * k), g);
#else
  const FragmentTexcoord c0 = texcoord_exact(pw.cw, ep.tc0 + 3 * k);
  taps[0] = address_exact(ep.tex0, c0.s, c0.t, f, n);
  if (ep.modulate) {
    const FragmentTexcoord c1 = texcoord_exact(pw.cw, ep.tc1 + 3 * k);
    taps[1] = address_exact(ep.tex1, c1.s, c1.t, f, n);
  }
#endif
}

#if defined(__SSE2__)
// A pixel's colour while its passes are blended: R, G, B, A in 16-bit lanes 0..3.
using PixelColor = __m128i;
inline PixelColor load_color(const std::uint8_t* d) {
  std::int32_t v;
  std::memcpy(&v, d, 4);
  return _mm_unpacklo_epi8(_mm_cvtsi32_si128(v), _mm_setzero_si128());
}
inline void store_color(PixelColor c, std::uint8_t* d) {
  const std::int32_t v = _mm_cvtsi128_si32(_mm_packus_epi16(c, c));
  std::memcpy(d, &v, 4);
}

// Texels i0 and i1 of one row as 16-bit lanes (i0.r, i1.r, i0.g, i1.g, i0.b, i1.b, i0.a, i1.a),
// from one 8-byte load (the caller checks that it stays inside the texture); an RGB8 texel's
// alpha lane holds the next texel's red, which filter_vec replaces.
inline __m128i texel_pair(const std::uint8_t* p, std::uint32_t di) {
  const __m128i v = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
  const __m128i b = _mm_srl_epi64(v, _mm_cvtsi32_si128(static_cast<int>(8 * di)));
  return _mm_unpacklo_epi8(_mm_unpacklo_epi8(v, b), _mm_setzero_si128());
}

// filter_exact as 16-bit lanes 0..3. The sum of the four weighted texels is computed as
// (t00 (1 - wu) + t10 wu)(1 - wv) + (t01 (1 - wu) + t11 wu) wv, the same integer: the row
// sums in 32-bit integers (pmaddwd), the column step in float, exact for n <= 8 because every
// product and the sum are integers below 255 * 2^(2n) <= 2^24 - 1.
[[gnu::always_inline]] inline __m128i filter_vec(const Tap& tap, const TexView& tex, const Grid& g) {
  if (!g.vector_filter || tap.p1 - tex.texels > tex.last_load) {
    std::uint32_t o[4];
    filter_exact(tap, tex.rgba, g.n, o);
    return _mm_setr_epi16(static_cast<short>(o[0]), static_cast<short>(o[1]),
                          static_cast<short>(o[2]), static_cast<short>(o[3]), 0, 0, 0, 0);
  }
  const int one = 1 << g.n;
  const __m128i wh = _mm_set1_epi32(static_cast<int>((static_cast<unsigned>(tap.wu) << 16) |
                                                     static_cast<unsigned>(one - tap.wu)));
  const __m128i r0 = _mm_madd_epi16(texel_pair(tap.p0, tap.di), wh);
  const __m128i r1 = _mm_madd_epi16(texel_pair(tap.p1, tap.di), wh);
  const __m128 sum = _mm_add_ps(_mm_mul_ps(_mm_cvtepi32_ps(r0), _mm_set1_ps(static_cast<float>(one - tap.wv))),
                                _mm_mul_ps(_mm_cvtepi32_ps(r1), _mm_set1_ps(static_cast<float>(tap.wv))));
  const __m128i q = _mm_srl_epi32(_mm_add_epi32(_mm_cvttps_epi32(sum), _mm_set1_epi32(1 << (2 * g.n - 1))),
                                  _mm_cvtsi32_si128(2 * g.n));
  const __m128i v = _mm_packs_epi32(q, q);
  return tex.rgba ? v : _mm_insert_epi16(v, 255, 3);  // RGB8: alpha 255 (see filter_exact)
}

#if defined(__x86_64__) && defined(__GNUC__)
#define LFM_RASTER_AVX2 1
// The AVX2 kernels run when the CPU has AVX2, unless the environment says
// LFM_RASTER_ISA=sse2: both paths give the same bits, and the test suite runs the executor
// test both ways (tests/CMakeLists.txt) so the SSE2 path is exercised on AVX2 machines too.
inline bool use_avx2() {
  const char* isa = std::getenv("LFM_RASTER_ISA");
  if (isa && std::strcmp(isa, "sse2") == 0) return false;
  return __builtin_cpu_supports("avx2");
}
// address_pd for both lookups of a bilinear MODULATE pass at once, (s0, t0, s1, t1) in one
// AVX register; the same double operations (floor is vroundpd, exact), for CPUs with AVX2
// (checked at run time; no FMA: every multiply and add still rounds on its own).
[[gnu::target("avx2")]] inline void address_pair_avx2(const ExactPass& ep, std::size_t k,
                                                      const __m256d l[3], const Grid& g,
                                                      Tap taps[2]) {
  const TexCoord* c0 = ep.tc0 + 3 * k;
  const TexCoord* c1 = ep.tc1 + 3 * k;
  __m256d c[3];
  for (int i = 0; i < 3; ++i) {  // (s0, t0, s1, t1) of corner i, as doubles
    const __m128i a = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c0 + i));
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c1 + i));
    c[i] = _mm256_cvtps_pd(_mm_castsi128_ps(_mm_unpacklo_epi64(a, b)));
  }
  const __m256d st = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(l[0], c[0]), _mm256_mul_pd(l[1], c[1])),
                                   _mm256_mul_pd(l[2], c[2]));
  const __m256d lim = _mm256_set1_pd(kTexcoordClamp);
  const __m256d x = _mm256_min_pd(lim, _mm256_max_pd(_mm256_sub_pd(_mm256_setzero_pd(), lim), st));
  const __m256d u = _mm256_sub_pd(_mm256_mul_pd(x, _mm256_loadu_pd(ep.size4)), _mm256_set1_pd(0.5));
  const __m256d y = _mm256_add_pd(_mm256_mul_pd(u, _mm256_set1_pd(g.scale)), _mm256_set1_pd(0.5));
  if (_mm256_movemask_pd(_mm256_cmp_pd(y, y, _CMP_UNORD_Q))) {  // NaN: the scalar path
    double v[4];
    _mm256_storeu_pd(v, st);
    taps[0] = address_exact(ep.tex0, v[0], v[1], g.f, g.n);
    taps[1] = address_exact(ep.tex1, v[2], v[3], g.f, g.n);
    return;
  }
  const __m256d U = _mm256_floor_pd(y);
  const __m256d I = _mm256_floor_pd(_mm256_mul_pd(U, _mm256_set1_pd(g.inv_scale)));
  const __m256d frac = _mm256_sub_pd(U, _mm256_mul_pd(I, _mm256_set1_pd(g.scale)));
  const __m128i w = _mm256_cvttpd_epi32(_mm256_mul_pd(frac, _mm256_set1_pd(g.inv_weight_step)));
  const __m256d zero = _mm256_setzero_pd(), hi = _mm256_loadu_pd(ep.max4);
  const __m256d I0 = _mm256_min_pd(hi, _mm256_max_pd(zero, I));
  const __m256d I1 = _mm256_min_pd(hi, _mm256_max_pd(zero, _mm256_add_pd(I, _mm256_set1_pd(1.0))));
  // (i0 * texel bytes, j0 * row bytes, ...): below 2^30, the largest texture's size.
  const __m128i stride = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ep.stride4));
  const __m128i o0 = _mm_mullo_epi32(_mm256_cvttpd_epi32(I0), stride);
  const __m128i o1 = _mm_mullo_epi32(_mm256_cvttpd_epi32(I1), stride);
  const TexView* tv[2] = {&ep.tex0, &ep.tex1};
  const int x0[2] = {_mm_extract_epi32(o0, 0), _mm_extract_epi32(o0, 2)};
  const int y0[2] = {_mm_extract_epi32(o0, 1), _mm_extract_epi32(o0, 3)};
  const int x1[2] = {_mm_extract_epi32(o1, 0), _mm_extract_epi32(o1, 2)};
  const int y1[2] = {_mm_extract_epi32(o1, 1), _mm_extract_epi32(o1, 3)};
  const int wu[2] = {_mm_extract_epi32(w, 0), _mm_extract_epi32(w, 2)};
  const int wv[2] = {_mm_extract_epi32(w, 1), _mm_extract_epi32(w, 3)};
  for (int t = 0; t < 2; ++t) {
    if (!tv[t]->bilinear) {  // nearest: address_exact on this lookup's (s, t)
      double v[4];
      _mm256_storeu_pd(v, st);
      taps[t] = address_exact(*tv[t], v[2 * t], v[2 * t + 1], g.f, g.n);
      continue;
    }
    taps[t].p0 = tv[t]->texels + y0[t] + x0[t];
    taps[t].p1 = tv[t]->texels + y1[t] + x0[t];
    taps[t].di = static_cast<std::uint32_t>(x1[t] - x0[t]);
    taps[t].wu = wu[t];
    taps[t].wv = wv[t];
  }
}

// The lookups of every pass at one pixel (address_pass for each), with MODULATE passes
// addressed two lookups at a time.
[[gnu::target("avx2")]] void address_pixel_avx2(const ExactPass* passes, std::size_t npass,
                                               const std::uint8_t* act, const std::size_t* entry,
                                               const CornerWeights& cw, const Grid& g, Tap* taps) {
  const __m256d l[3] = {_mm256_set1_pd(cw.l[0]), _mm256_set1_pd(cw.l[1]), _mm256_set1_pd(cw.l[2])};
  const PixelWeights pw(cw);
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    if (passes[p].modulate) address_pair_avx2(passes[p], entry[p], l, g, taps + 2 * p);
    else address_pass(passes[p], entry[p], pw, g, taps + 2 * p);
  }
}
#endif

// Filters a pass's lookups, combines them and blends the result into `dst` (exact arithmetic:
// combine's exact products, blend's unorm8_saturate), for one combine and blend mode, in
// 16-bit lanes:
//   MODULATE a * b <= 65025 fits; RGB_SCALE doubles lanes 0..2 with saturation at 65535, and
//   round_div255(x) = (x + 127) / 255 is ((x + 127) * 0x8081) >> 23 for x + 127 < 2^16
//   (checked for all 2^16 values). Where the product times the scale, plus 127, saturates,
//   the exact quotient is at least 257 and the computed one 257: both clamp to 255.
template <bool Modulate, Blend Mode>
inline void shade_taps_mode(const ExactPass& ep, const Tap taps[2], const Grid& g, PixelColor& dst) {
  const __m128i a = filter_vec(taps[0], ep.tex0, g);
  __m128i x = Modulate ? _mm_mullo_epi16(a, filter_vec(taps[1], ep.tex1, g)) : a;
  const __m128i rgb = _mm_setr_epi16(-1, -1, -1, 0, 0, 0, 0, 0);
  for (std::uint32_t sc = ep.rgb_scale; sc > 1; sc >>= 1) x = _mm_adds_epu16(x, _mm_and_si128(x, rgb));
  if (Modulate)
    x = _mm_srli_epi16(_mm_mulhi_epu16(_mm_adds_epu16(x, _mm_set1_epi16(127)),
                                       _mm_set1_epi16(static_cast<short>(0x8081))),
                       7);
  const __m128i src = _mm_min_epi16(x, _mm_set1_epi16(255));
  if (Mode == Blend::add) dst = _mm_min_epi16(_mm_adds_epu16(dst, src), _mm_set1_epi16(255));
  else if (Mode == Blend::reverse_subtract) dst = _mm_subs_epu16(dst, src);
  else dst = src;
}
#else
struct PixelColor {
  std::uint32_t c[4];
};
inline PixelColor load_color(const std::uint8_t* d) { return PixelColor{{d[0], d[1], d[2], d[3]}}; }
inline void store_color(const PixelColor& c, std::uint8_t* d) {
  for (int q = 0; q < 4; ++q) d[q] = static_cast<std::uint8_t>(c.c[q]);
}

// Filters a pass's lookups, combines them and blends the result into `dst` (exact arithmetic:
// combine's exact products, blend's unorm8_saturate), for one combine and blend mode.
template <bool Modulate, Blend Mode>
inline void shade_taps_mode(const ExactPass& ep, const Tap taps[2], const Grid& g, PixelColor& px) {
  std::uint32_t* dst = px.c;
  const int n = g.n;
  std::uint32_t a[4], b[4] = {255, 255, 255, 255};
  filter_exact(taps[0], ep.tex0.rgba, n, a);
  if (Modulate) filter_exact(taps[1], ep.tex1.rgba, n, b);
  for (int c = 0; c < 4; ++c) {
    const std::uint32_t scale = c < 3 ? ep.rgb_scale : 1u;
    const std::uint32_t v = Modulate ? round_div255(a[c] * b[c] * scale) : a[c] * scale;
    const std::uint32_t src = std::min<std::uint32_t>(v, 255);
    if (Mode == Blend::add) dst[c] = std::min<std::uint32_t>(255, dst[c] + src);
    else if (Mode == Blend::reverse_subtract) dst[c] = dst[c] > src ? dst[c] - src : 0;
    else dst[c] = src;
  }
}
#endif

inline void shade_taps(const ExactPass& ep, const Tap taps[2], const Grid& g, PixelColor& dst) {
  static_assert(static_cast<int>(Blend::none) == 0 && static_cast<int>(Blend::add) == 1 &&
                static_cast<int>(Blend::reverse_subtract) == 2);
  switch (ep.mode) {
    case 0: return shade_taps_mode<false, Blend::none>(ep, taps, g, dst);
    case 1: return shade_taps_mode<false, Blend::add>(ep, taps, g, dst);
    case 2: return shade_taps_mode<false, Blend::reverse_subtract>(ep, taps, g, dst);
    case 3: return shade_taps_mode<true, Blend::none>(ep, taps, g, dst);
    case 4: return shade_taps_mode<true, Blend::add>(ep, taps, g, dst);
    default: return shade_taps_mode<true, Blend::reverse_subtract>(ep, taps, g, dst);
  }
}

#if defined(LFM_RASTER_AVX2)
// The passes of one pixel (shade_taps for each active pass), compiled for AVX2 CPUs; returns
// the writes of passes after pass 0.
[[gnu::target("avx2")]] unsigned shade_pixel_avx2(const ExactPass* passes, std::size_t npass,
                                                  const std::uint8_t* act, const Tap* taps,
                                                  const Grid& g, std::uint8_t* d) {
  PixelColor c = load_color(d);
  unsigned shaded = 0;
  for (std::size_t p = 0; p < npass; ++p) {
    if (!act[p]) continue;
    shade_taps(passes[p], taps + 2 * p, g, c);
    shaded += p > 0;  // pass 0's write was counted with its depth test
  }
  store_color(c, d);
  return shaded;
}
#endif

// Shades pass entry `k` at corner weights `cw` and blends it into the 8-bit pixel `d`.
inline void shade_exact(const ExactPass& ep, std::size_t k, const CornerWeights& cw, const Grid& g,
                        std::uint8_t* d) {
  Tap taps[2];
  address_pass(ep, k, PixelWeights(cw), g, taps);
  PixelColor c = load_color(d);
  shade_taps(ep, taps, g, c);
  store_color(c, d);
}

std::vector<ExactPass> exact_passes(const DrawList& list) {
  std::vector<ExactPass> out;
  for (const Pass& pass : list.passes) {
    ExactPass ep;
    ep.tex0 = tex_view(list.textures[pass.texture0]);
    ep.modulate = pass.combine == Combine::modulate;
    if (ep.modulate) ep.tex1 = tex_view(list.textures[pass.texture1]);
    ep.tc0 = pass.texcoord0.data();
    ep.tc1 = pass.texcoord1.data();
    ep.rgb_scale = static_cast<std::uint32_t>(pass.rgb_scale);
    ep.blend = pass.blend;
    ep.mode = 3 * ep.modulate + static_cast<int>(pass.blend);
    const TexView* tv[2] = {&ep.tex0, &ep.tex1};
    for (int u = 0; u < 2; ++u) {
      ep.size4[2 * u] = tv[u]->size[0];
      ep.size4[2 * u + 1] = tv[u]->size[1];
      ep.max4[2 * u] = tv[u]->max_index[0];
      ep.max4[2 * u + 1] = tv[u]->max_index[1];
      ep.stride4[2 * u] = tv[u]->rgba ? 4 : 3;
      ep.stride4[2 * u + 1] = tv[u]->width * ep.stride4[2 * u];
    }
    out.push_back(ep);
  }
  return out;
}

// run_fused_band for profiles exact_kernel_applies to. Pass 0's fragments that pass the depth
// test are shaded as they come, as in the plain executor, except when pass 0 does not blend:
// then only the last one at each pixel (the winner) decides its colour, and it is shaded
// with the later passes.
void run_fused_band_exact(Frame& frame, const std::vector<ExactPass>& passes,
                          const std::vector<std::int32_t>& entry_by_triangle, int row0, int row1) {
  const DrawList& list = frame.list;
  const int width = frame.fb.width;
  const Grid g(frame.profile);
  const std::size_t npass = list.passes.size();
  const std::size_t count = static_cast<std::size_t>(row1 - row0 + 1) * width;
  // Per pixel of the band: the primitive that won pass 0 (~0u for none), its pass-0 entry and
  // its corner weights there. Kept per thread from band to band (no allocation per band).
  struct Winner {
    std::uint32_t k;
    CornerWeights cw;
  };
  struct Scratch {
    ScratchVector<std::uint32_t> prim, covered;
    ScratchVector<Winner> winner;
    ScratchVector<Tap> taps;
    ScratchVector<std::uint8_t> active;
    ScratchVector<std::size_t> entries;
  };
  thread_local Scratch scratch;
  ScratchVector<std::uint32_t>& winner_prim = scratch.prim;
  ScratchVector<Winner>& winner = scratch.winner;
  winner_prim.assign(count, ~0u);
  if (winner.size() < count) winner.resize(count);
  bool tie = false;
  const Pass& first = list.passes[0];
  const bool defer_first = first.blend == Blend::none;
  for (std::size_t k = 0; k < first.triangles.size(); ++k) {
    const std::uint32_t tri = first.triangles[k];
    for (std::uint32_t p = frame.setup.first[tri]; p < frame.setup.first[tri + 1]; ++p) {
      const Primitive& prim = frame.setup.primitives[p];
      // exact_double interpolation implies edge_functions coverage (check_profile).
      rasterize_edges(frame, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
        const std::size_t i = static_cast<std::size_t>(py) * width + px;
        std::uint32_t& stored = frame.fb.depth[i];
        const std::uint32_t z = fragment_depth(frame.profile, prim, e, px, py);
        if (z == stored) tie = true;  // an EQUAL pass would accept this fragment too
        if (!depth_test(DepthMode::less_write, z, stored)) return;
        const std::size_t j = static_cast<std::size_t>(py - row0) * width + px;
        winner_prim[j] = p;
        winner[j] = Winner{static_cast<std::uint32_t>(k), corner_weights(prim, e)};
        std::uint8_t& nw = frame.fb.writes[i];
        if (nw < 255) ++nw;
        if (!defer_first) shade_exact(passes[0], k, winner[j].cw, g, &frame.fb.color[i * 4]);
      });
    }
  }
  const std::size_t base = static_cast<std::size_t>(row0) * width;
  auto winner_weights = [&](std::size_t j) {
    return winner[j].cw;
  };
  if (tie) {
    if (defer_first)
      for (std::size_t j = 0; j < count; ++j)
        if (winner_prim[j] != ~0u)
          shade_exact(passes[0], winner[j].k, winner_weights(j), g, &frame.fb.color[(base + j) * 4]);
    for (std::size_t p = 1; p < npass; ++p) run_pass(frame, list.passes[p], row0, row1);
    return;
  }
  // Software pipelining over the covered pixels: the lookups of pixel m + 1 are addressed
  // (and their texels prefetched) before pixel m is filtered, combined and blended.
  ScratchVector<std::uint32_t>& covered = scratch.covered;
  covered.clear();
  for (std::size_t j = 0; j < count; ++j)
    if (winner_prim[j] != ~0u) covered.push_back(static_cast<std::uint32_t>(j));
  ScratchVector<Tap>& taps = scratch.taps;  // two pixels' lookups, two per pass
  ScratchVector<std::uint8_t>& active = scratch.active;
  taps.resize(4 * npass);
  active.resize(2 * npass);
#if defined(LFM_RASTER_AVX2)
  static const bool avx2 = use_avx2();
#endif
  ScratchVector<std::size_t>& entries = scratch.entries;
  entries.resize(npass);
  auto address_pixel = [&](std::uint32_t j, Tap* t, std::uint8_t* act) {
    const std::uint32_t tri = frame.setup.primitives[winner_prim[j]].triangle;
    const std::int32_t* entry = entry_by_triangle.data() + tri * (npass - 1);
    act[0] = defer_first;
    entries[0] = winner[j].k;
    for (std::size_t p = 1; p < npass; ++p) {
      act[p] = entry[p - 1] >= 0;
      entries[p] = static_cast<std::size_t>(entry[p - 1]);
    }
#if defined(LFM_RASTER_AVX2)
    if (avx2) {
      address_pixel_avx2(passes.data(), npass, act, entries.data(), winner_weights(j), g, t);
    } else
#endif
    {
      const PixelWeights pw(winner_weights(j));
      for (std::size_t p = 0; p < npass; ++p)
        if (act[p]) address_pass(passes[p], entries[p], pw, g, t + 2 * p);
    }
    for (std::size_t p = 0; p < npass; ++p) {
      if (!act[p]) continue;
      prefetch_tap(t[2 * p]);
      if (passes[p].modulate) prefetch_tap(t[2 * p + 1]);
    }
  };
  if (!covered.empty()) address_pixel(covered[0], taps.data(), active.data());
  for (std::size_t m = 0; m < covered.size(); ++m) {
    const std::size_t cur = m & 1, nxt = cur ^ 1;
    if (m + 1 < covered.size())
      address_pixel(covered[m + 1], taps.data() + 2 * npass * nxt, active.data() + npass * nxt);
    const Tap* t = taps.data() + 2 * npass * cur;
    const std::uint8_t* act = active.data() + npass * cur;
    const std::size_t i = base + covered[m];
    std::uint8_t* d = &frame.fb.color[i * 4];
    unsigned shaded = 0;
#if defined(LFM_RASTER_AVX2)
    if (avx2) {
      shaded = shade_pixel_avx2(passes.data(), npass, act, t, g, d);
    } else
#endif
    {
      PixelColor c = load_color(d);
      for (std::size_t p = 0; p < npass; ++p) {
        if (!act[p]) continue;
        shade_taps(passes[p], t + 2 * p, g, c);
        shaded += p > 0;  // pass 0's write was counted with its depth test
      }
      store_color(c, d);
    }
    std::uint8_t& nw = frame.fb.writes[i];
    nw = static_cast<std::uint8_t>(std::min(255u, nw + shaded));
  }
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

// `n` pixels of colour `rgba`, as Framebuffer's constructor fills them: the 4-byte pattern,
// then copies of what is already there, doubling each time.
void clear_color(std::vector<std::uint8_t>& color, std::size_t n, const std::uint8_t rgba[4]) {
  color.resize(n * 4);
  if (rgba[0] == 0 && rgba[1] == 0 && rgba[2] == 0 && rgba[3] == 0) return;  // resize zeroed it
  std::uint8_t* d = color.data();
  const std::size_t total = color.size();
  if (total > 0) std::memcpy(d, rgba, 4);
  for (std::size_t len = 4; len < total; len *= 2) std::memcpy(d + len, d, std::min(len, total - len));
}

}  // namespace

Framebuffer execute(const DrawList& list, const Profile& profile, const ExecuteOptions& options) {
  if (std::string error = validate(list); !error.empty()) throw std::invalid_argument(error);
  if (std::string error = check_profile(profile); !error.empty())
    throw std::invalid_argument("profile " + profile.name + ": " + error);
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Clearing the framebuffer first touches ~10 MB of fresh memory at 1024x1024, a large share
  // of a frame's serial time: with a second thread, that one clears the colour buffer while
  // this one clears depth and write counts and sets the triangles up.
  Framebuffer fb;
  SetupResult setup;
  if (threads > 1) {
    fb.width = list.width;
    fb.height = list.height;
    const std::size_t n = static_cast<std::size_t>(list.width) * static_cast<std::size_t>(list.height);
    std::thread colour([&] { clear_color(fb.color, n, list.clear_color.data()); });
    try {
      fb.depth.assign(n, depth_to_unorm(list.clear_depth));
      fb.writes.assign(n, 0);
      setup = setup_triangles(list, profile);
    } catch (...) {
      colour.join();
      throw;
    }
    colour.join();
  } else {
    fb = Framebuffer(list.width, list.height, list.clear_color.data(), depth_to_unorm(list.clear_depth));
    setup = setup_triangles(list, profile);
  }
  Frame frame{list, profile, std::move(setup), std::move(fb),
              {}, std::int64_t{1} << profile.subpixel_bits, {}, {}, false, 0, {}, {}};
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
  // With the tile cache simulated, the whole frame is one band: fragments in submission order.
  const int band_rows = frame.tile_cache ? list.height : kBandRows;
  const int bands = (list.height + band_rows - 1) / band_rows;
  threads = std::max(1, std::min(threads, bands));
  std::vector<std::vector<std::int32_t>> entry_of;
  const bool fused = options.executor == Executor::fused && !frame.tile_cache &&
                     fused_applies(list, entry_of);
  // The exact kernel: per draw-list triangle, its entry in every pass after pass 0 (-1 where a
  // pass does not draw it), so that one pixel's passes read one row.
  const bool exact_kernel = fused && exact_kernel_applies(profile);
  std::vector<ExactPass> exact;
  std::vector<std::int32_t> entry_by_triangle;
  if (exact_kernel) {
    exact = exact_passes(list);
    const std::size_t np = list.passes.size();
    entry_by_triangle.assign(list.triangles.size() * (np - 1), -1);
    for (std::size_t p = 1; p < np; ++p)
      for (std::size_t t = 0; t < list.triangles.size(); ++t)
        entry_by_triangle[t * (np - 1) + p - 1] = entry_of[p][t];
  }
  for_each_band(bands, threads, [&](int band) {
    const int row0 = band * band_rows;
    const int row1 = std::min(list.height - 1, row0 + band_rows - 1);
    if (exact_kernel) {
      run_fused_band_exact(frame, exact, entry_by_triangle, row0, row1);
    } else if (fused) {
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
