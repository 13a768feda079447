// lfm compress: an existing bundle's atlases compressed (ref/bundle/compress.h), written as a
// new bundle; the same bytes `lfm process --compress` writes for that bundle, without
// resampling or factorizing again.
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace {

namespace fs = std::filesystem;

struct CompressArgs {
  std::string bundle, out, mode;
  int vq_block = lfm::kVqDefaultBlock, vq_codebook = lfm::kVqDefaultCodebookSize;
  int threads = lfm::cli::default_threads();
};

const lfm::cli::Command compress_cmd{
    "", "compress",
    "write a bundle's atlases compressed (bc1, vq, vq+bc1) as a new bundle, bytes before and after",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<CompressArgs>();
      app.add_option("BUNDLE", a->bundle, "an uncompressed bundle folder (lfm process)")->required();
      app.add_option("--compress", a->mode, std::string("the compression: ") + lfm::kCompressModes)->required();
      app.add_option("--out", a->out, "the compressed bundle's folder (created, or replaced whole when it "
                                      "holds a bundle)")->required();
      app.add_option("--vq-block", a->vq_block, "VQ block side in texels (1, 2, 4 or 8; vq+bc1: 4)")->capture_default_str();
      app.add_option("--vq-codebook", a->vq_codebook, "VQ codebook size, 1 to 65536 codewords")->capture_default_str();
      app.add_option("--threads", a->threads, "worker threads (the files do not depend on it)")
          ->check(lfm::cli::kThreadsCheck);
      return [a] {
        lfm::CompressOptions o;
        o.mode = a->mode;
        o.vq.block = a->vq_block;
        o.vq.codebook_size = a->vq_codebook;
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
        lfm::compress_bundle(b, o, a->threads);
        lfm::write_bundle(b, a->out, false, a->threads);
        const lfm::BundleBytes before = lfm::bundle_bytes(a->bundle), after = lfm::bundle_bytes(a->out);
        std::printf("bundle %s: %s, %lld bytes (atlases %lld, manifest %lld), from %lld bytes (atlases %lld)\n",
                    a->out.c_str(), o.mode.c_str(), after.total, after.surface + after.view, after.manifest,
                    before.total, before.surface + before.view);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
