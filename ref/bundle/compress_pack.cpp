// The pack mode's atlases (compress.h pack_bundle_atlases, atlas_files.h
// unpack_bundle_atlases): the files of ref/bundle/pack.h, made from and decoded into a
// bundle's atlases. A term's two sign parts are derived together (pack_derive), so the work
// goes by atlas for the coding and by pair for the derivation.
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

std::vector<Pair> pairs(Bundle& b) {
  std::vector<Pair> out;
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (bool surface : {true, false}) {
      Pair p{static_cast<int>(k), surface, {nullptr, nullptr}};
      for (int s = 0; s < 2; ++s) {
        Atlas& a = surface ? b.terms[k].surface[s] : b.terms[k].view[s];
        if (a.present()) p.part[s] = &a;
      }
      if (p.part[0] || p.part[1]) out.push_back(p);
    }
  return out;
}

struct Part {
  Atlas* atlas;
  int term;
  bool surface;
};
std::vector<Part> parts(const std::vector<Pair>& ps) {
  std::vector<Part> out;
  for (const Pair& p : ps)
    for (Atlas* a : p.part)
      if (a) out.push_back({a, p.term, p.surface});
  return out;
}

void derive(const Bundle& b, const Pair& p, int step) {
  pack_derive(pack_layout(b, p.term, p.surface), step, p.part[0] ? p.part[0]->rgb.data() : nullptr,
              p.part[1] ? p.part[1]->rgb.data() : nullptr);
}

}  // namespace

void pack_bundle_atlases(Bundle& b, const std::vector<int>& steps, int threads) {
  const std::vector<Pair> ps = pairs(b);
  const std::vector<Part> work = parts(ps);
  threads = std::max(1, threads);
  // The hypotenuse texels and the copies the decoder will make, then each atlas coded.
  parallel_for(static_cast<int>(ps.size()), threads, [&](int i) { derive(b, ps[i], quant_step(steps, ps[i].term)); });
  parallel_for(static_cast<int>(work.size()), threads, [&](int i) {
    Atlas& a = *work[i].atlas;
    a.stored = pack_atlas_bytes(b, work[i].term, work[i].surface, a, quant_step(steps, work[i].term));
    a.file = with_extension(a.file, ".lfmp");
    a.format = AtlasFormat::pack;
  });
  // The encoder's own check: the files decode, pair by pair, to the atlases, texel for texel
  // (an aligned layout's extra texels, or texels the layout does not derive, fail here).
  Bundle back = b;
  back.compression.quant_steps = steps;
  unpack_bundle_atlases(back, "pack", threads);
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (int s = 0; s < 2; ++s)
      for (bool surface : {true, false}) {
        const Atlas& a = surface ? b.terms[k].surface[s] : b.terms[k].view[s];
        const Atlas& r = surface ? back.terms[k].surface[s] : back.terms[k].view[s];
        if (r.rgb != a.rgb)
          throw std::logic_error("pack: " + a.file + " does not decode to its atlas (the layout's rule does not " +
                                 "hold: a bundle tiled with aligned blocks?)");
      }
}

void unpack_bundle_atlases(Bundle& b, const std::string& manifest, int threads) {
  std::vector<Pair> ps = pairs(b);
  for (Pair& p : ps)  // only the pack atlases of a bundle read with its texels
    for (Atlas*& a : p.part)
      if (a && (a->format != AtlasFormat::pack || a->stored.empty())) a = nullptr;
  std::erase_if(ps, [](const Pair& p) { return !p.part[0] && !p.part[1]; });
  const std::vector<Part> work = parts(ps);
  threads = std::max(1, threads);
  const std::vector<int>& steps = b.compression.quant_steps;
  parallel_for(static_cast<int>(work.size()), threads, [&](int i) {
    Atlas& a = *work[i].atlas;
    a.rgb = unpack_atlas(b, work[i].term, work[i].surface, a.width, a.height, quant_step(steps, work[i].term), a.stored,
                         manifest + ": " + a.file);
  });
  parallel_for(static_cast<int>(ps.size()), threads, [&](int i) { derive(b, ps[i], quant_step(steps, ps[i].term)); });
}

}  // namespace lfm
