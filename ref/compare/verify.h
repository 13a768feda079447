// lfm verify: compares a render (ACTUAL) against our golden image (EXPECTED) and says pass,
// warn or fail, the way OpenImageIO's idiff does, with dEQP's comparators (VK-GL-CTS
// framework/common/tcuImageCompare.cpp): an exact comparator, a per-channel integer threshold,
// and the threshold with pixel-position deviation. The comparator lives apart from rendering
// (STYLE.md); it reads two images and, optionally, a ToleranceMap that the renderer derives
// from the bundle and the camera.
//
// What is compared
// - RGB only, 8 bits per channel. Alpha is ignored: under ONE/ONE blending a renderer's alpha
//   is its clear alpha plus the passes' alphas, which depends on glClearColor, not on LFM.
//   Any format and bit depth OpenImageIO reads is converted to 8-bit RGB by OpenImageIO
//   (round to nearest, clamped to [0, 1]); 1- and 2-channel images are grey (+ alpha). Colour
//   is read as stored (unassociated: not premultiplied by the alpha). The frame is the display
//   window; a data window offset (PNG oFFs, EXR dataWindow) places the pixels in it, as idiff.
// - Counted pixels: with a map, those it marks `covered`, plus any pixel either image paints
//   (differs from the background colour); without a map, the pixels that differ from the
//   background colour in either image. Every statistic is over counted pixels only, so a big
//   empty frame does not inflate the identical fraction or the PSNR.
// - Outside coverage: with a map, a pixel neither covered nor ambiguous that either image
//   paints is a stray fragment: always an error (counted in `outside_coverage` and in
//   `over_threshold`; the status is fail, never warn), whatever its difference.
//
// Thresholds (per pixel, per channel, in 8-bit units "LSB"; a channel passes when
// |expected - actual| <= threshold):
// - exact: 0, and position deviation is off: pass only when every counted pixel is identical.
// - fixed N: N everywhere.
// - auto (needs a map): auto_threshold(passes(pixel)) = kAutoBaseLsb +
//   ceil(kAutoSqrtPassLsb * sqrt(passes)), at most 255. Each blended pass may round its
//   bilinear lookups, its product and its blend differently in a correct implementation, by at
//   most about one unit either way (FACTS.md: llvmpipe and softpipe differ by 1 after 2
//   passes), with no common sign between implementations that round to nearest: the
//   differences add like a random walk, not linearly. Measured (ref/conform/SPEC.md, per
//   camera): the exact profile against OSMesa llvmpipe / softpipe on bunny
//   bundles, 30 term passes, differs by at most 5 away from ambiguous edge pixels, where the
//   auto threshold is 12 (softpipe's 172 and 159 are silhouette pixels passed by deviation); a linear bound (31) would let real faults
//   through (a slot's atlas rectangle off by one texel differs by up to 20).
//
// Mean bound (auto only): the mean absolute difference over counted pixels and channels that
// are not ambiguous (edge pixels another rasterizer may cover differently are left out) must
// not exceed kAutoMeanLsb. The per-pixel threshold has to allow the worst rounding drift of a
// correct implementation at every pixel; over a whole image those drifts mostly cancel, while a
// fault that shifts a texture, a coordinate or a pass moves whole regions by a few units each.
// Measured (ref/compare/README.md): correct implementations (OSMesa llvmpipe / softpipe against the
// exact profile) have means 0.35-0.67 on the bunny's three cameras and 0.30-0.48 on the cube;
// `slot-rect-off-by-one` on the cube stays under every per-pixel threshold (max 9, threshold 12:
// the cube's atlases are nearly flat within a checker square) but has mean 1.76.
//
// Position deviation (dEQP intThresholdPositionDeviationCompare): a pixel over its threshold
// passes when BOTH its expected colour is within threshold of some actual pixel within
// Chebyshev distance P AND its actual colour is within threshold of some expected pixel within
// distance P (bilateral, so a missing edge and an extra edge both fail). The threshold used is
// the tested pixel's. With a map, deviation applies only at `ambiguous` pixels (where two
// correct rasterizers may decide coverage differently); without a map, everywhere when P > 0.
// The CLI defaults P to kDefaultAmbiguousDeviation with --tolerance auto, else to 0.
//
// Declared precision (a map with `alternatives`): an implementation that snaps vertices more
// coarsely than 8 subpixel bits (OpenGL ES and Vulkan allow 4; `lfm verify --subpixel-bits`)
// resolves coverage and visibility differently near edges and where surfaces meet at nearly
// equal depth. The map then holds the expected frame rendered by our rasterizer at that
// precision (render.h coarser_rasterizations), and an ambiguous pixel over its threshold also
// passes when it is within threshold of one of those frames (`alternative_passes`): the colour
// a correct rasterizer of that precision gives there, not merely a colour seen nearby.
//
// Status (verify_exit_code gives lfm's exit status, ref/base/exit_status.h: pass and warn 0, a
// warning being printed, not failed on; fail and size mismatch 1):
// - pass: no pixel over threshold (exact: every counted pixel identical);
// - warn: pixels over threshold exist, but none is outside coverage, each one's largest channel
//   difference is at most twice its threshold, and their number is at most kWarnFraction of the
//   counted pixels;
// - fail: anything else, or (auto) the mean bound is exceeded (`mean_over_limit`);
//   size_mismatch: the two images differ in width or height.
//
// Diff image (same size, RGB8, row 0 = top), colour key:
//   dark grey (32,32,32) not counted (background in both / not covered)
//   black                identical
//   blue                 differs within threshold: blue = 96 + 159 * d / threshold
//   yellow (255,255,0)   over threshold, passed by position deviation or by the declared
//                        precision's rasterization only
//   red                  over threshold: red = 128 + 127 * min(1, (d - threshold) / 32)
//   magenta (255,0,255)  outside coverage (a stray fragment, see above)
// where d is the pixel's largest channel difference.
//
// Does not implement: dEQP's fuzzy comparator, per-channel weights, perceptual metrics,
// alpha comparison, images with more than one subimage (the first is read).
#pragma once

#include "ref/base/exit_status.h"
#include "ref/base/image_io.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <cmath>
#include <vector>

namespace lfm {

// ---- Tunable constants (one definition each) ----
// Auto threshold (see "Thresholds" above for the reasoning and the measurements).
inline constexpr int kAutoBaseLsb = 1;             // one rounding of the final 8-bit value
inline constexpr double kAutoSqrtPassLsb = 2.0;    // LSB per sqrt(pass): twice the random walk
inline int auto_threshold(int passes) {
  const int t = kAutoBaseLsb + static_cast<int>(std::ceil(kAutoSqrtPassLsb * std::sqrt(static_cast<double>(passes))));
  return t < 255 ? t : 255;
}
// Mean absolute difference allowed with --tolerance auto (see "Mean bound" above).
inline constexpr double kAutoMeanLsb = 1.0;
// Position deviation used at ambiguous pixels with --tolerance auto when --position-deviation
// is not given: one pixel, the largest move an edge decided the other way can cause.
inline constexpr int kDefaultAmbiguousDeviation = 1;
// Largest --position-deviation accepted: beyond this a shift is not a rasterization ambiguity.
inline constexpr int kMaxPositionDeviation = 16;
// Warn when at most this share of counted pixels is over threshold (and within twice it):
// one pixel in ten thousand, the README's glcheck bar (identical_fraction >= 0.9999).
inline constexpr double kWarnFraction = 1e-4;
inline constexpr int kWarnThresholdFactor = 2;  // "within twice their threshold"

// Histogram of per-pixel largest channel differences: bins start at these values
// (0, 1, 2, 3, 4-7, 8-15, 16-31, 32+).
inline constexpr std::array<int, 8> kHistogramLowerEdges{0, 1, 2, 3, 4, 8, 16, 32};

// Per pixel, row-major, row 0 = the TOP row of the image file; each vector has width*height
// entries (or is empty: `passes` empty means 0 everywhere, `ambiguous` empty means nowhere).
struct ToleranceMap {
  int width = 0, height = 0;
  std::vector<std::uint8_t> covered;     // the object covers the pixel (from the pass plan)
  std::vector<std::uint16_t> passes;     // how many passes of the pass plan wrote the pixel
  std::vector<std::uint8_t> ambiguous;   // pixel centre within a tiny distance of a visible edge
  // EXPECTED's background (the bundle's clear colour, 8-bit) when known: the CLI uses it as
  // VerifyOptions::background unless --background is given (verify_images itself reads only
  // the options).
  std::optional<std::array<std::uint8_t, 3>> background;
  // EXPECTED as rasterized at the implementation's declared, coarser subpixel precision (one
  // frame per fill rule; RGB8, the images' size; empty: 8 bits, nothing declared).
  std::vector<ImageU8> alternatives;
  int subpixel_bits = 8;  // the precision the map was built for (render.h kDefaultSubpixelBits)
};

struct VerifyOptions {
  bool exact = false;           // pass only when identical; threshold 0, no position deviation
  bool auto_tolerance = false;  // per-pixel threshold from the map's pass counts
  int threshold = 0;            // fixed threshold (LSB) when neither exact nor auto, 0..255
  int position_deviation = 0;   // P (pixels), 0..kMaxPositionDeviation; 0 = off
  std::array<std::uint8_t, 3> background{0, 0, 0};
};

enum class VerifyStatus { pass, warn, fail, size_mismatch };

struct PixelLocation {
  int x = -1, y = -1, channel = -1;  // -1: none (no difference)
};

// The first pixel (lowest y, then x) over its threshold.
struct PixelFailure {
  int x = 0, y = 0;
  std::array<std::uint8_t, 3> expected{}, actual{};
  int threshold = 0;
  bool outside_coverage = false;
};

struct VerifyResult {
  VerifyStatus status = VerifyStatus::pass;
  int width = 0, height = 0;                // EXPECTED's size
  int actual_width = 0, actual_height = 0;  // differ from width/height only on size mismatch
  VerifyOptions options;                    // what ran
  bool with_map = false;
  int subpixel_bits = 8;                    // the map's declared precision (8 without a map)
  std::int64_t counted_pixels = 0, identical_pixels = 0;
  double identical_fraction = 1;            // 1 when nothing is counted
  int max_diff = 0;
  PixelLocation max_diff_at;                // first pixel/channel reaching max_diff
  std::int64_t over_threshold = 0;          // includes outside_coverage
  std::int64_t deviation_passes = 0;        // over threshold, passed by position deviation
  std::int64_t alternative_passes = 0;      // over threshold, passed by the declared precision's frame
  std::int64_t outside_coverage = 0;
  double mean_abs_diff = 0, rmse = 0;       // over counted pixels x 3 channels
  double interior_mean_abs_diff = 0;        // the same over counted pixels not ambiguous
  bool mean_over_limit = false;             // auto: interior_mean_abs_diff > kAutoMeanLsb (a fail)
  std::optional<double> psnr_db;            // peak 255; empty when rmse == 0 (infinite)
  std::array<std::int64_t, kHistogramLowerEdges.size()> histogram{};
  int threshold_min = 0, threshold_max = 0;  // over counted pixels (auto varies)
  std::optional<PixelFailure> first_failure;
};

// An input image that cannot be read (missing, not an image, corrupt, non-finite values).
class UnreadableImageError : public std::runtime_error {
 public:
  UnreadableImageError(std::string path, const std::string& why);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Options that make no sense (auto without a map, exact with a threshold, out of range).
class VerifyUsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Reads any image OpenImageIO reads as 8-bit RGB (channels == 3; see the header comment).
// Throws UnreadableImageError naming the file and why.
ImageU8 load_image8(const std::string& path);

// Throws VerifyUsageError when `options` make no sense (with or without a map); verify_images
// calls it, the CLI calls it first so that option errors come before file errors.
void validate_verify_options(const VerifyOptions& options, bool with_map);

// Compares two 3-channel ImageU8s. `map` may be null; when given it must have the images'
// size. `diff_out`, when given, receives the diff image (left empty on size mismatch).
// Throws VerifyUsageError for bad options, std::invalid_argument for malformed images or map.
VerifyResult verify_images(const ImageU8& expected, const ImageU8& actual,
                           const VerifyOptions& options, const ToleranceMap* map,
                           ImageU8* diff_out = nullptr);

// The per-pixel threshold `options` gives at pixel index i (auto reads map->passes).
int pixel_threshold(const VerifyOptions& options, const ToleranceMap* map, std::size_t i);

// The exit status of a verdict (ref/base/exit_status.h): kExitOk for pass and warn, kExitFailure
// for fail and size_mismatch.
int verify_exit_code(VerifyStatus status);
const char* verify_status_name(VerifyStatus status);  // "pass", "warn", "fail", "size_mismatch"

// The one JSON object `lfm verify --json` prints (no Inf/NaN: psnr_db is null when identical).
nlohmann::json verify_result_json(const VerifyResult& result);
// The short human summary `lfm verify` prints (a few lines, newline-terminated).
std::string verify_summary(const VerifyResult& result);

}  // namespace lfm
