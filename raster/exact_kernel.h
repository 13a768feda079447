// The exact kernel: the fused executor's shading for the exact model's arithmetic. The same
// operations, in the same order, as texcoord_exact (interpolate.h), sample_texture
// (texture_sample.h: fixed_point_double addressing, exact_sum bilinear), combine (combine.h:
// exact products) and blend (blend.h: unorm8_saturate), with every profile and pass choice
// resolved once per frame instead of once per fragment, and a pixel's colour kept in
// registers over all of its passes. Its results are those of the shared kernels bit for bit.
//
// Implements (this header and exact_kernel.cpp): when the kernel applies, the passes and
// textures as it reads them, and the scalar texture lookup split in two (addressing, then
// filtering), which every build uses as the reference and the fallback of its vector code.
// Does not implement: the per-pixel code (exact_kernel_pixel.h, built from
// exact_kernel_sse2.h or exact_kernel_portable.h), the AVX2 variants chosen at run time
// (exact_kernel_avx2.h), the band driver that calls them (fused_executor.h), nor setup,
// coverage, depth or the winner of a pixel, which the kernel leaves to the shared code.
#pragma once

#include "raster/draw_list.h"
#include "raster/profile.h"
#include "raster/texture_sample.h"

#include <cstddef>
#include <cstdint>
#include <vector>

// Where the exact kernel's AVX2 and AVX-512 variants are built (x86-64 with GCC or Clang;
// chosen at run time, exact_kernel_avx2.h).
#if defined(__SSE2__) && defined(__x86_64__) && defined(__GNUC__)
#define LFM_RASTER_AVX2 1
#endif

namespace lfm::raster {

// The exact kernel needs these profile fields; every other field only matters for setup,
// coverage and depth, which the kernel leaves to the shared code.
bool exact_kernel_applies(const Profile& p);

// A texture as the exact kernel reads it.
struct TexView {
  const std::uint8_t* texels = nullptr;
  int width = 0, height = 0;
  bool rgba = false, bilinear = false;
  double size[2] = {0, 0};       // width, height
  double max_index[2] = {0, 0};  // width - 1, height - 1
  // The last byte offset from which 8 bytes can be loaded (negative for tiny textures).
  std::ptrdiff_t last_load = -1;
};

// How the AVX2 two-pixel path addresses a pass: a bilinear MODULATE pair that makes its own
// lookups, such a pair whose lookups (one or both) are addressed where earlier lookups are
// (ExactPass::shares), a pass that reuses earlier lookups (ExactPass::reuses), or any other.
enum class PassAddressing : std::uint8_t { other, pair, shared, reused };

// One pass as the exact kernel reads it.
struct ExactPass {
  TexView tex0, tex1;
  const TexCoord* tc0 = nullptr;  // the pass's texcoord0, three per entry
  const TexCoord* tc1 = nullptr;
  bool modulate = false;
  bool bilinear_pair = false;  // MODULATE with both textures bilinear: the AVX2 two-pixel path
  std::uint32_t rgb_scale = 1;
  Blend blend = Blend::none;
  int mode = 0;  // 3 * modulate + blend: selects shade_taps_mode
  // Both textures side by side, for addressing a MODULATE pass's two lookups at once:
  // (width0, height0, width1, height1), the largest indices, and (bytes per texel, bytes per
  // row) of each.
  double size4[4] = {0, 0, 0, 0};
  double max4[4] = {0, 0, 0, 0};
  std::int32_t stride4[4] = {0, 0, 0, 0};
  // (last_load of texture 0, of texture 1) four times, clamped to 32 bits, for checking the
  // four texel-row offsets of two pixels' lookups in one comparison (exact_kernel_avx2.cpp).
  std::int32_t last8[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  // Lookups another pass already made (link_reused_lookups): where reuses(), both lookups of
  // this pass are, at every pixel it draws, those of earlier passes (the same texture and the
  // same texture coordinates at every corner of every triangle, so the same tap and the same
  // filtered texel): lookup u is lookup from_lookup[u] of pass from_pass[u], whose filtered
  // value the AVX2 pair shading keeps in slot from_slot[u]. keep_slot[u] >= 0: this pass's
  // lookup u is such a source, kept in that slot.
  PassAddressing addressing = PassAddressing::other;
  bool reuses() const { return addressing == PassAddressing::reused; }
  int from_pass[2] = {-1, -1};
  int from_lookup[2] = {0, 0};
  std::int8_t from_slot[2] = {-1, -1};
  std::int8_t keep_slot[2] = {-1, -1};
  // Addresses another lookup already made (link_shared_addresses): where shares(), lookup u
  // with share[u] >= 0 is, at every pixel the pass draws, at the texel offsets and with the
  // weights of lookup share[u] (2q + v: lookup v of pass q; a texture of the same size and
  // format, the same filter and the same bits of every texture coordinate, so the same
  // integers): its tap is that lookup's with both texel pointers moved by share_shift[u] bytes,
  // from that texture's texels to its own. LFM's terms tile every term's maps alike, so most
  // of a frame's lookups share a few addresses.
  bool shares() const { return addressing == PassAddressing::shared; }
  int share[2] = {-1, -1};
  std::ptrdiff_t share_shift[2] = {0, 0};
  // Where a pixel's lookup u of this pass is read from: tap tap_index[u] of the pixel's taps
  // (2p + u, its own; share[u] where it shares an address, a lookup that makes its own), its
  // texel pointers moved by share_shift[u] bytes (0 for its own). The AVX2 pair shading reads
  // a shared lookup there, so its tap is not copied (address_two_avx2).
  int tap_index[2] = {-1, -1};
};

// Links lookup u of pass p >= 1 to the address of lookup `from` (2q + v, q < p, or q = p and
// v < u; ExactPass::shares): where `from` shares an address itself, to the lookup that makes
// it, so every shared lookup's source makes its own.
void share_address(std::vector<ExactPass>& passes, std::size_t p, int u, int from);

// A texel row of a tap moved by `shift` bytes to another texture (ExactPass::share_shift: from
// the texels of the lookup a shared lookup's tap is read from to its own).
inline const std::uint8_t* moved_row(const std::uint8_t* row, std::ptrdiff_t shift) {
  return reinterpret_cast<const std::uint8_t*>(reinterpret_cast<std::uintptr_t>(row) +
                                               static_cast<std::uintptr_t>(shift));
}

// The most lookups a pixel keeps for later passes to reuse (slots of ExactPass::keep_slot).
inline constexpr int kMaxKeptLookups = 64;

TexView tex_view(const Texture& t);

// The passes of `list` as the exact kernel reads them, sampling `textures` (Frame::textures:
// bc1 textures already decoded).
std::vector<ExactPass> exact_passes(const DrawList& list, const std::vector<const Texture*>& textures);

// Finds the bilinear MODULATE passes after pass 0 whose two lookups both repeat lookups of
// earlier such passes (LFM's sign products: each term's surface and view maps are read by two
// passes each) and links them (ExactPass::reuses and its fields). entry_of is FusedPlan's:
// entry_of[p][t], triangle t's entry in pass p >= 1 or -1. A pass reuses a lookup only where
// the earlier pass draws the same triangles, so it is drawn, and its lookup made, at every
// pixel the later pass draws.
void link_reused_lookups(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                         std::vector<ExactPass>& passes);

// The address-sharing links of both kernels, among the passes with pair[p] (bilinear MODULATE
// passes the kernel addresses as such): for lookup u of each such pass p >= 1 (index 2p + u),
// the earliest lookup 2q + v of such a pass (q < p, or q = p and v < u; pass 0 only where it is
// shaded with the others, Blend::none) with the same address at every pixel p draws: a texture
// of the same width, height, bytes per texel and filter, q drawing every triangle p draws with
// the same bits of its three texture coordinates (pass 0 at every entry of such a triangle);
// -1 where none. As link_reused_lookups', candidates are picked by hash and compared corner by
// corner.
std::vector<int> shared_address_sources(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                                        const std::vector<char>& pair);

// Finds the bilinear MODULATE passes (pass 0 too, where it is deferred: Blend::none) whose
// lookups repeat the addresses of earlier lookups of such passes, in the same or another
// texture of the same width, height and format, and links them (ExactPass::shares and its
// fields); a pass that reuses its lookups (link_reused_lookups, run first) is left as it is,
// and is no source. As there, only where the source's pass draws every triangle the pass
// draws, with the same texture coordinates, so its tap is made at every pixel the pass draws.
void link_shared_addresses(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                           std::vector<ExactPass>& passes);

// The fixed-point texel grid: texcoord_frac_bits f and bilinear_weight_bits n, with the
// powers of two the vectorized addressing multiplies by (all exact).
struct TexelGrid {
  int f, n;
  double scale, inv_scale, inv_weight_step;  // 2^f, 2^-f, 2^-(f - n)
  bool vector_filter;                         // filter_vec's float step is exact: n <= 8
  explicit TexelGrid(const Profile& p)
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

// Starts loading a lookup's two texel rows into the cache.
inline void prefetch_tap(const Tap& tap) {
  __builtin_prefetch(tap.p0);
  __builtin_prefetch(tap.p1);
}

// The same for lookup u of pass `ep` at a pixel whose taps are `taps` (ExactPass::tap_index).
inline void prefetch_lookup(const ExactPass& ep, int u, const Tap* taps) {
  const Tap& t = taps[ep.tap_index[u]];
  __builtin_prefetch(moved_row(t.p0, ep.share_shift[u]));
  __builtin_prefetch(moved_row(t.p1, ep.share_shift[u]));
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

}  // namespace lfm::raster
