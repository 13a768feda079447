#include "ref/bench/count_frame/texel_lines.h"

#include "raster/bands.h"
#include "raster/exact_kernel.h"
#include "raster/exact_kernel_pixel.h"
#include "raster/execute.h"
#include "raster/frame.h"
#include "raster/fused_executor.h"
#include "raster/interpolate.h"
#include "raster/plain_executor.h"
#include "raster/rasterize.h"
#include "raster/setup.h"

#include <algorithm>
#include <bit>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfm::bench {

namespace {

using namespace lfm::raster;

// One bit per line of each texture the kernel samples, lines numbered from `origin` bytes
// before the texture's first byte (0: as if the texture began a line; its address modulo
// kCacheLineBytes: the lines the memory it lies in has).
class LineSet {
 public:
  LineSet(const std::vector<const Texture*>& textures, bool at_addresses) : bits_(textures.size()) {
    for (std::size_t t = 0; t < textures.size(); ++t) {
      origin_.push_back(at_addresses ? reinterpret_cast<std::uintptr_t>(textures[t]->texels.data()) % kCacheLineBytes
                                     : 0);
      // An 8-byte load may reach past the last texel (the kernel only makes it within last_load).
      const std::size_t lines = (origin_[t] + textures[t]->texels.size() + 8) / kCacheLineBytes + 1;
      bits_[t].assign(lines / 64 + 1, 0);
    }
  }
  // The bytes [offset, offset + size) of texture t.
  void mark(std::size_t t, std::size_t offset, std::size_t size) {
    const std::size_t first = (origin_[t] + offset) / kCacheLineBytes;
    const std::size_t last = (origin_[t] + offset + size - 1) / kCacheLineBytes;
    for (std::size_t line = first; line <= last; ++line) bits_[t][line / 64] |= std::uint64_t{1} << (line % 64);
  }
  std::size_t lines(std::size_t t) const {
    std::size_t n = 0;
    for (const std::uint64_t w : bits_[t]) n += static_cast<std::size_t>(std::popcount(w));
    return n;
  }

 private:
  std::vector<std::vector<std::uint64_t>> bits_;
  std::vector<std::size_t> origin_;
};

// The bytes an SSE2 or AVX2 row load reads: two neighbouring texels (texel_pair in
// raster/exact_kernel_sse2.h, and the AVX2 kernel's loads of the same rows).
constexpr std::size_t kRowLoadBytes = 8;

struct Counter {
  const DrawList& list;
  const std::vector<ExactPass>& passes;
  const TexelGrid g;
  LineSet lines, loads;
  std::vector<std::uint8_t> writes;  // per pixel, saturating as Framebuffer::writes
  TexelLines out;

  void count_write(std::size_t i) {
    if (writes[i] < 255) ++writes[i];
  }

  // The texels one lookup filters: (i0, j0) alone for nearest (address_exact puts every weight
  // there), else (i0, j0), (i1, j0), (i0, j1), (i1, j1); and what the x86-64 kernels load for
  // it: both rows 8 bytes at a time where filter_vec does (weights of at most 8 bits, the
  // second row within last_load; nearest taps too, as one row twice), else the four texels,
  // as the shared kernels of a band run pass by pass (`row_loads` false) always read them.
  void mark_tap(const Tap& tap, const TexView& tex, std::size_t texture, bool row_loads) {
    const std::size_t ch = tex.rgba ? 4 : 3;
    const auto o0 = static_cast<std::size_t>(tap.p0 - tex.texels), o1 = static_cast<std::size_t>(tap.p1 - tex.texels);
    ++out.lookups;
    out.texels += tex.bilinear ? 4 : 1;
    const auto four = [&](LineSet& set) {
      set.mark(texture, o0, ch);
      set.mark(texture, o0 + tap.di, ch);
      set.mark(texture, o1, ch);
      set.mark(texture, o1 + tap.di, ch);
    };
    if (tex.bilinear)
      four(lines);
    else
      lines.mark(texture, o0, ch);
    if (row_loads && g.vector_filter && tap.p1 - tex.texels <= tex.last_load) {
      loads.mark(texture, o0, kRowLoadBytes);
      loads.mark(texture, o1, kRowLoadBytes);
    } else {
      four(loads);
    }
  }

  // Pass p's entry k shaded at corner weights cw: its lookups, as the kernel addresses them
  // (the shared kernels address the same texels, texture_sample.h).
  void shade(std::size_t p, std::size_t k, const CornerWeights& cw, bool row_loads = true) {
    Tap taps[2];
    const ExactPass& ep = passes[p];
    address_pass(ep, k, PixelWeights(cw), g, taps);
    ++out.pixel_passes;
    mark_tap(taps[0], ep.tex0, static_cast<std::size_t>(list.passes[p].texture0), row_loads);
    if (ep.modulate) mark_tap(taps[1], ep.tex1, static_cast<std::size_t>(list.passes[p].texture1), row_loads);
  }
};

struct Winner {
  std::uint32_t prim = ~0u, k = 0;
  CornerWeights cw{};
};

}  // namespace

TexelLines count_texel_lines(const DrawList& list, const Profile& profile) {
  if (std::string error = validate(list); !error.empty()) throw std::invalid_argument(error);
  if (std::string error = check_profile(profile); !error.empty())
    throw std::invalid_argument("profile " + profile.name + ": " + error);
  if (!exact_kernel_applies(profile))
    throw std::invalid_argument("profile " + profile.name +
                                ": the exact kernel does not run it (texel lines are counted for the exact kernel's "
                                "lookups: name exact, or a variant of it that keeps its arithmetic)");
  std::vector<std::shared_ptr<const Texture>> decoded;
  std::vector<const Texture*> textures;
  resolve_textures(list, profile, decoded, textures);
  FusedPlan plan;
  if (!plan_fused(list, profile, textures, plan) || !plan.exact_kernel)
    throw std::invalid_argument(
        "the fused executor does not take this draw list (pass 0 must be depth less_write, every later pass depth "
        "equal over triangles of pass 0, each at most once), so the exact kernel never runs it");
  const SetupResult setup = setup_triangles(list, profile);

  const int width = list.width;
  const std::size_t np = list.passes.size(), pixels = static_cast<std::size_t>(width) * list.height;
  Counter c{.list = list,
            .passes = plan.exact_passes,
            .g = TexelGrid(profile),
            .lines = LineSet(textures, false),
            .loads = LineSet(textures, true),
            .writes = std::vector<std::uint8_t>(pixels, 0),
            .out = {}};
  std::vector<std::uint32_t> depth(pixels, depth_to_unorm(list.clear_depth));
  const bool defer_first = list.passes[0].blend == Blend::none;
  std::vector<Winner> winner;
  // Band by band, as execute() splits the frame (a depth tie is decided per band).
  for (int row0 = 0; row0 < list.height; row0 += kBandRows) {
    const int row1 = std::min(list.height - 1, row0 + kBandRows - 1);
    const std::size_t base = static_cast<std::size_t>(row0) * width;
    winner.assign(static_cast<std::size_t>(row1 - row0 + 1) * width, Winner{});
    bool tie = false;
    const Pass& first = list.passes[0];
    for (std::size_t k = 0; k < first.triangles.size(); ++k) {
      const std::uint32_t tri = first.triangles[k];
      for (std::uint32_t p = setup.first[tri]; p < setup.first[tri + 1]; ++p) {
        const Primitive& prim = setup.primitives[p];
        rasterize_edges(profile, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
          const std::size_t i = static_cast<std::size_t>(py) * width + px;
          const std::uint32_t z = fragment_depth(profile, prim, e, px, py);
          if (z == depth[i]) tie = true;
          if (!depth_test(DepthMode::less_write, z, depth[i])) return;
          winner[i - base] = Winner{p, static_cast<std::uint32_t>(k), corner_weights(prim, e)};
          c.count_write(i);
          if (!defer_first) c.shade(0, k, winner[i - base].cw);
        });
      }
    }
    if (defer_first)
      for (const Winner& w : winner)
        if (w.prim != ~0u) c.shade(0, w.k, w.cw);
    for (const Winner& w : winner) c.out.covered_pixels += w.prim != ~0u;
    if (tie) {
      // The executor runs the later passes of this band pass by pass (run_pass): every
      // fragment that passes depth EQUAL, in submission order.
      ++c.out.tied_bands;
      for (std::size_t p = 1; p < np; ++p) {
        const Pass& pass = list.passes[p];
        for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
          const std::uint32_t tri = pass.triangles[k];
          for (std::uint32_t q = setup.first[tri]; q < setup.first[tri + 1]; ++q) {
            const Primitive& prim = setup.primitives[q];
            rasterize_edges(profile, prim, row0, row1, [&](int px, int py, const std::int64_t* e) {
              const std::size_t i = static_cast<std::size_t>(py) * width + px;
              if (!depth_test(pass.depth, fragment_depth(profile, prim, e, px, py), depth[i])) return;
              c.count_write(i);
              c.shade(p, k, corner_weights(prim, e), false);
            });
          }
        }
      }
      continue;
    }
    for (std::size_t j = 0; j < winner.size(); ++j) {
      const Winner& w = winner[j];
      if (w.prim == ~0u) continue;
      const std::int32_t* entry = plan.entry_by_triangle.data() + setup.primitives[w.prim].triangle * (np - 1);
      for (std::size_t p = 1; p < np; ++p) {
        if (entry[p - 1] < 0) continue;
        c.count_write(base + j);
        c.shade(p, static_cast<std::size_t>(entry[p - 1]), w.cw);
      }
    }
  }

  for (std::size_t t = 0; t < textures.size(); ++t) {
    const std::size_t n = c.lines.lines(t);
    c.out.lines += n;
    c.out.load_lines += c.loads.lines(t);
    c.out.textures_read += n > 0;
    c.out.texture_bytes += textures[t]->texels.size();
  }
  // What the frame's framebuffer holds (raster/framebuffer.h): RGBA8, 32-bit depth words, the
  // 8-bit write counts; the exact profile has no float colour buffer.
  c.out.framebuffer_bytes = pixels * (4 + sizeof(std::uint32_t) + 1);
  const Framebuffer fb = execute(list, profile, ExecuteOptions{Executor::fused, 1});
  for (std::size_t i = 0; i < pixels; ++i) c.out.write_mismatches += fb.writes[i] != c.writes[i];
  return c.out;
}

}  // namespace lfm::bench
