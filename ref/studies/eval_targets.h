// The cameras `lfm eval` and `lfm sweep` score a bundle at, and how one frame is scored there
// (eval.h describes the cameras, the two truths and the regions). Made once per case: the
// truths do not depend on the bundle, and the masks depend only on the mesh (our coverage is
// the same for every bundle tiled from one mesh), so every setting of a sweep is scored on the
// same pixels.
#pragma once

#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/pipeline/pipeline.h"
#include "ref/scanner/capture.h"
#include "ref/studies/eval_score.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

// One camera of the evaluation: what is compared with and which pixels count.
struct EvalTarget {
  std::string name;
  CameraView view;
  ImageU8 truth, like;  // as photographed / like-for-like (held-out); the photograph (captured)
  std::vector<std::uint8_t> covered, centre;  // truth's hit counts: any sample / pixel centre
  std::vector<std::int32_t> ours;             // our visible triangle per pixel (plan_coverage)
  RegionMasks masks_truth, masks_like;
};

using PooledScores = std::array<FrameScore, kRegionCount>;
inline void pool(PooledScores& into, const PooledScores& s) {
  for (int r = 0; r < kRegionCount; ++r) into[r].add(s[r]);
}

// A float render rounded to 8 bits (every render is scored as the image it shows).
ImageU8 to_u8(const Image& f);

// The case's render cameras with both truths (render_view supersampled and
// PixelSampling::centre). `mesh` is the pipeline's (PipelineInput::mesh).
std::vector<EvalTarget> held_out_targets(const Case& c, const Scene& scene, const Mesh& mesh);
// `count` rig cameras evenly spaced over the calibration (eval.h), with their photographs as
// the capture wrote them (read from in.capture_dir).
std::vector<EvalTarget> captured_targets(const PipelineInput& in, const Scene& scene, int count);
// Our coverage of each target (any bundle of the mesh), the region masks and the highlights
// over all targets of the list.
void make_masks(std::vector<EvalTarget>& targets, const Bundle& b, int threads);

}  // namespace lfm
