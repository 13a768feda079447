#include "ref/golden/demo.h"

#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"
#include "ref/studies/eval.h"

#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

void demo_in(const DemoOptions& o, const DemoSteps& steps) {
  ProcessOptions po;
  po.resample.threads = o.threads;
  po.resample.progress = o.progress;
  po.factor.method = factor::parse_method(o.method);
  po.factor.rank = o.rank;
  StageTimes times;
  const PipelineInput in =
      read_input(o.case_file, o.out / "capture", po.resample.threads, po.resample.progress, &times);
  ResampledLightField lf = resample_input(in, po.resample, &times);
  if (steps.captured)
    steps.captured({static_cast<std::size_t>(lf.views), lf.mesh.triangles.size(), o.out / "capture",
                    times.capture_s, times.visibility_s + times.resample_s});
  const Bundle b = bundle_light_field(lf, in, po, &times, nullptr, true);
  write_bundle(b, o.out / "bundle", true);
  if (steps.bundled) steps.bundled({o.out / "bundle", times.factor_s + times.tile_s, b.factor_rel_error});
  const Scene scene = make_scene(*in.scene_case);
  for (const NamedCamera& cam : b.cameras) {
    const ImageU8 ours = render_frame(b, cam.view, raster::profile_exact());
    const EncodedImage truth_render = render_view(scene, cam.view);
    const ImageU8 truth = truth_render.to_u8();
    const fs::path p = o.out / (cam.name + ".png"), t = o.out / (cam.name + ".truth.png");
    write_image(p.string(), ours);
    write_image(t.string(), truth);
    // PSNR over the pixels the object covers in either image (eval.h's region "all").
    const RegionMasks masks = region_masks(plan_coverage(b, cam.view).triangle, truth_render.coverage,
                                           truth_render.coverage, cam.view.width, cam.view.height);
    const FrameScore s = score_regions(truth, ours, masks)[static_cast<int>(Region::all)];
    if (steps.rendered) steps.rendered({cam.name, p, t, s.psnr_db()});
  }
}

}  // namespace

void run_demo(const DemoOptions& o, const DemoSteps& steps) {
  if (!fs::is_regular_file(o.case_file))
    throw std::runtime_error(o.case_file + ": no such case file (run lfm demo from the lfm source "
                             "folder, or name a case with --case CASE.json)");
  read_case(o.case_file);  // a bad case is refused before anything is written
  if (steps.started) steps.started();
  CreatedFolder created(o.out);  // removed again, with what it holds, if the demo fails
  fs::create_directories(o.out);
  demo_in(o, steps);
  created.keep();
}

}  // namespace lfm
