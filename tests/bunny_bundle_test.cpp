// The bunny case end to end, as issue 6 asks: its bundle rendered by our rasterizer and by
// real OpenGL (OSMesa llvmpipe and softpipe) from the same draw lists, and `lfm verify
// --tolerance auto` against deliberately broken renderers. One test case: processing the
// bunny takes half a minute, and every check below shares that bundle.
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/base/framebuffer_image.h"
#include "ref/compare/plan_tolerance.h"
#include "ref/compare/verify.h"
#include "verify_auto.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/bc1_faults.h"
#include "ref/render/render.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_render.h"
#endif

#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;

using lfm::test::verify_auto;

}  // namespace

TEST_CASE("bunny bundle: Mesa drivers match their profiles, verify --tolerance auto passes them "
          "under exact and catches every seeded fault") {
  const fs::path tmp = fs::temp_directory_path() / ("lfm-bunny-bundle-test-" + std::to_string(::getpid()));
  lfm::ProcessOptions po;
  po.resample.threads = 2;
  po.factor.method = lfm::factor::Method::svd;
  po.factor.rank = 3;
  po.float_atlases = false;
  lfm::StageTimes times;
  const lfm::PipelineInput in = lfm::read_input(std::string(LFM_SOURCE_DIR) + "/cases/bunny.json",
                                                tmp / "capture", 2, false, &times);
  lfm::ResampledLightField lf = lfm::resample_input(in, po.resample, &times);
  const lfm::Bundle b = lfm::bundle_light_field(lf, in, po, &times, nullptr, true);
  fs::remove_all(tmp);
  REQUIRE(b.cameras.size() >= 3);
  bool has_subtract = false;
  for (const auto& p : b.passes) has_subtract |= p.blend == lfm::raster::Blend::reverse_subtract;
  REQUIRE(has_subtract);  // svd terms are signed: the add-for-subtract fault applies

  const lfm::CameraView& front = lfm::bundle_camera(b, "front");
  const lfm::ImageU8 expected = lfm::render_frame(b, front, lfm::raster::profile_exact());
  const lfm::ToleranceMap map = lfm::plan_tolerance_map(b, front);

  // Seeded faults: each must be detected (warn or fail), and the table is printed.
  std::printf("fault                  status  max_diff  over_threshold\n");
  for (lfm::RenderFault f : lfm::all_faults()) {
    if (lfm::is_bc1_fault(f)) continue;  // the bunny's atlases are PNG: BC1 faults do not apply
    const lfm::ImageU8 broken = lfm::render_frame(b, front, lfm::raster::profile_exact(), f);
    const lfm::VerifyResult r = verify_auto(expected, broken, map);
    std::printf("%-22s %-7s %8d %15lld\n", std::string(lfm::to_string(f)).c_str(),
                r.status == lfm::VerifyStatus::pass ? "MISSED" : "caught", r.max_diff,
                static_cast<long long>(r.over_threshold));
    CHECK_MESSAGE(r.status != lfm::VerifyStatus::pass, "fault not detected: ", lfm::to_string(f));
  }
  // The fault-free renderer itself passes (the check can pass at all).
  CHECK(verify_auto(expected, lfm::render_frame(b, front, lfm::raster::profile_exact()), map).status ==
        lfm::VerifyStatus::pass);

#ifdef LFM_WITH_GL
  for (const char* driver : {"llvmpipe", "softpipe"}) {
    lfm::gl::GlSession session(lfm::gl::driver_by_name(driver));
    const lfm::raster::Profile& profile = lfm::raster::profile_by_name(driver);
    for (const lfm::NamedCamera& cam : b.cameras) {
      CAPTURE(driver);
      CAPTURE(cam.name);
      const lfm::raster::DrawList list = lfm::build_draw_list(b, cam.view);
      const lfm::gl::GlImage gl = session.render(list);
      const lfm::raster::Framebuffer ours = lfm::raster::execute(list, profile);
      // Under the matching profile: identical colour and identical fragment counts.
      std::size_t differing = 0;
      for (std::size_t i = 0; i < ours.color.size(); i += 4)
        differing += ours.color[i] != gl.color[i] || ours.color[i + 1] != gl.color[i + 1] ||
                     ours.color[i + 2] != gl.color[i + 2];
      CHECK(differing == 0);
      CHECK(ours.writes == gl.writes);
      // Under exact: lfm verify --tolerance auto passes (no false alarm).
      const lfm::ImageU8 exact = lfm::render_frame(b, cam.view, lfm::raster::profile_exact());
      const lfm::VerifyResult r =
          verify_auto(exact, lfm::bottom_up_rgba_to_image(gl.width, gl.height, gl.color.data(), true), lfm::plan_tolerance_map(b, cam.view));
      std::printf("%-9s %-11s exact vs GL: %s, max diff %d, identical %.4f, PSNR %.2f dB\n", driver,
                  cam.name.c_str(), r.status == lfm::VerifyStatus::pass ? "pass" : "FAIL", r.max_diff,
                  r.identical_fraction, r.psnr_db.value_or(999));
      CHECK(r.status == lfm::VerifyStatus::pass);
    }
  }
#endif
}
