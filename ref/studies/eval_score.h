// lfm eval's scoring (eval.h describes it): the regions of a frame, squared differences per
// region and PSNR. Shared by `lfm eval`, `lfm sweep` (eval_targets.h) and the model library.
#pragma once

#include "ref/base/image_io.h"

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace lfm {

// The interior's neighbourhood: (2 r + 1)^2 pixels, all covered in both images (the issue's
// 5 x 5): at least two pixels from any silhouette, so no pixel of it mixes in the background
// through a photograph's antialiasing or a bilinear read across the texture edge.
inline constexpr int kInteriorRadius = 2;
// Highlights: this fraction of the interior's pixels, the brightest.
inline constexpr double kHighlightFraction = 0.02;

enum class Region { all = 0, interior = 1, band = 2, highlights = 3 };
inline constexpr int kRegionCount = 4;
std::string_view to_string(Region r);  // "all", "interior", "band", "highlights"

// Squared 8-bit differences over `samples` values.
struct FrameScore {
  double sse = 0, samples = 0;
  double psnr_db() const;
  void add(const FrameScore& o) { sse += o.sse; samples += o.samples; }
};

// PSNR of each region, and its pixels (pooled over cameras).
struct RegionPsnr {
  std::array<double, kRegionCount> db{};
  std::array<long long, kRegionCount> pixels{};
  double operator[](Region r) const { return db[static_cast<int>(r)]; }
};

// A pooled PSNR of identical images is infinite; reported as this (JSON has no infinity).
inline constexpr double kInfinitePsnr = 999;
// PSNR from a sum of squared 8-bit differences over `samples` values (infinite -> 999).
double psnr_from_sse(double sse, double samples);

// Which pixels of a camera belong to which region (row-major, row 0 = top): bit r set for
// region r (all = 1, interior = 2, band = 4, highlights = 8).
struct RegionMasks {
  int width = 0, height = 0;
  std::vector<std::uint8_t> bits;
};
// all/interior/band from our coverage (triangle id per pixel, -1 background) and the truth's
// per-pixel hit counts `covered` (any sample) and `centre` (the pixel-centre sample);
// highlights are set afterwards over all cameras (mark_highlights).
RegionMasks region_masks(const std::vector<std::int32_t>& ours, const std::vector<std::uint8_t>& covered,
                         const std::vector<std::uint8_t>& centre, int width, int height);
// Marks the brightest kHighlightFraction of the interior pixels of all cameras, by the luma of
// `truths` (the same order as `masks`).
void mark_highlights(std::vector<RegionMasks>& masks, const std::vector<const ImageU8*>& truths);
// Squared differences per region.
std::array<FrameScore, kRegionCount> score_regions(const ImageU8& truth, const ImageU8& ours,
                                                   const RegionMasks& masks);
RegionPsnr region_psnr(const std::array<FrameScore, kRegionCount>& pooled);

}  // namespace lfm
