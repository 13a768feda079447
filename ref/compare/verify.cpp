#include "ref/compare/verify.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <system_error>

namespace lfm {
namespace {

// Diff image colours (the key is in verify.h).
constexpr std::array<std::uint8_t, 3> kDiffNotCounted{32, 32, 32};
constexpr std::array<std::uint8_t, 3> kDiffIdentical{0, 0, 0};
constexpr std::array<std::uint8_t, 3> kDiffDeviation{255, 255, 0};
constexpr std::array<std::uint8_t, 3> kDiffOutsideCoverage{255, 0, 255};
constexpr int kDiffBlueMin = 96;        // within threshold: 96 .. 255 by d / threshold
constexpr int kDiffRedMin = 128;        // over threshold: 128 .. 255 by the excess
constexpr int kDiffRedFullExcess = 32;  // excess (LSB) that reaches full red
constexpr double kPeak = 255.0;         // PSNR peak for 8-bit channels
constexpr int kMaxThreshold = 255;      // an 8-bit difference never exceeds it

using Rgb = std::array<std::uint8_t, 3>;

Rgb pixel(const ImageU8& im, std::size_t i) {
  return {im.pixels[3 * i], im.pixels[3 * i + 1], im.pixels[3 * i + 2]};
}

int max_channel_diff(const Rgb& a, const Rgb& b) {
  int d = 0;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(a[c]) - int(b[c])));
  return d;
}

int histogram_bin(int d) {
  int bin = 0;
  for (std::size_t k = 0; k < kHistogramLowerEdges.size(); ++k)
    if (d >= kHistogramLowerEdges[k]) bin = static_cast<int>(k);
  return bin;
}

// True when some pixel of `other` within Chebyshev distance p of (x, y) is within `threshold`
// of `colour` in every channel (dEQP's search of the deviated neighbourhood).
bool found_near(const Rgb& colour, const ImageU8& other, int x, int y, int p, int threshold) {
  for (int yy = std::max(0, y - p); yy <= std::min(other.height - 1, y + p); ++yy)
    for (int xx = std::max(0, x - p); xx <= std::min(other.width - 1, x + p); ++xx)
      if (max_channel_diff(colour, pixel(other, std::size_t(yy) * other.width + xx)) <= threshold)
        return true;
  return false;
}

void check_image(const ImageU8& im, const char* which) {
  if (im.channels != 3 || im.width < 0 || im.height < 0 ||
      im.pixels.size() != std::size_t(im.width) * im.height * 3)
    throw std::invalid_argument(std::string("verify: the ") + which +
                                " image must be 8-bit RGB (3 channels, width*height*3 bytes)");
}

void check_map(const ToleranceMap& m, int w, int h) {
  const std::size_t n = std::size_t(w) * h;
  if (m.width != w || m.height != h)
    throw std::invalid_argument("verify: the tolerance map is " + std::to_string(m.width) + "x" +
                                std::to_string(m.height) + ", the images are " +
                                std::to_string(w) + "x" + std::to_string(h));
  if (m.covered.size() != n || (!m.passes.empty() && m.passes.size() != n) ||
      (!m.ambiguous.empty() && m.ambiguous.size() != n))
    throw std::invalid_argument("verify: the tolerance map's vectors must have width*height entries");
  for (const ImageU8& alt : m.alternatives)
    if (alt.width != w || alt.height != h || alt.channels != 3 || alt.pixels.size() != n * 3)
      throw std::invalid_argument("verify: the tolerance map's alternative frames must be the images' size, RGB8");
}

// Pixel i of `a` is within `thr` of pixel i of one of the alternative frames.
bool matches_alternative(const std::vector<ImageU8>& alternatives, const std::array<std::uint8_t, 3>& a,
                         std::size_t i, int thr) {
  for (const ImageU8& alt : alternatives) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(alt.pixels[i * 3 + c]) - int(a[c])));
    if (d <= thr) return true;
  }
  return false;
}

}  // namespace

void validate_verify_options(const VerifyOptions& o, bool with_map) {
  if (o.exact && o.auto_tolerance)
    throw VerifyUsageError("--exact and --tolerance auto exclude each other");
  if (o.exact && o.position_deviation != 0)
    throw VerifyUsageError("--exact compares without position deviation; drop --position-deviation");
  if (o.auto_tolerance && !with_map)
    throw VerifyUsageError("--tolerance auto needs the pass plan: give --bundle B --camera C "
                           "(or use --tolerance N for a fixed threshold)");
  if (o.threshold < 0 || o.threshold > kMaxThreshold)
    throw VerifyUsageError("--tolerance must be auto or an integer 0..255, got " +
                           std::to_string(o.threshold));
  if (o.position_deviation < 0 || o.position_deviation > kMaxPositionDeviation)
    throw VerifyUsageError("--position-deviation must be 0.." +
                           std::to_string(kMaxPositionDeviation) + ", got " +
                           std::to_string(o.position_deviation));
}

namespace {

Rgb diff_colour_within(int d, int threshold) {
  if (d == 0) return kDiffIdentical;
  return {0, 0, std::uint8_t(kDiffBlueMin + (255 - kDiffBlueMin) * d / std::max(threshold, 1))};
}

Rgb diff_colour_over(int d, int threshold) {
  const int excess = std::min(d - threshold, kDiffRedFullExcess);
  return {std::uint8_t(kDiffRedMin + (255 - kDiffRedMin) * excess / kDiffRedFullExcess), 0, 0};
}

// "0", "1", ..., "4-7", ..., "32+" from kHistogramLowerEdges.
std::string histogram_bin_name(std::size_t k) {
  const int lo = kHistogramLowerEdges[k];
  if (k + 1 == kHistogramLowerEdges.size()) return std::to_string(lo) + "+";
  const int hi = kHistogramLowerEdges[k + 1] - 1;
  return hi == lo ? std::to_string(lo) : std::to_string(lo) + "-" + std::to_string(hi);
}

std::string rgb_text(const Rgb& c) {
  char text[16];
  std::snprintf(text, sizeof text, "(%d,%d,%d)", c[0], c[1], c[2]);
  return text;
}

}  // namespace

UnreadableImageError::UnreadableImageError(std::string path, const std::string& why)
    : std::runtime_error(path + ": " + why), path_(std::move(path)) {}

ImageU8 load_image8(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw UnreadableImageError(path, "file does not exist");
  if (std::filesystem::is_directory(path, ec))
    throw UnreadableImageError(path, "is a directory, not an image file");
  // The file's own RGB values: OpenImageIO premultiplies colour by alpha on reading unless told
  // the data is unassociated, and a render's alpha (its clear alpha) must not touch its RGB.
  // ImageInput rather than ImageBuf(path): no shared ImageCache that could serve an older
  // version of a file rewritten under the same name.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in)
    throw UnreadableImageError(path, "OpenImageIO cannot read it as an image (" +
                                         OIIO::geterror() + ")");
  const OIIO::ImageSpec spec = in->spec();
  if (spec.deep) throw UnreadableImageError(path, "deep images are not supported");
  if (spec.nchannels < 1 || spec.width < 1 || spec.height < 1 || spec.depth != 1)
    throw UnreadableImageError(path, "not a 2D image with at least one channel");
  // Frames start at (0, 0): an origin offset would silently shift one image against the other.
  if (spec.full_x != 0 || spec.full_y != 0)
    throw UnreadableImageError(
        path, "its display window starts at (" + std::to_string(spec.full_x) + ", " +
                  std::to_string(spec.full_y) +
                  "), not (0, 0); save the frame without an origin offset "
                  "(oiiotool FILE --origin +0+0 --fullpixels -o OUT)");
  OIIO::ImageSpec fspec(spec.width, spec.height, spec.nchannels, OIIO::TypeDesc::FLOAT);
  fspec.x = spec.x;
  fspec.y = spec.y;
  fspec.full_x = spec.full_x;
  fspec.full_y = spec.full_y;
  fspec.full_width = spec.full_width;
  fspec.full_height = spec.full_height;
  fspec.channelnames = spec.channelnames;
  OIIO::ImageBuf src(fspec);
  // Integer formats arrive as k / max, float formats as stored.
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, src.localpixels())) {
    const std::string err = in->geterror();
    throw UnreadableImageError(path, "reading its pixels failed (" + err + ")");
  }
  in->close();
  // NaN/Inf have no 8-bit value; a render holding them is broken, not comparable.
  const OIIO::ImageBufAlgo::PixelStats st = OIIO::ImageBufAlgo::computePixelStats(src);
  if (st.nancount.size() != std::size_t(spec.nchannels))
    throw UnreadableImageError(path, "cannot scan its pixels (" + src.geterror() + ")");
  for (int c = 0; c < spec.nchannels; ++c)
    if (st.nancount[c] + st.infcount[c] > 0)
      throw UnreadableImageError(
          path, "channel " + std::string(spec.channel_name(c)) + " holds " +
                    std::to_string(st.nancount[c]) + " NaN and " +
                    std::to_string(st.infcount[c]) + " infinite values");
  // The frame is the display window: a data window offset (PNG oFFs, a smaller EXR data
  // window) places the pixels in it, as idiff compares them; pixels outside the data window
  // are 0 (OpenImageIO's convention), pixels outside the display window are dropped.
  if (src.roi() != src.roi_full()) {
    src = OIIO::ImageBufAlgo::crop(src, src.roi_full());
    if (src.has_error())
      throw UnreadableImageError(path, "cannot place its data window in its display window (" +
                                           src.geterror() + ")");
  }
  // RGB by name where the file names them (EXR may store them in any order), else the first
  // three channels; one or two channels are grey (+ alpha, ignored).
  std::array<int, 3> order{0, 0, 0};
  const int r = spec.channelindex("R"), g = spec.channelindex("G"), b = spec.channelindex("B");
  if (r >= 0 && g >= 0 && b >= 0)
    order = {r, g, b};
  else if (spec.nchannels >= 3)
    order = {0, 1, 2};
  const OIIO::ImageBuf rgb = OIIO::ImageBufAlgo::channels(src, 3, order);
  if (rgb.has_error())
    throw UnreadableImageError(path, "cannot select its RGB channels (" + rgb.geterror() + ")");
  ImageU8 out{spec.full_width, spec.full_height, 3, {}};
  out.pixels.resize(std::size_t(out.width) * out.height * 3);
  // OpenImageIO's float -> UINT8 conversion: clamp(v * 255 + 0.5, 0, 255) truncated, that is
  // round(clamp(v, 0, 1) * 255) as image_io writes 8-bit files (k / 255 gives k back).
  if (!rgb.get_pixels(rgb.roi(), OIIO::TypeDesc::UINT8, out.pixels.data()))
    throw UnreadableImageError(path, "cannot convert its pixels to 8 bits (" + rgb.geterror() + ")");
  return out;
}

int pixel_threshold(const VerifyOptions& o, const ToleranceMap* map, std::size_t i) {
  if (o.exact) return 0;
  if (!o.auto_tolerance) return o.threshold;
  const int passes = (map && !map->passes.empty()) ? map->passes[i] : 0;
  return std::min(kMaxThreshold, auto_threshold(passes));
}

VerifyResult verify_images(const ImageU8& expected, const ImageU8& actual,
                           const VerifyOptions& options, const ToleranceMap* map,
                           ImageU8* diff_out) {
  check_image(expected, "expected");
  check_image(actual, "actual");
  validate_verify_options(options, map != nullptr);
  VerifyResult r;
  r.options = options;
  r.with_map = map != nullptr;
  r.width = expected.width;
  r.height = expected.height;
  r.actual_width = actual.width;
  r.actual_height = actual.height;
  if (diff_out) *diff_out = ImageU8{};
  if (expected.width != actual.width || expected.height != actual.height) {
    r.status = VerifyStatus::size_mismatch;
    return r;
  }
  if (map) check_map(*map, r.width, r.height);
  if (map) r.subpixel_bits = map->subpixel_bits;
  const int w = r.width, h = r.height;
  const Rgb bg = options.background;
  if (diff_out) {
    *diff_out = ImageU8{w, h, 3, {}};
    diff_out->pixels.resize(std::size_t(w) * h * 3);
  }
  auto paint = [&](std::size_t i, const Rgb& c) {
    if (diff_out) std::copy(c.begin(), c.end(), diff_out->pixels.begin() + 3 * i);
  };

  std::int64_t sum_abs = 0, sum_sq = 0, interior_abs = 0, interior_pixels = 0;
  bool all_within_warn_band = true;
  r.threshold_min = kMaxThreshold;
  r.threshold_max = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = std::size_t(y) * w + x;
      const Rgb e = pixel(expected, i), a = pixel(actual, i);
      const bool painted = e != bg || a != bg;
      const bool covered = map && map->covered[i];
      const bool ambiguous = map && !map->ambiguous.empty() && map->ambiguous[i];
      if (!covered && !painted) {
        paint(i, kDiffNotCounted);
        continue;
      }
      ++r.counted_pixels;
      const int thr = pixel_threshold(options, map, i);
      r.threshold_min = std::min(r.threshold_min, thr);
      r.threshold_max = std::max(r.threshold_max, thr);
      int d = 0;
      for (int c = 0; c < 3; ++c) {
        const int dc = std::abs(int(e[c]) - int(a[c]));
        sum_abs += dc;
        sum_sq += std::int64_t(dc) * dc;
        if (dc > r.max_diff) {
          r.max_diff = dc;
          r.max_diff_at = {x, y, c};
        }
        d = std::max(d, dc);
      }
      ++r.histogram[histogram_bin(d)];
      if (!ambiguous) {
        ++interior_pixels;
        for (int c = 0; c < 3; ++c) interior_abs += std::abs(int(e[c]) - int(a[c]));
      }
      const bool stray = map && !covered && !ambiguous;  // painted, yet outside the object
      if (d == 0 && !stray) ++r.identical_pixels;
      if (!stray && d <= thr) {
        paint(i, diff_colour_within(d, thr));
        continue;
      }
      if (!stray && ambiguous && matches_alternative(map->alternatives, a, i, thr)) {
        ++r.alternative_passes;
        paint(i, kDiffDeviation);
        continue;
      }
      if (!stray && options.position_deviation > 0 && (!map || ambiguous) &&
          found_near(e, actual, x, y, options.position_deviation, thr) &&
          found_near(a, expected, x, y, options.position_deviation, thr)) {
        ++r.deviation_passes;
        paint(i, kDiffDeviation);
        continue;
      }
      ++r.over_threshold;
      if (stray) ++r.outside_coverage;
      if (stray || d > kWarnThresholdFactor * thr) all_within_warn_band = false;
      paint(i, stray ? kDiffOutsideCoverage : diff_colour_over(d, thr));
      if (!r.first_failure) r.first_failure = PixelFailure{x, y, e, a, thr, stray};
    }
  if (r.counted_pixels == 0) r.threshold_min = r.threshold_max = pixel_threshold(options, map, 0);

  if (r.counted_pixels > 0) {
    const double n = 3.0 * double(r.counted_pixels);
    r.identical_fraction = double(r.identical_pixels) / double(r.counted_pixels);
    r.mean_abs_diff = double(sum_abs) / n;
    r.rmse = std::sqrt(double(sum_sq) / n);
  }
  if (r.rmse > 0) r.psnr_db = 20.0 * std::log10(kPeak / r.rmse);

  if (interior_pixels > 0) r.interior_mean_abs_diff = double(interior_abs) / (3.0 * double(interior_pixels));
  r.mean_over_limit = options.auto_tolerance && r.interior_mean_abs_diff > kAutoMeanLsb;
  if (r.mean_over_limit)
    r.status = VerifyStatus::fail;
  else if (r.over_threshold == 0)
    r.status = VerifyStatus::pass;
  else if (all_within_warn_band &&
           double(r.over_threshold) <= kWarnFraction * double(r.counted_pixels))
    r.status = VerifyStatus::warn;
  else
    r.status = VerifyStatus::fail;
  return r;
}

int verify_exit_code(VerifyStatus s) {
  switch (s) {
    case VerifyStatus::pass: return kExitOk;
    case VerifyStatus::warn: return kExitOk;  // printed as WARN, not a failure
    case VerifyStatus::fail: return kExitFailure;
    case VerifyStatus::size_mismatch: return kExitFailure;
  }
  return kExitFailure;
}

const char* verify_status_name(VerifyStatus s) {
  switch (s) {
    case VerifyStatus::pass: return "pass";
    case VerifyStatus::warn: return "warn";
    case VerifyStatus::fail: return "fail";
    case VerifyStatus::size_mismatch: return "size_mismatch";
  }
  return "fail";
}

namespace {

nlohmann::json threshold_json(const VerifyResult& r) {
  const VerifyOptions& o = r.options;
  if (o.exact) return {{"mode", "exact"}, {"value", 0}};
  if (!o.auto_tolerance) return {{"mode", "fixed"}, {"value", o.threshold}};
  return {{"mode", "auto"},          {"value", nullptr},
          {"base_lsb", kAutoBaseLsb}, {"per_sqrt_pass_lsb", kAutoSqrtPassLsb},
          {"min", r.threshold_min},   {"max", r.threshold_max}};
}

const char* deviation_where(const VerifyResult& r) {
  if (r.options.position_deviation == 0) return "off";
  return r.with_map ? "ambiguous" : "everywhere";
}

}  // namespace

nlohmann::json verify_result_json(const VerifyResult& r) {
  nlohmann::json j;
  j["status"] = verify_status_name(r.status);
  j["exit_code"] = verify_exit_code(r.status);
  j["width"] = r.width;
  j["height"] = r.height;
  if (r.status == VerifyStatus::size_mismatch) {
    j["actual_width"] = r.actual_width;
    j["actual_height"] = r.actual_height;
    return j;
  }
  j["coverage"] = r.with_map ? "map" : "non_background";
  j["background"] = r.options.background;
  j["counted_pixels"] = r.counted_pixels;
  j["identical_pixels"] = r.identical_pixels;
  j["identical_fraction"] = r.identical_fraction;
  j["max_diff"] = r.max_diff;
  j["max_diff_at"] = r.max_diff == 0 ? nlohmann::json(nullptr)
                                     : nlohmann::json{{"x", r.max_diff_at.x},
                                                      {"y", r.max_diff_at.y},
                                                      {"channel", r.max_diff_at.channel}};
  j["over_threshold"] = r.over_threshold;
  j["deviation_passes"] = r.deviation_passes;
  j["alternative_passes"] = r.alternative_passes;
  j["subpixel_bits"] = r.subpixel_bits;
  j["outside_coverage"] = r.outside_coverage;
  j["mean_abs_diff"] = r.mean_abs_diff;
  j["interior_mean_abs_diff"] = r.interior_mean_abs_diff;
  j["mean_over_limit"] = r.mean_over_limit;
  j["rmse"] = r.rmse;
  j["psnr_db"] = r.psnr_db ? nlohmann::json(*r.psnr_db) : nlohmann::json(nullptr);
  j["histogram"] = r.histogram;
  nlohmann::json bins = nlohmann::json::array();
  for (std::size_t k = 0; k < kHistogramLowerEdges.size(); ++k) bins.push_back(histogram_bin_name(k));
  j["histogram_bins"] = bins;
  j["threshold"] = threshold_json(r);
  j["position_deviation"] = {{"pixels", r.options.position_deviation},
                             {"where", deviation_where(r)}};
  if (r.first_failure) {
    const PixelFailure& f = *r.first_failure;
    j["first_failure"] = {{"x", f.x},
                          {"y", f.y},
                          {"expected", f.expected},
                          {"actual", f.actual},
                          {"threshold", f.threshold},
                          {"outside_coverage", f.outside_coverage}};
  } else {
    j["first_failure"] = nullptr;
  }
  return j;
}

std::string verify_summary(const VerifyResult& r) {
  char line[512];
  std::string s;
  std::string status = verify_status_name(r.status);
  std::transform(status.begin(), status.end(), status.begin(), ::toupper);
  if (r.status == VerifyStatus::size_mismatch) {
    std::snprintf(line, sizeof line, "%s: expected is %dx%d, actual is %dx%d\n", status.c_str(),
                  r.width, r.height, r.actual_width, r.actual_height);
    return line;
  }
  const VerifyOptions& o = r.options;
  std::string thr = o.exact ? "exact"
                    : o.auto_tolerance
                        ? "auto (" + std::to_string(kAutoBaseLsb) + " + ceil(" +
                              std::to_string(kAutoSqrtPassLsb).substr(0, 3) + " sqrt(passes)): " +
                              std::to_string(r.threshold_min) + ".." +
                              std::to_string(r.threshold_max) + ")"
                        : std::to_string(o.threshold);
  std::snprintf(line, sizeof line,
                "%s: %dx%d, %lld pixels counted (%s), threshold %s, position deviation %d (%s)\n",
                status.c_str(), r.width, r.height, static_cast<long long>(r.counted_pixels),
                r.with_map ? "coverage map" : "non-background", thr.c_str(),
                o.position_deviation, deviation_where(r));
  s += line;
  const char* channel = "RGB";
  std::string at = r.max_diff == 0 ? std::string()
                                   : " at (" + std::to_string(r.max_diff_at.x) + ", " +
                                         std::to_string(r.max_diff_at.y) + ") " +
                                         channel[r.max_diff_at.channel];
  char psnr[32] = "inf";
  if (r.psnr_db) std::snprintf(psnr, sizeof psnr, "%.2f", *r.psnr_db);
  std::snprintf(line, sizeof line,
                "  identical %.6f, max diff %d%s, mean abs diff %.4f, RMSE %.4f, PSNR %s dB\n",
                r.identical_fraction, r.max_diff, at.c_str(), r.mean_abs_diff, r.rmse, psnr);
  s += line;
  std::snprintf(line, sizeof line,
                "  over threshold %lld, passed by position deviation %lld, outside coverage %lld\n",
                static_cast<long long>(r.over_threshold), static_cast<long long>(r.deviation_passes),
                static_cast<long long>(r.outside_coverage));
  s += line;
  if (r.with_map && r.subpixel_bits < 8) {
    std::snprintf(line, sizeof line,
                  "  declared subpixel precision %d bits: passed by its rasterization %lld\n", r.subpixel_bits,
                  static_cast<long long>(r.alternative_passes));
    s += line;
  }
  if (r.mean_over_limit) {
    std::snprintf(line, sizeof line,
                  "  mean abs diff away from ambiguous edges %.4f is over the auto limit %.1f (a systematic error)\n",
                  r.interior_mean_abs_diff, kAutoMeanLsb);
    s += line;
  }
  if (r.first_failure) {
    const PixelFailure& f = *r.first_failure;
    std::snprintf(line, sizeof line, "  first failure (%d, %d): expected %s actual %s threshold %d%s\n",
                  f.x, f.y, rgb_text(f.expected).c_str(), rgb_text(f.actual).c_str(), f.threshold,
                  f.outside_coverage ? " (outside coverage)" : "");
    s += line;
  }
  s += "  histogram of max channel difference:";
  for (std::size_t k = 0; k < r.histogram.size(); ++k)
    s.append(" ").append(histogram_bin_name(k)).append(":").append(std::to_string(r.histogram[k]));
  s += "\n";
  return s;
}

}  // namespace lfm
