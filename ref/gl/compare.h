// Comparing two rendered images (raster/ against GL, or GL against GL) over the pixels that
// either covers, for glcheck and the cross-check tests. Kept apart from rendering (dEQP's
// comparators are too); deliberately simple: `lfm verify` has its own comparator in ref/.
//
// A pixel counts when its fragment count (`writes`) is non-zero in either image: background
// never counts, so a mostly empty frame cannot look good by being empty.
#pragma once

#include "raster/framebuffer.h"
#include "ref/gl/gl_render.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm::gl {

// A read-only view of an RGBA8 image (row 0 = bottom) with its per-pixel fragment counts.
struct ImageView {
  int width = 0, height = 0;
  const std::uint8_t* color = nullptr;   // width * height * 4
  const std::uint8_t* writes = nullptr;  // width * height
};
ImageView view(const raster::Framebuffer& fb);
ImageView view(const GlImage& image);

// Histogram buckets of the per-pixel maximum channel difference, as glcheck reports them.
inline constexpr std::array<const char*, 8> kDiffBucketNames = {"0",   "1",    "2",    "3",
                                                                "4",   "5-8",  "9-16", ">16"};
int diff_bucket(int max_channel_diff);

struct PixelDiff {
  int x = 0, y = 0;
  std::array<std::uint8_t, 4> a{}, b{};
  int writes_a = 0, writes_b = 0;
};

struct ImageComparison {
  std::int64_t pixels = 0;             // covered by either image
  std::int64_t identical = 0;          // of those, equal in all four channels
  std::int64_t coverage_mismatch = 0;  // writes == 0 in one image, > 0 in the other
  std::int64_t writes_mismatch = 0;    // writes differ (coverage mismatches included)
  int max_diff = 0;                    // largest absolute channel difference
  // count of covered pixels by their maximum channel difference, 0..255
  std::array<std::int64_t, 256> max_diff_counts{};
  bool has_first_diff = false;
  PixelDiff first_diff;  // lowest row, then lowest column, of the non-identical pixels

  std::int64_t differing() const { return pixels - identical; }
};

// Throws std::invalid_argument if the sizes differ.
ImageComparison compare_images(const ImageView& a, const ImageView& b);

// Totals over many scenes.
struct SuiteComparison {
  std::int64_t scenes = 0, pixels = 0, identical = 0, coverage_mismatch = 0,
               writes_mismatch = 0;
  int max_diff = 0;
  std::array<std::int64_t, 256> max_diff_counts{};

  void add(const ImageComparison& c);
  double identical_fraction() const;  // 1 when no pixel is covered
  // Smallest d such that at least fraction q of covered pixels have max difference <= d.
  int percentile(double q) const;
  std::array<std::int64_t, kDiffBucketNames.size()> histogram() const;
};

// Diff mask for a human (RGB8, row 0 = bottom): black background, dark grey identical,
// red rising with the difference, cyan a coverage mismatch, yellow other writes mismatches.
std::vector<std::uint8_t> diff_mask(const ImageView& a, const ImageView& b);

// Writes an RGB PNG of the colour channels (alpha dropped: it would hide pixels in viewers),
// flipped to top-down; through a temporary name and a rename. Throws std::runtime_error.
void write_png_rgb(const std::string& path, int width, int height,
                   const std::uint8_t* data, int channels);

}  // namespace lfm::gl
