#include "ref/compare/plan_tolerance.h"

#include "ref/render/render.h"

#include <algorithm>

namespace lfm {

namespace {

bool has_texels(const Bundle& b) {
  for (const BundleTerm& t : b.terms)
    for (const auto* parts : {&t.surface, &t.view})
      for (const Atlas& a : *parts)
        if (a.present() && a.rgb.empty()) return false;
  return true;
}

}  // namespace

void check_subpixel_bits(int bits, const std::string& what) {
  if (bits < kMinSubpixelBits)
    throw std::invalid_argument(what + ": subpixel bits must be at least " + std::to_string(kMinSubpixelBits) +
                                " (OpenGL ES 3.0 and Vulkan require SUBPIXEL_BITS >= 4), got " +
                                std::to_string(bits));
}

ToleranceMap plan_tolerance_map(const Bundle& b, const CameraView& cam, int threads,
                                int subpixel_bits) {
  check_subpixel_bits(subpixel_bits, "plan_tolerance_map");
  subpixel_bits = std::min(subpixel_bits, kDefaultSubpixelBits);
  const std::vector<raster::Profile> coarser = coarser_rasterizations(subpixel_bits);
  if (!coarser.empty() && !has_texels(b))
    throw std::invalid_argument("a tolerance map for " + std::to_string(subpixel_bits) +
                                " subpixel bits renders the frame at that precision: it needs the bundle's atlases");
  const PlanCoverage pc = plan_coverage(b, cam, threads, subpixel_bits);
  ToleranceMap m;
  m.width = pc.width;
  m.height = pc.height;
  m.covered.resize(pc.triangle.size());
  for (std::size_t i = 0; i < pc.triangle.size(); ++i) m.covered[i] = pc.triangle[i] >= 0;
  // An ambiguous pixel may be drawn, in another correct rasterizer, by the triangle next to
  // it: it gets the largest pass count of its 3x3 neighbourhood.
  m.passes = pc.passes;
  for (int y = 0; y < pc.height; ++y)
    for (int x = 0; x < pc.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * pc.width + x;
      if (!pc.ambiguous[i]) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= pc.width || yy >= pc.height) continue;
          m.passes[i] = std::max(m.passes[i], pc.passes[static_cast<std::size_t>(yy) * pc.width + xx]);
        }
    }
  m.ambiguous = pc.ambiguous;
  m.background = b.background;
  m.subpixel_bits = subpixel_bits;
  for (const raster::Profile& p : coarser) m.alternatives.push_back(render_frame(b, cam, p, RenderFault::none, threads));
  return m;
}

}  // namespace lfm
