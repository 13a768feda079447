// The cost of compressing a bundle's atlases (budget_compression.h): settings, the compressed
// bundle in memory, its bytes, and the eval budget's compression rows.
#include "ref/studies/budget_compression.h"

#include "ref/bundle/compress.h"
#include "ref/bundle/manifest_arrays.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/studies/eval.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// Every present atlas of the bundle, in a fixed order (terms, sign parts, surface then view).
std::vector<Atlas*> atlases(Bundle& b) {
  std::vector<Atlas*> out;
  for (BundleTerm& t : b.terms)
    for (int s = 0; s < 2; ++s)
      for (Atlas* a : {&t.surface[s], &t.view[s]})
        if (a->present()) out.push_back(a);
  return out;
}

std::vector<const Atlas*> atlases(const Bundle& b) {
  std::vector<const Atlas*> out;
  for (const BundleTerm& t : b.terms)
    for (int s = 0; s < 2; ++s)
      for (const Atlas* a : {&t.surface[s], &t.view[s]})
        if (a->present()) out.push_back(a);
  return out;
}

// RGBA8: what a driver keeps an RGB8 texture as (the fourth byte padding).
constexpr long long kRgba8BytesPerTexel = 4;
constexpr long long kBc1BytesPerBlock = 8;

long long rgba8_bytes(const Atlas& a) { return kRgba8BytesPerTexel * a.width * a.height; }
long long bc1_bytes(const Atlas& a) {
  return kBc1BytesPerBlock * ((a.width + 3) / 4) * ((a.height + 3) / 4);
}

// compress.h's mode of a setting.
std::string compress_mode(const CompressionSetting& s) {
  if (!s.quant_steps.empty()) return s.pack ? kCompressPack : kCompressQuant;
  return s.vq && s.bc1 ? kCompressVqBc1 : s.vq ? kCompressVq : kCompressBc1;
}

// compress.h's options of a setting.
CompressOptions compress_options(const CompressionSetting& s) {
  CompressOptions o;
  o.mode = compress_mode(s);
  o.vq = s.vq_options;
  o.quant_steps = s.quant_steps;
  return o;
}

bool parse_int(const std::string& s, int& v) {
  if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos) return false;
  v = std::stoi(s);
  return true;
}

}  // namespace

std::string CompressionSetting::name() const {
  if (none()) return "none";
  if (!quant_steps.empty()) return (pack ? "pack" : "quant") + quant_steps_text(quant_steps, '-');
  std::string s;
  if (vq) s = "vq" + std::to_string(vq_options.block) + "x" + std::to_string(vq_options.codebook_size);
  if (bc1) s += std::string(vq ? "+" : "") + "bc1";
  return s;
}

CompressionSetting parse_compression_setting(const std::string& text) {
  CompressionSetting s;
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("compression '" + text + "': " + why + " (the forms: " + kCompressionForms + ")");
  };
  if (text == "none") return s;
  const bool pack = text.rfind("pack", 0) == 0;
  if (pack || text.rfind("quant", 0) == 0) {  // quant, quantA-B-..., pack, packA-B-...
    s.pack = pack;
    const std::string word = pack ? "pack" : "quant";
    const std::string steps = text.substr(word.size());
    if (steps.empty()) {
      s.quant_steps = kQuantDefaultSteps;
      return s;
    }
    std::size_t at = 0;
    while (at <= steps.size()) {
      const std::size_t dash = std::min(steps.find('-', at), steps.size());
      int step = 0;
      if (!parse_int(steps.substr(at, dash - at), step) || step < 1 || step > kQuantMaxStep)
        throw bad("expected " + word + "A-B-..., steps 1.." + std::to_string(kQuantMaxStep) + ", e.g. " + word + "1-16");
      s.quant_steps.push_back(step);
      at = dash + 1;
    }
    return s;
  }
  std::string rest = text;
  const std::string plus_bc1 = "+bc1";
  if (rest == "bc1") {
    s.bc1 = true;
    return s;
  }
  if (rest.size() > plus_bc1.size() && rest.compare(rest.size() - plus_bc1.size(), plus_bc1.size(), plus_bc1) == 0) {
    s.bc1 = true;
    rest.resize(rest.size() - plus_bc1.size());
  }
  if (rest.rfind("vq", 0) != 0) throw bad("unknown form");
  s.vq = true;
  rest = rest.substr(2);
  if (!rest.empty()) {
    const std::size_t x = rest.find('x');
    int block = 0, size = 0;
    if (x == std::string::npos || !parse_int(rest.substr(0, x), block) || !parse_int(rest.substr(x + 1), size))
      throw bad("expected vqBxC, e.g. vq4x256");
    s.vq_options.block = block;
    s.vq_options.codebook_size = size;
  }
  try {
    validate_vq_options(s.vq_options);
  } catch (const std::invalid_argument& e) {
    throw bad(e.what());
  }
  return s;
}

// The bundle compressed by the bundle side's own encoder (ref/bundle/compress.h
// compress_bundle: the same code `lfm process --compress` runs), so a sweep row measures the
// bundle a user gets.
Bundle compressed_bundle(const Bundle& b, const CompressionSetting& s, int threads, BundleBytes* stored) {
  Bundle out = b;
  for (Atlas* a : atlases(out)) a->values.clear();
  if (stored) *stored = {};
  if (s.none()) return out;
  compress_bundle(out, compress_options(s), threads);
  if (stored)
    for (const Atlas* a : atlases(out)) {
      const long long n = a->format == AtlasFormat::bc1
                              ? static_cast<long long>(ktx_bc1_bytes(a->width, a->height, a->bc1).size())
                              : static_cast<long long>(a->stored.size());
      stored->total += n;
      (a->file.rfind("surface", 0) == 0 ? stored->surface : stored->view) += n;
    }
  return out;
}

CompressionBytes compression_bytes(const Bundle& b, const CompressionSetting& s, const fs::path& written_dir,
                                   const BundleBytes& stored, long long compressed_manifest) {
  CompressionBytes out;
  const BundleBytes on_disk = bundle_bytes(written_dir);
  const std::vector<const Atlas*> in = atlases(b);
  for (const Atlas* a : in) out.gpu_rgba8 += rgba8_bytes(*a);
  if (s.none()) {
    out.file = on_disk.total;
    out.gpu = out.gpu_rgba8;
    return out;
  }
  out.file = compressed_manifest + stored.total;
  for (const Atlas* a : in) out.gpu += s.bc1 ? bc1_bytes(*a) : rgba8_bytes(*a);
  return out;
}

long long compressed_manifest_bytes(const Bundle& b, const CompressionSetting& s) {
  if (s.none()) throw std::logic_error("compressed_manifest_bytes: not a compression");
  return manifest_bytes_as_written(compressed_layout(b, compress_options(s)), true);
}

long long light_field_bytes(const ResampledLightField& lf) {
  // Per triangle, its texels times the view cells of its map (vertex-centred: the largest of
  // its corners' maps), three channels: the surface light field as resampled, each texel once
  // (the vertex-centred matrices hold each texel in three hat-weighted parts).
  long long total = 0;
  for (std::size_t t = 0; t < lf.textures.size(); ++t) {
    long long cells = 0;
    if (lf.partition == Partition::triangle_centred) {
      if (t < lf.view_maps.size()) cells = static_cast<long long>(lf.view_maps[t].cells.size());
    } else {
      for (int v : lf.mesh.triangles[t])
        if (v >= 0 && static_cast<std::size_t>(v) < lf.view_maps.size())
          cells = std::max(cells, static_cast<long long>(lf.view_maps[v].cells.size()));
    }
    total += static_cast<long long>(lf.textures[t].texels()) * cells * 3;
  }
  return total;
}

long long photograph_bytes(const PipelineInput& in) {
  long long total = 0;
  for (const CameraView& v : in.calibration.views) total += 3LL * v.width * v.height;
  return total;
}

std::vector<CompressionSetting> budget_compression_settings() {
  std::vector<CompressionSetting> out;
  for (const char* name : {"vq", "bc1", "vq+bc1", "quant", "pack"}) {
    out.push_back(parse_compression_setting(name));
  }
  return out;
}

std::vector<CompressionRow> compression_rows(const Bundle& b, const std::vector<EvalTarget>& held,
                                             const raster::Profile& profile, int threads) {
  return compression_rows(
      b,
      [&](const Bundle& c) {
        PooledScores like{};
        for (const EvalTarget& tr : held)
          pool(like, score_regions(tr.like, render_frame(c, tr.view, profile, RenderFault::none, threads), tr.masks_like));
        return region_psnr(like);
      },
      threads);
}

std::vector<CompressionRow> compression_rows(const Bundle& b, const std::function<RegionPsnr(const Bundle&)>& score,
                                             int threads) {
  std::vector<CompressionRow> rows;
  for (const CompressionSetting& s : budget_compression_settings()) {
    CompressionRow row;
    row.stage = s.name();
    row.detail = "compressed atlases: " +
                 (!s.quant_steps.empty() ? "texels to multiples of " + quant_steps_text(s.quant_steps, ',') + " by term" +
                                               (s.pack ? ", range-coded, hypotenuses derived" : "")
                  : s.vq ? "VQ " + std::to_string(s.vq_options.block) + "x" + std::to_string(s.vq_options.block) +
                               " blocks, " + std::to_string(s.vq_options.codebook_size) + " codewords" +
                               (s.bc1 ? ", then BC1" : "")
                         : std::string("BC1"));
    row.psnr = score(compressed_bundle(b, s, threads));
    rows.push_back(std::move(row));
  }
  return rows;
}

void append_compression_rows(std::vector<BudgetRow>& rows, const std::vector<CompressionRow>& compression) {
  if (rows.empty()) throw std::invalid_argument("append_compression_rows: no rasterization row to compare with");
  const RegionPsnr base = rows.back().psnr;
  for (const CompressionRow& c : compression) {
    BudgetRow r;
    r.stage = c.stage;
    r.detail = c.detail;
    r.psnr = c.psnr;
    for (int k = 0; k < kRegionCount; ++k) r.cost_db[k] = base.db[k] - c.psnr.db[k];
    rows.push_back(std::move(r));
  }
}

}  // namespace lfm
