#include "ref/process.h"

#include "ref/capture.h"
#include "ref/image_io.h"
#include "ref/resample_io.h"
#include "ref/tiling.h"

#include <chrono>

namespace lfm {

namespace fs = std::filesystem;

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
bool is_case_file(const std::string& input) {
  return fs::is_regular_file(input) && fs::path(input).extension() == ".json";
}
}  // namespace

fs::path default_capture_dir(const fs::path& out) { return out / "capture"; }

ResampledLightField resample_input(const std::string& input, const fs::path& capture_dir,
                                   const ResampleOptions& options, std::optional<Case>* case_out,
                                   StageTimes* times) {
  fs::path dir = input;
  if (is_case_file(input)) {
    const Case c = read_case(input);
    const auto t0 = std::chrono::steady_clock::now();
    capture(c, capture_dir.string(), std::max(1, options.threads), options.progress);
    if (times) times->capture_s = since(t0);
    if (case_out) *case_out = c;
    dir = capture_dir;
  } else if (!fs::is_directory(input)) {
    throw std::runtime_error(input + ": neither a case file (.json) nor a capture folder");
  }
  ResampleTiming rt;
  ResampledLightField lf = resample_capture(dir, options, &rt);
  if (times) {
    times->load_s = rt.load_s;
    times->visibility_s = rt.visibility_s;
    times->resample_s = rt.resample_s;
  }
  return lf;
}

Bundle bundle_light_field(ResampledLightField& lf, const std::optional<Case>& c,
                          const ProcessOptions& options, StageTimes* times,
                          LightFieldFactors* factors_out, bool release_samples) {
  auto t0 = std::chrono::steady_clock::now();
  FactorLightFieldOptions fo;
  fo.factor = options.factor;
  fo.factor.compute_bound = false;
  if (fo.factor.method == factor::Method::nmf) {
    if (fo.factor.tol == 0) fo.factor.tol = kProcessNmfTol;
    if (fo.factor.max_iter == 0) fo.factor.max_iter = kProcessNmfMaxIter;
  }
  fo.threads = std::max(1, options.resample.threads);
  LightFieldFactors factors = FactorLightField(lf, fo);
  if (times) times->factor_s = since(t0);
  if (release_samples)
    for (TriangleTexture& t : lf.textures) std::vector<float>().swap(t.samples);
  t0 = std::chrono::steady_clock::now();
  const VertexFrames frames = GenVerInfo(lf.mesh);
  TilingOptions to;
  to.keep_float = options.float_atlases;
  Bundle b = TileToImage(lf, frames, factors, to);
  if (c) {
    b.name = c->name;
    for (int k = 0; k < 3; ++k) b.background[k] = linear_to_srgb8(c->background[k]);
    for (const CameraSpec& cs : c->render_cameras)
      b.cameras.push_back({cs.name, find_camera(*c, lf.mesh, cs.name)});
  } else {
    b.name = "capture";
  }
  if (times) times->tile_s = since(t0);
  if (factors_out) *factors_out = std::move(factors);
  return b;
}

}  // namespace lfm
