// lfm eval's scoring: the regions of a frame and PSNR per region (eval_score.h).
#include "ref/studies/eval_score.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lfm {

namespace {

constexpr std::uint8_t kBit[kRegionCount] = {1, 2, 4, 8};

}  // namespace

std::string_view to_string(Region r) {
  switch (r) {
    case Region::all: return "all";
    case Region::interior: return "interior";
    case Region::band: return "band";
    case Region::highlights: return "highlights";
  }
  return "all";
}

double psnr_from_sse(double sse, double samples) {
  if (samples <= 0 || sse <= 0) return kInfinitePsnr;
  return 10 * std::log10(255.0 * 255.0 / (sse / samples));
}

double FrameScore::psnr_db() const { return psnr_from_sse(sse, samples); }

RegionMasks region_masks(const std::vector<std::int32_t>& ours, const std::vector<std::uint8_t>& covered,
                         const std::vector<std::uint8_t>& centre, int W, int H) {
  RegionMasks m;
  m.width = W;
  m.height = H;
  const std::size_t n = static_cast<std::size_t>(W) * H;
  m.bits.assign(n, 0);
  // Both covered at the pixel centre; then the neighbourhood test on a summed-area table.
  std::vector<int> sat(static_cast<std::size_t>(W + 1) * (H + 1), 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const int both = ours[i] >= 0 && centre[i] > 0;
      sat[static_cast<std::size_t>(y + 1) * (W + 1) + x + 1] =
          both + sat[static_cast<std::size_t>(y) * (W + 1) + x + 1] +
          sat[static_cast<std::size_t>(y + 1) * (W + 1) + x] - sat[static_cast<std::size_t>(y) * (W + 1) + x];
    }
  const int r = kInteriorRadius, side = 2 * r + 1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      if (ours[i] < 0 && covered[i] == 0) continue;
      m.bits[i] |= kBit[0];
      bool interior = false;
      if (x - r >= 0 && y - r >= 0 && x + r < W && y + r < H) {
        const int x0 = x - r, y0 = y - r, x1 = x + r + 1, y1 = y + r + 1;
        const int s = sat[static_cast<std::size_t>(y1) * (W + 1) + x1] -
                      sat[static_cast<std::size_t>(y0) * (W + 1) + x1] -
                      sat[static_cast<std::size_t>(y1) * (W + 1) + x0] +
                      sat[static_cast<std::size_t>(y0) * (W + 1) + x0];
        interior = s == side * side;
      }
      m.bits[i] |= interior ? kBit[1] : kBit[2];
    }
  return m;
}

void mark_highlights(std::vector<RegionMasks>& masks, const std::vector<const ImageU8*>& truths) {
  struct Candidate {
    double luma;
    std::size_t camera, pixel;
  };
  std::vector<Candidate> c;
  for (std::size_t k = 0; k < masks.size(); ++k) {
    const RegionMasks& m = masks[k];
    for (std::size_t i = 0; i < m.bits.size(); ++i)
      if (m.bits[i] & kBit[1]) {
        const std::uint8_t* p = &truths[k]->pixels[i * 3];
        // Rec. 709 luma weights (ITU-R BT.709-6, item 3.2) on the encoded 8-bit values.
        c.push_back({0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2], k, i});
      }
  }
  const std::size_t take =
      static_cast<std::size_t>(std::ceil(kHighlightFraction * static_cast<double>(c.size())));
  std::partial_sort(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(std::min(take, c.size())), c.end(),
                    [](const Candidate& a, const Candidate& b) {
                      if (a.luma != b.luma) return a.luma > b.luma;
                      if (a.camera != b.camera) return a.camera < b.camera;
                      return a.pixel < b.pixel;
                    });
  for (std::size_t q = 0; q < std::min(take, c.size()); ++q) masks[c[q].camera].bits[c[q].pixel] |= kBit[3];
}

std::array<FrameScore, kRegionCount> score_regions(const ImageU8& truth, const ImageU8& ours,
                                                   const RegionMasks& m) {
  std::array<FrameScore, kRegionCount> s{};
  for (std::size_t i = 0; i < m.bits.size(); ++i) {
    const std::uint8_t b = m.bits[i];
    if (!b) continue;
    double sse = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(truth.pixels[i * 3 + c]) - ours.pixels[i * 3 + c];
      sse += d * d;
    }
    for (int r = 0; r < kRegionCount; ++r)
      if (b & kBit[r]) {
        s[r].sse += sse;
        s[r].samples += 3;
      }
  }
  return s;
}

RegionPsnr region_psnr(const std::array<FrameScore, kRegionCount>& pooled) {
  RegionPsnr p;
  for (int r = 0; r < kRegionCount; ++r) {
    p.db[r] = pooled[r].psnr_db();
    p.pixels[r] = static_cast<long long>(pooled[r].samples / 3);
  }
  return p;
}

}  // namespace lfm
