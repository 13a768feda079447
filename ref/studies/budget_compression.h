// What compressing a bundle's atlases costs, measured where everything is measured: the
// compression rows of the eval budget (`lfm eval --budget`: after the rasterization row, one
// row per compression, each against the uncompressed frame) and the compression settings of
// `lfm sweep` (ref/studies/SWEEP.md "Compression") share these functions.
//
// A compression setting, as `lfm sweep --compress` spells it:
//   none           the 8-bit atlases as PNG files, uploaded as RGBA8
//   vq             every atlas vector-quantized (ref/bundle/vq.h, one codebook per atlas: per
//                  term, sign part and kind, as the LFM paper codes the maps of each term),
//                  decoded to RGB8 before rendering; `vqBxC` sets the block side B and the
//                  codebook size C (vq = vq4x256, the defaults of vq.h)
//   bc1            every atlas stored as BC1 blocks (ref/bundle/compress.h), sampled as the
//                  profile decodes them
//   vq+bc1, vqBxC+bc1   VQ, then the decoded atlas BC1-encoded: what a GPU holds is BC1
//   quantA-B-...   each term's texels rounded to multiples of its step (A for term 1, B for
//                  term 2, the last repeating; compress.h quant), PNG files; quant alone is
//                  compress.h's default steps
//   pack, packA-B-...   quant's texels, each atlas range-coded by the layout (ref/bundle/pack.h,
//                  .lfmp files): the quant setting's frames, fewer bytes
// The compressed bundle is made in memory from the tiled one (compressed_bundle), so every
// setting of one factorization is compressed from the same atlases.
//
// Bytes (compression_bytes): the file bytes a bundle of the setting stores (manifest plus
// atlas files) and the GPU texture bytes of its atlases: RGBA8 (4 bytes a texel, what a driver
// keeps an RGB8 upload as) for PNG and VQ-decoded atlases, 8 bytes a 4 x 4 block for BC1.
// The paper's ratios are taken against the raw resampled light field (light_field_bytes: every
// owner's matrix at one byte per channel) and against the photographs (photograph_bytes).
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/bundle/vq.h"
#include "ref/resampling/resampling.h"
#include "ref/studies/eval_score.h"
#include "ref/studies/eval_targets.h"

#include "raster/profile.h"

#include <functional>
#include <string>
#include <vector>

namespace lfm {

struct BudgetRow;  // eval.h

struct CompressionSetting {
  bool vq = false, bc1 = false;
  VqOptions vq_options;
  std::vector<int> quant_steps;  // non-empty: quant or pack (neither vq nor bc1)
  bool pack = false;             // with quant_steps: pack's files
  bool none() const { return !vq && !bc1 && quant_steps.empty(); }
  // "none", "vq4x256", "bc1", "vq4x256+bc1", "quant1-16", "pack1-16": the canonical spelling
  // (a sweep row's key).
  std::string name() const;
};
// Parses a setting ("none", "vq", "vq2x1024", "bc1", "vq+bc1", "vq4x64+bc1"); throws
// std::invalid_argument naming the text and listing the forms.
CompressionSetting parse_compression_setting(const std::string& text);
inline constexpr const char* kCompressionForms =
    "none, vq, vqBxC (block B = 1, 2, 4, 8; codebook C), bc1, vq+bc1, vqBxC+bc1, quant, quantA-B-... (the terms' steps), pack, packA-B-...";

// The bundle with its atlases compressed as `s` says (a copy; `b` is not changed). Atlas::rgb
// holds the texels a renderer sees (VQ: the decoded codewords; BC1: as compress.h decodes);
// the float atlases are dropped (they no longer describe the texels). Each atlas is coded
// `threads` at a time; the result does not depend on it. `stored`, when given, gets the bytes
// of the compressed atlases' files (VQ: vq_serialize of each atlas; BC1: its KTX file; none:
// 0, the PNG files being measured on disk; quant: each atlas's PNG, Atlas::stored): total,
// surface and view (manifest 0).
Bundle compressed_bundle(const Bundle& b, const CompressionSetting& s, int threads,
                         BundleBytes* stored = nullptr);

struct CompressionBytes {
  long long file = 0;      // manifest + atlas files as stored
  long long gpu = 0;       // texture memory of every atlas (RGBA8, or BC1 blocks)
  long long gpu_rgba8 = 0; // the same atlases uploaded as RGBA8
};
// `written_dir`: the bundle `b` (uncompressed) written there, whose manifest and PNG sizes are
// measured; a compressed setting's atlas files are compressed_bundle's `stored`, and its
// manifest `compressed_manifest` bytes (compressed_manifest_bytes: as `lfm process --compress`
// writes it).
CompressionBytes compression_bytes(const Bundle& b, const CompressionSetting& s,
                                   const std::filesystem::path& written_dir, const BundleBytes& stored,
                                   long long compressed_manifest);
// The bytes of the manifest `lfm process --compress` writes for bundle `b` (uncompressed)
// compressed as `s`: the compact manifest (manifest_arrays.h write_processed_bundle), counted
// from compressed_layout without coding an atlas.
long long compressed_manifest_bytes(const Bundle& b, const CompressionSetting& s);

// The raw resampled light field: every owner's matrix (surface texels x view cells x 3
// channels) at one byte a value; and the photographs at one byte a channel.
long long light_field_bytes(const ResampledLightField& lf);
long long photograph_bytes(const PipelineInput& in);

// One compression row of the eval budget: PSNR of the compressed bundle's frames against the
// like-for-like truth (per region). stage: the setting's name ("vq4x256"), detail: what it is.
struct CompressionRow {
  std::string stage, detail;
  RegionPsnr psnr;
};
// The settings the budget measures: vq, bc1, vq+bc1, quant, pack (compress.h defaults).
std::vector<CompressionSetting> budget_compression_settings();
// The rows for bundle `b` at the held-out targets (masks made) under `profile`.
std::vector<CompressionRow> compression_rows(const Bundle& b, const std::vector<EvalTarget>& held,
                                             const raster::Profile& profile, int threads);
// The same rows with the frames scored by `score` (eval's own scorer of a bundle at the
// held-out cameras, EvalContext::score: what `lfm eval --budget` prints).
std::vector<CompressionRow> compression_rows(const Bundle& b, const std::function<RegionPsnr(const Bundle&)>& score,
                                             int threads);
// Appends them to a budget (eval.h eval_budget's rows, the last the rasterization row), each
// row's cost the drop from the rasterization row (the compressions are alternatives, not
// stages one after another).
void append_compression_rows(std::vector<BudgetRow>& rows, const std::vector<CompressionRow>& compression);

}  // namespace lfm
