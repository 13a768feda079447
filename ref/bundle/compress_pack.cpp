// The pack mode's atlases (compress.h pack_bundle_atlases, atlas_files.h
// unpack_bundle_atlases): the files of ref/bundle/pack.h, made from and decoded into a
// bundle's atlases. A term's two sign parts share one layout and are derived together
// (pack_derive), so the work goes pair by pair: the layout made once for both parts.
#include "ref/bundle/atlas_files.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/pack.h"
#include "raster/parallel.h"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <vector>

namespace lfm {

namespace {

// One surface or view atlas pair of a term.
struct Pair {
  int term = 0;
  bool surface = true;
  std::array<Atlas*, 2> part{nullptr, nullptr};  // [Sign]; null when absent
};

// The pairs of `b` with at least one part that `keep` takes.
template <class Keep>
std::vector<Pair> pairs(Bundle& b, Keep keep) {
  std::vector<Pair> out;
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (bool surface : {true, false}) {
      Pair p{static_cast<int>(k), surface, {nullptr, nullptr}};
      for (int s = 0; s < 2; ++s) {
        Atlas& a = surface ? b.terms[k].surface[s] : b.terms[k].view[s];
        if (a.present() && keep(a)) p.part[s] = &a;
      }
      if (p.part[0] || p.part[1]) out.push_back(p);
    }
  return out;
}

// The pair's parts decoded from their files (Atlas::stored) and derived: the texels a reader gets.
std::array<std::vector<std::uint8_t>, 2> decode_pair(const PackLayout& layout, const Pair& p, int step,
                                                     const std::string& manifest) {
  std::array<std::vector<std::uint8_t>, 2> rgb;
  for (int s = 0; s < 2; ++s)
    if (p.part[s])
      rgb[s] = unpack_atlas(layout, p.term, p.surface, step, p.part[s]->stored, manifest + p.part[s]->file);
  pack_derive(layout, step, p.part[0] ? rgb[0].data() : nullptr, p.part[1] ? rgb[1].data() : nullptr);
  return rgb;
}

}  // namespace

void pack_bundle_atlases(Bundle& b, const std::vector<int>& steps, int threads) {
  const std::vector<Pair> ps = pairs(b, [](const Atlas&) { return true; });
  parallel_for(static_cast<int>(ps.size()), std::max(1, threads), [&](int i) {
    const Pair& p = ps[i];
    const int step = quant_step(steps, p.term);
    const PackLayout layout = pack_layout(b, p.term, p.surface);
    // The hypotenuse texels and the copies the decoder will make, then each part coded.
    pack_derive(layout, step, p.part[0] ? p.part[0]->rgb.data() : nullptr, p.part[1] ? p.part[1]->rgb.data() : nullptr);
    for (Atlas* a : p.part) {
      if (!a) continue;
      a->stored = pack_atlas_bytes(layout, p.term, p.surface, *a, step);
      a->file = with_extension(a->file, ".lfmp");
      a->format = AtlasFormat::pack;
    }
    // The encoder's own check: the files decode to the atlases, texel for texel (an aligned
    // layout's extra texels, or texels the layout does not derive, fail here).
    const auto back = decode_pair(layout, p, step, "");
    for (int s = 0; s < 2; ++s)
      if (p.part[s] && back[s] != p.part[s]->rgb)
        throw std::logic_error("pack: " + p.part[s]->file + " does not decode to its atlas (the layout's rule does " +
                               "not hold: a bundle tiled with aligned blocks?)");
  });
}

void unpack_bundle_atlases(Bundle& b, const std::string& manifest, int threads) {
  // Only the pack atlases of a bundle read with its texels.
  const std::vector<Pair> ps = pairs(b, [](const Atlas& a) { return a.format == AtlasFormat::pack && !a.stored.empty(); });
  const std::vector<int>& steps = b.compression.quant_steps;
  parallel_for(static_cast<int>(ps.size()), std::max(1, threads), [&](int i) {
    const Pair& p = ps[i];
    auto rgb = decode_pair(pack_layout(b, p.term, p.surface), p, quant_step(steps, p.term), manifest + ": ");
    for (int s = 0; s < 2; ++s)
      if (p.part[s]) p.part[s]->rgb = std::move(rgb[s]);
  });
}

}  // namespace lfm
