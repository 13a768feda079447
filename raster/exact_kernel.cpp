#include "raster/exact_kernel.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace lfm::raster {

bool exact_kernel_applies(const Profile& p) {
  // bilinear_weight_bits <= 11 keeps the weighted sum of four texels (255 * 2^(2n)) within a
  // signed 32-bit int, so an RGB8 texel's alpha of 255 filters to exactly 255.
  constexpr int kMaxKernelWeightBits = 11;
  return p.interpolation == Interpolation::exact_double &&
         p.addressing == TexelAddressing::fixed_point_double &&
         p.bilinear == BilinearBlend::exact_sum && p.product == ProductRounding::exact &&
         p.blend == BlendArithmetic::unorm8_saturate && p.bilinear_weight_bits <= kMaxKernelWeightBits;
}

TexView tex_view(const Texture& t) {
  return TexView{.texels = t.texels.data(),
                 .width = t.width,
                 .height = t.height,
                 .rgba = t.format == TextureFormat::rgba8,
                 .bilinear = t.filter == Filter::bilinear,
                 .size = {static_cast<double>(t.width), static_cast<double>(t.height)},
                 .max_index = {static_cast<double>(t.width - 1), static_cast<double>(t.height - 1)},
                 .last_load = static_cast<std::ptrdiff_t>(t.texels.size()) - 8};
}

std::vector<ExactPass> exact_passes(const DrawList& list, const std::vector<const Texture*>& textures) {
  std::vector<ExactPass> out;
  for (const Pass& pass : list.passes) {
    ExactPass ep;
    ep.tex0 = tex_view(*textures[pass.texture0]);
    ep.modulate = pass.combine == Combine::modulate;
    if (ep.modulate) ep.tex1 = tex_view(*textures[pass.texture1]);
    ep.bilinear_pair = ep.modulate && ep.tex0.bilinear && ep.tex1.bilinear;
    ep.addressing = ep.bilinear_pair ? PassAddressing::pair : PassAddressing::other;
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
      // Offsets are below 2^31 (a texture's size); a negative last_load (under 8 bytes of
      // texels) allows none of them.
      const std::ptrdiff_t last = std::clamp<std::ptrdiff_t>(tv[u]->last_load, std::numeric_limits<std::int32_t>::min(),
                                                             std::numeric_limits<std::int32_t>::max());
      for (int q = 0; q < 4; ++q) ep.last8[2 * q + u] = static_cast<std::int32_t>(last);
      ep.tap_index[u] = static_cast<int>(2 * out.size()) + u;
    }
    out.push_back(ep);
  }
  return out;
}

namespace {

// A lookup of a pass as link_reused_lookups compares them: its texture and an
// order-independent hash of the triangles it draws with their texture coordinates (a sum of
// per-triangle terms; only lookups with equal hashes are compared corner by corner, so a
// collision costs a comparison, never a wrong link).
struct LookupKey {
  int texture;
  std::uint64_t hash;
};

LookupKey lookup_key(const Pass& pass, int u) {
  const std::vector<TexCoord>& tc = u ? pass.texcoord1 : pass.texcoord0;
  static_assert(sizeof(TexCoord) == 8);
  // Odd 64-bit constants (splitmix64's), one per word of a triangle's term.
  constexpr std::uint64_t kMul[4] = {0x9e3779b97f4a7c15ull, 0xbf58476d1ce4e5b9ull, 0x94d049bb133111ebull,
                                     0xd6e8feb86659fd93ull};
  std::uint64_t h = 0;
  for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
    std::uint64_t w[3];
    std::memcpy(w, &tc[3 * k], sizeof w);  // the corners' (s, t) bits
    const std::uint64_t v = (pass.triangles[k] + 1ull) * kMul[0] + w[0] * kMul[1] + (w[1] ^ (w[1] >> 31)) * kMul[2] +
                            (w[2] ^ (w[2] >> 29)) * kMul[3];
    h += v ^ (v >> 32);
  }
  return {u ? pass.texture1 : pass.texture0, h};
}

// Whether lookup u of pass p equals lookup v of pass q at every triangle p draws: q draws it
// too, and the three texture coordinates are the same bits.
bool same_lookup(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of, std::size_t p, int u,
                 std::size_t q, int v) {
  const Pass& a = list.passes[p];
  const Pass& b = list.passes[q];
  const std::vector<TexCoord>& ta = u ? a.texcoord1 : a.texcoord0;
  const std::vector<TexCoord>& tb = v ? b.texcoord1 : b.texcoord0;
  for (std::size_t k = 0; k < a.triangles.size(); ++k) {
    const std::int32_t kq = entry_of[q][a.triangles[k]];
    if (kq < 0 || std::memcmp(&ta[3 * k], &tb[3 * static_cast<std::size_t>(kq)], 3 * sizeof(TexCoord)) != 0)
      return false;
  }
  return true;
}

// Whether lookup u of pass p has the address of lookup v of pass 0 at every triangle p draws:
// pass 0 draws each of them (fused_applies), at every one of its entries with the same bits of
// the three texture coordinates (the winner's entry is any one of them).
bool same_lookup_as_first(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                          std::size_t p, int u, int v) {
  const Pass& a = list.passes[p];
  const Pass& first = list.passes[0];
  const std::vector<TexCoord>& ta = u ? a.texcoord1 : a.texcoord0;
  const std::vector<TexCoord>& tf = v ? first.texcoord1 : first.texcoord0;
  for (std::size_t k = 0; k < first.triangles.size(); ++k) {
    const std::int32_t kp = entry_of[p][first.triangles[k]];
    if (kp >= 0 && std::memcmp(&tf[3 * k], &ta[3 * static_cast<std::size_t>(kp)], 3 * sizeof(TexCoord)) != 0)
      return false;
  }
  return true;
}

}  // namespace

void link_reused_lookups(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                         std::vector<ExactPass>& passes) {
  std::vector<LookupKey> key(2 * passes.size());
  for (std::size_t p = 1; p < passes.size(); ++p)
    if (passes[p].bilinear_pair)
      for (int u = 0; u < 2; ++u) key[2 * p + u] = lookup_key(list.passes[p], u);
  int slots = 0;
  for (std::size_t p = 2; p < passes.size(); ++p) {
    if (!passes[p].bilinear_pair) continue;
    int from[2][2] = {{-1, 0}, {-1, 0}};  // (pass, lookup) per lookup of p
    for (int u = 0; u < 2; ++u)
      for (std::size_t q = 1; q < p && from[u][0] < 0; ++q) {
        if (!passes[q].bilinear_pair || passes[q].reuses()) continue;  // a source makes its lookups
        for (int v = 0; v < 2 && from[u][0] < 0; ++v)
          if (key[2 * q + v].texture == key[2 * p + u].texture && key[2 * q + v].hash == key[2 * p + u].hash &&
              same_lookup(list, entry_of, p, u, q, v)) {
            from[u][0] = static_cast<int>(q);
            from[u][1] = v;
          }
      }
    if (from[0][0] < 0 || from[1][0] < 0) continue;
    // Slots for the sources not kept yet; none left: this pass makes its own lookups.
    int need = 0;
    for (int u = 0; u < 2; ++u) need += passes[from[u][0]].keep_slot[from[u][1]] < 0;
    if (slots + need > kMaxKeptLookups) continue;
    ExactPass& ep = passes[p];
    ep.addressing = PassAddressing::reused;
    for (int u = 0; u < 2; ++u) {
      std::int8_t& slot = passes[from[u][0]].keep_slot[from[u][1]];
      if (slot < 0) slot = static_cast<std::int8_t>(slots++);
      ep.from_pass[u] = from[u][0];
      ep.from_lookup[u] = from[u][1];
      ep.from_slot[u] = slot;
    }
  }
}

std::vector<int> shared_address_sources(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                                        const std::vector<char>& pair) {
  const std::size_t np = list.passes.size();
  std::vector<int> from(2 * np, -1);
  // A source makes its lookups at every pixel its pass draws: pass 0 only where it is shaded
  // with the others (not blended at once).
  auto source = [&](std::size_t q) { return pair[q] && (q > 0 || list.passes[0].blend == Blend::none); };
  std::vector<LookupKey> key(2 * np);
  for (std::size_t p = 0; p < np; ++p)
    if (pair[p])
      for (int u = 0; u < 2; ++u) key[2 * p + u] = lookup_key(list.passes[p], u);
  // The same texels at the same offsets: width, height, bytes per texel (a bc1 texture is
  // sampled decoded, as RGB8) and filter.
  auto same_layout = [&](int a, int b) {
    const Texture &x = list.textures[static_cast<std::size_t>(a)], &y = list.textures[static_cast<std::size_t>(b)];
    return x.width == y.width && x.height == y.height && x.channels() == y.channels() && x.filter == y.filter;
  };
  for (std::size_t p = 1; p < np; ++p) {
    if (!pair[p]) continue;
    for (int u = 0; u < 2; ++u)
      // The earliest lookup with this address, before lookup u of pass p: one that makes its
      // own (where an earlier one had it, that one would have been found first).
      for (std::size_t q = 0; q <= p && from[2 * p + u] < 0; ++q) {
        if (!source(q)) continue;
        for (int v = 0; v < (q == p ? u : 2) && from[2 * p + u] < 0; ++v) {
          if (key[2 * q + v].hash != key[2 * p + u].hash || !same_layout(key[2 * q + v].texture, key[2 * p + u].texture))
            continue;
          if (q == 0 ? same_lookup_as_first(list, entry_of, p, u, v) : same_lookup(list, entry_of, p, u, q, v))
            from[2 * p + u] = static_cast<int>(2 * q) + v;
        }
      }
  }
  return from;
}

void link_shared_addresses(const DrawList& list, const std::vector<std::vector<std::int32_t>>& entry_of,
                           std::vector<ExactPass>& passes) {
  // Reused passes make no lookups, so they share none and are no source.
  std::vector<char> pair(passes.size());
  for (std::size_t p = 0; p < passes.size(); ++p) pair[p] = passes[p].addressing == PassAddressing::pair;
  const std::vector<int> from = shared_address_sources(list, entry_of, pair);
  for (std::size_t p = 1; p < passes.size(); ++p)
    for (int u = 0; u < 2; ++u)
      if (from[2 * p + u] >= 0) share_address(passes, p, u, from[2 * p + u]);
}

void share_address(std::vector<ExactPass>& passes, std::size_t p, int u, int from) {
  int root = from;  // where `from` shares an address, the lookup that makes it
  while (passes[static_cast<std::size_t>(root / 2)].share[root % 2] >= 0)
    root = passes[static_cast<std::size_t>(root / 2)].share[root % 2];
  const ExactPass& r = passes[static_cast<std::size_t>(root / 2)];
  ExactPass& ep = passes[p];
  ep.share[u] = root;
  ep.tap_index[u] = root;
  ep.share_shift[u] = reinterpret_cast<std::intptr_t>((u ? ep.tex1 : ep.tex0).texels) -
                      reinterpret_cast<std::intptr_t>((root % 2 ? r.tex1 : r.tex0).texels);
  ep.addressing = PassAddressing::shared;
}

}  // namespace lfm::raster
