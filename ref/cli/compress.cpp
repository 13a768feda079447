// lfm compress: an existing bundle's atlases compressed (ref/bundle/compress.h), written as a
// new bundle; the same bytes `lfm process --compress` writes for that bundle, without
// resampling or factorizing again.
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/manifest_arrays.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct CompressArgs {
  std::string bundle, out, mode;
  int vq_block = lfm::kVqDefaultBlock, vq_codebook = lfm::kVqDefaultCodebookSize;
  std::vector<int> quant_steps;
  int threads = lfm::cli::default_threads();
  bool errors = false, full_manifest = false, compact_manifest = false;  // compact: the default
};

// --errors: where the compression's texel error is, per atlas and by the size of the source
// texel's value (its largest channel), the question being whether small values lose most.
// The classes' bounds: 0 (unused or zero texels), 1-15 and 16-63 (the weak terms and the
// negative parts: a 5-bit RGB565 endpoint steps by 255/31 = 8.2 there), 64 and more.
constexpr std::array<int, 4> kErrorClassLow = {0, 1, 16, 64};
constexpr const char* kErrorClassNames[4] = {"0", "1-15", "16-63", "64-255"};

struct AtlasError {
  std::array<double, 4> sse{};
  std::array<long long, 4> texels{};
};

// The source atlas (w x h) against the compressed one's texels (stride `stride`: BC1 pads).
AtlasError atlas_error(const std::vector<std::uint8_t>& src, int w, int h, const std::vector<std::uint8_t>& out,
                       int stride) {
  AtlasError e;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* p = src.data() + (static_cast<std::size_t>(y) * w + x) * 3;
      const std::uint8_t* q = out.data() + (static_cast<std::size_t>(y) * stride + x) * 3;
      const int top = std::max({p[0], p[1], p[2]});
      int c = 0;
      while (c + 1 < 4 && top >= kErrorClassLow[c + 1]) ++c;
      for (int k = 0; k < 3; ++k) e.sse[c] += static_cast<double>(p[k] - q[k]) * (p[k] - q[k]);
      ++e.texels[c];
    }
  return e;
}

void print_errors(const std::vector<std::string>& names, const std::vector<AtlasError>& errors) {
  std::printf("texel error (RMSE in 8-bit units over R, G, B) by the source texel's largest channel:\n");
  std::printf("  %-22s", "atlas");
  for (const char* c : kErrorClassNames) std::printf(" %9s %6s", c, "rmse");
  std::printf(" %8s\n", "all");
  AtlasError total;
  auto row = [](const char* name, const AtlasError& e) {
    std::printf("  %-22s", name);
    double sse = 0;
    long long n = 0;
    for (int c = 0; c < 4; ++c) {
      std::printf(" %9lld %6.2f", e.texels[c], e.texels[c] ? std::sqrt(e.sse[c] / (3.0 * e.texels[c])) : 0.0);
      sse += e.sse[c];
      n += e.texels[c];
    }
    std::printf(" %8.2f\n", n ? std::sqrt(sse / (3.0 * n)) : 0.0);
  };
  for (std::size_t i = 0; i < names.size(); ++i) {
    row(names[i].c_str(), errors[i]);
    for (int c = 0; c < 4; ++c) {
      total.sse[c] += errors[i].sse[c];
      total.texels[c] += errors[i].texels[c];
    }
  }
  row("all atlases", total);
}

const lfm::cli::Command compress_cmd{
    "", "compress",
    "write a bundle's atlases compressed (bc1, vq, vq+bc1, quant, pack) as a new bundle, bytes before and after",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<CompressArgs>();
      app.add_option("BUNDLE", a->bundle, "an uncompressed bundle folder (lfm process)")->required();
      app.add_option("--compress", a->mode, std::string("the compression: ") + lfm::kCompressModes)->required();
      app.add_option("--out", a->out, "the compressed bundle's folder (created, or replaced whole when it "
                                      "holds a bundle)")->required();
      app.add_option("--vq-block", a->vq_block, "VQ block side in texels (1, 2, 4 or 8; vq+bc1: 4)")->capture_default_str();
      app.add_option("--vq-codebook", a->vq_codebook, "VQ codebook size, 1 to 65536 codewords")->capture_default_str();
      lfm::cli::add_quant_steps_option(app, a->quant_steps);
      app.add_option("--threads", a->threads, "worker threads (the files do not depend on it)")
          ->check(lfm::cli::kThreadsCheck);
      auto* compact = app.add_flag("--compact-manifest", a->compact_manifest, "the default: the manifest's per-vertex and per-triangle "
                                   "arrays in a deflated binary file, manifest_arrays.bin (ref/bundle/README.md "
                                   "\"Compact manifest\"), as lfm process --compress writes them");
      app.add_flag("--full-manifest", a->full_manifest,
                   "keep those arrays in manifest.json as JSON text instead")
          ->excludes(compact);
      app.add_flag("--errors", a->errors,
                   "also print each atlas's texel error (compressed against the 8-bit source) by the size of the "
                   "source texels' values");
      return [a] {
        lfm::CompressOptions o;
        o.mode = a->mode;
        o.vq.block = a->vq_block;
        o.vq.codebook_size = a->vq_codebook;
        o.quant_steps = a->quant_steps;
        lfm::cli::option_value("--compress", [&] {
          lfm::check_compress_options(o);
          if (o.mode.empty()) throw std::invalid_argument(std::string("expected ") + lfm::kCompressModes);
          return 0;
        });
        if (fs::absolute(a->out).lexically_normal() == fs::absolute(a->bundle).lexically_normal())
          throw lfm::cli::UsageError("--out: names BUNDLE itself; write the compressed bundle beside it");
        lfm::check_bundle_folder(a->out);
        lfm::Bundle b = lfm::read_bundle(a->bundle);
        if (b.compression.active())
          throw std::runtime_error(a->bundle + ": already compressed (" + b.compression.mode +
                                   "); compress the bundle lfm process wrote without --compress");
        std::vector<std::string> names;
        std::vector<std::array<int, 2>> sizes;
        std::vector<std::vector<std::uint8_t>> sources;
        for (lfm::BundleTerm& t : b.terms)
          for (int s = 0; s < 2; ++s)
            for (lfm::Atlas* x : {&t.surface[s], &t.view[s]})
              if (a->errors && x->present()) {
                names.push_back(x->file.substr(0, x->file.rfind('.')));
                sizes.push_back({x->width, x->height});
                sources.push_back(x->rgb);
              }
        lfm::compress_bundle(b, o, a->threads);
        std::vector<AtlasError> errors;
        std::size_t i = 0;
        for (lfm::BundleTerm& t : b.terms)
          for (int s = 0; s < 2; ++s)
            for (lfm::Atlas* x : {&t.surface[s], &t.view[s]})
              if (a->errors && x->present()) {
                errors.push_back(atlas_error(sources[i], sizes[i][0], sizes[i][1], x->rgb, x->width));
                ++i;
              }
        if (!a->full_manifest) lfm::write_bundle_compact_manifest(b, a->out, a->threads);
        else lfm::write_bundle(b, a->out, false, a->threads);
        const lfm::BundleBytes before = lfm::bundle_bytes(a->bundle), after = lfm::bundle_bytes(a->out);
        std::printf("bundle %s: %s, %lld bytes (atlases %lld, manifest %lld), from %lld bytes (atlases %lld)\n",
                    a->out.c_str(), o.mode.c_str(), after.total, after.surface + after.view, after.manifest,
                    before.total, before.surface + before.view);
        if (a->errors) print_errors(names, errors);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
