#include "ref/studies/eval_targets.h"

#include "ref/render/render.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace lfm {

ImageU8 to_u8(const Image& f) {
  ImageU8 out;
  out.width = f.width;
  out.height = f.height;
  out.channels = 3;
  out.pixels.resize(static_cast<std::size_t>(f.width) * f.height * 3);
  for (std::size_t i = 0; i < out.pixels.size(); ++i)
    out.pixels[i] = static_cast<std::uint8_t>(
        std::floor(std::clamp(static_cast<double>(f.pixels[i]), 0.0, 1.0) * 255.0 + 0.5));
  return out;
}

std::vector<EvalTarget> held_out_targets(const Case& c, const Scene& scene, const Mesh& mesh) {
  std::vector<EvalTarget> held;
  for (const CameraSpec& spec : c.render_cameras) {
    EvalTarget t;
    t.name = spec.name;
    t.view = find_camera(c, mesh, spec.name);
    const EncodedImage sup = render_view(scene, t.view);
    const EncodedImage pt = render_view(scene, t.view, PixelSampling::centre);
    t.truth = sup.to_u8();
    t.like = pt.to_u8();
    t.covered = sup.coverage;
    t.centre = pt.coverage;
    held.push_back(std::move(t));
  }
  return held;
}

std::vector<EvalTarget> captured_targets(const PipelineInput& in, const Scene& scene, int count) {
  std::vector<EvalTarget> captured;
  const int nviews = static_cast<int>(in.calibration.views.size());
  const int ncap = std::clamp(count, 0, nviews);
  for (int q = 0; q < ncap; ++q) {
    const int idx = static_cast<int>((2LL * q + 1) * nviews / (2LL * ncap));
    EvalTarget t;
    t.view = in.calibration.views[idx];
    t.name = std::filesystem::path(t.view.image).stem().string();
    const Image photo = read_image((in.capture_dir / t.view.image).string());
    t.truth = to_u8(photo);
    t.like = t.truth;
    t.covered = render_view(scene, t.view).coverage;
    t.centre = render_view(scene, t.view, PixelSampling::centre).coverage;
    captured.push_back(std::move(t));
  }
  return captured;
}

void make_masks(std::vector<EvalTarget>& targets, const Bundle& b, int threads) {
  for (EvalTarget& t : targets) {
    t.ours = plan_coverage(b, t.view, threads).triangle;
    t.masks_truth = region_masks(t.ours, t.covered, t.centre, t.view.width, t.view.height);
    t.masks_like = region_masks(t.ours, t.centre, t.centre, t.view.width, t.view.height);
  }
  std::vector<RegionMasks> m_truth, m_like;
  std::vector<const ImageU8*> luma_of;
  for (EvalTarget& t : targets) {
    m_truth.push_back(std::move(t.masks_truth));
    m_like.push_back(std::move(t.masks_like));
    luma_of.push_back(&t.like);
  }
  mark_highlights(m_like, luma_of);
  // The same highlight pixels for the truth as photographed.
  for (std::size_t k = 0; k < targets.size(); ++k) {
    for (std::size_t i = 0; i < m_like[k].bits.size(); ++i)
      if (m_like[k].bits[i] & 8) m_truth[k].bits[i] |= 8;
    targets[k].masks_truth = std::move(m_truth[k]);
    targets[k].masks_like = std::move(m_like[k]);
  }
}

}  // namespace lfm
