#include "ref/gl/compare.h"

#include "raster/atomic_file.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace lfm::gl {

ImageView view(const raster::Framebuffer& fb) {
  return {fb.width, fb.height, fb.color.data(), fb.writes.data()};
}

ImageView view(const GlImage& image) {
  return {image.width, image.height, image.color.data(), image.writes.data()};
}

int diff_bucket(int d) {
  if (d <= 4) return d;
  if (d <= 8) return 5;
  if (d <= 16) return 6;
  return 7;
}

namespace {

void check_sizes(const ImageView& a, const ImageView& b) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("cannot compare a " + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + " image with a " +
                                std::to_string(b.width) + "x" + std::to_string(b.height) + " one");
}

int max_channel_diff(const std::uint8_t* p, const std::uint8_t* q) {
  int d = 0;
  for (int c = 0; c < 4; ++c) d = std::max(d, std::abs(int{p[c]} - int{q[c]}));
  return d;
}

}  // namespace

ImageComparison compare_images(const ImageView& a, const ImageView& b) {
  check_sizes(a, b);
  ImageComparison r;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * a.width + x;
      const int wa = a.writes[i], wb = b.writes[i];
      if (wa == 0 && wb == 0) continue;
      ++r.pixels;
      if ((wa == 0) != (wb == 0)) ++r.coverage_mismatch;
      if (wa != wb) ++r.writes_mismatch;
      const std::uint8_t* p = a.color + i * 4;
      const std::uint8_t* q = b.color + i * 4;
      const int d = max_channel_diff(p, q);
      ++r.max_diff_counts[d];
      r.max_diff = std::max(r.max_diff, d);
      if (d == 0) {
        ++r.identical;
      } else if (!r.has_first_diff) {
        r.has_first_diff = true;
        r.first_diff.x = x;
        r.first_diff.y = y;
        std::copy(p, p + 4, r.first_diff.a.begin());
        std::copy(q, q + 4, r.first_diff.b.begin());
        r.first_diff.writes_a = wa;
        r.first_diff.writes_b = wb;
      }
    }
  return r;
}

void SuiteComparison::add(const ImageComparison& c) {
  ++scenes;
  pixels += c.pixels;
  identical += c.identical;
  coverage_mismatch += c.coverage_mismatch;
  writes_mismatch += c.writes_mismatch;
  max_diff = std::max(max_diff, c.max_diff);
  for (std::size_t d = 0; d < max_diff_counts.size(); ++d) max_diff_counts[d] += c.max_diff_counts[d];
}

double SuiteComparison::identical_fraction() const {
  return pixels == 0 ? 1.0 : static_cast<double>(identical) / static_cast<double>(pixels);
}

int SuiteComparison::percentile(double q) const {
  if (pixels == 0) return 0;
  // The count that must be reached is ceil(q * pixels); the slack absorbs the binary
  // representation error of q (0.999 * 1000 must give 999, not 1000).
  constexpr double kRepresentationSlack = 1e-6;
  const auto need = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(q * static_cast<double>(pixels) - kRepresentationSlack)));
  std::int64_t seen = 0;
  for (std::size_t d = 0; d < max_diff_counts.size(); ++d) {
    seen += max_diff_counts[d];
    if (seen >= need) return static_cast<int>(d);
  }
  return max_diff;
}

std::array<std::int64_t, kDiffBucketNames.size()> SuiteComparison::histogram() const {
  std::array<std::int64_t, kDiffBucketNames.size()> h{};
  for (std::size_t d = 0; d < max_diff_counts.size(); ++d)
    h[diff_bucket(static_cast<int>(d))] += max_diff_counts[d];
  return h;
}

std::vector<std::uint8_t> diff_mask(const ImageView& a, const ImageView& b) {
  check_sizes(a, b);
  constexpr std::uint8_t kIdenticalGrey = 64;
  // Red starts visible at a difference of 1 and saturates at 6.
  constexpr int kRedBase = 80, kRedStep = 35;
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  std::vector<std::uint8_t> mask(n * 3, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int wa = a.writes[i], wb = b.writes[i];
    std::uint8_t* m = &mask[i * 3];
    if (wa == 0 && wb == 0) continue;
    if ((wa == 0) != (wb == 0)) {
      m[0] = 0, m[1] = 255, m[2] = 255;
    } else if (wa != wb) {
      m[0] = 255, m[1] = 255, m[2] = 0;
    } else if (const int d = max_channel_diff(a.color + i * 4, b.color + i * 4); d > 0) {
      m[0] = static_cast<std::uint8_t>(std::min(255, kRedBase + kRedStep * d));
    } else {
      m[0] = m[1] = m[2] = kIdenticalGrey;
    }
  }
  return mask;
}

void write_png_rgb(const std::string& path, int width, int height, const std::uint8_t* data,
                   int channels) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::uint8_t* src = data + (static_cast<std::size_t>(height - 1 - y) * width + x) * channels;
      std::uint8_t* dst = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
      dst[0] = src[0], dst[1] = src[1], dst[2] = src[2];
    }
  // The writer is chosen from the target's name: the temporary's name has another extension.
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw std::runtime_error("cannot write " + path + ": " + OIIO::geterror());
  Temporary tmp(path);
  const OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  if (!out->open(tmp.path().string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, rgb.data()) ||
      !out->close())
    throw std::runtime_error("cannot write " + path + ": " + out->geterror());
  tmp.commit();
}

}  // namespace lfm::gl
