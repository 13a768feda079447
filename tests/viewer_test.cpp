// The WebGL2 viewer (`lfm view`, ref/tools/viewer.h) as an implementation under test: the page
// renders each case's bundle in headless Chromium (ANGLE on SwiftShader here) at every camera
// of golden/, hands its framebuffer back through the DOM, and `lfm verify --tolerance auto`
// compares it with our exact profile. It must pass everywhere, and its deliberately broken
// variants (?fault=) must fail.
#include "chromium.h"
#include "verify_auto.h"
#include "raster/profile.h"
#include "ref/base/framebuffer_image.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/compare/plan_tolerance.h"
#include "ref/compare/verify.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/tools/golden.h"
#include "ref/tools/viewer.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// VkPhysicalDeviceLimits::subPixelPrecisionBits of SwiftShader, Chromium's WebGL here.
constexpr int kSwiftShaderSubpixelBits = 4;
constexpr int kSwiftShaderDeviation = 2;

std::string url_encode(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

std::vector<std::uint8_t> base64_decode(const std::string& in) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  int bits = 0, acc = 0;
  for (char c : in) {
    const int v = val(c);
    if (v < 0) continue;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 255));
    }
  }
  return out;
}

// The manifest's camera fields (README "Bundle format") of a camera.
std::string camera_json(const lfm::CameraView& c) {
  nlohmann::json j = {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy},
                      {"cx", c.cx},       {"cy", c.cy},         {"skew", c.skew}};
  std::vector<double> r, t;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(c.R(i, k));
  for (int i = 0; i < 3; ++i) t.push_back(c.t[i]);
  j["rotation"] = r;
  j["translation"] = t;
  return j.dump();
}

struct PageResult {
  std::string status, renderer;
  lfm::ImageU8 image;
};

PageResult render_page(const fs::path& page, const lfm::CameraView& cam, const std::string& fault = "",
                       const std::string& keys = "") {
  std::string url = "file://" + fs::absolute(page).string() + "?readback=1&view=" + url_encode(camera_json(cam));
  if (!fault.empty()) url += "&fault=" + fault;
  if (!keys.empty()) url += "&keys=" + url_encode(keys);
  const std::string dom = lfm::test::run_chromium("--virtual-time-budget=60000 --dump-dom", url);
  PageResult r;
  r.status = lfm::test::element_text(dom, "status");
  r.renderer = lfm::test::element_text(dom, "renderer");
  const std::vector<std::uint8_t> rgba = base64_decode(lfm::test::element_text(dom, "pixels"));
  if (rgba.size() == static_cast<std::size_t>(cam.width) * cam.height * 4)
    r.image = lfm::bottom_up_rgba_to_image(cam.width, cam.height, rgba.data(), true);
  return r;
}

// A 4-bit rasterizer's edges move further than an 8-bit one's: at an edge pixel one covers
// and the other does not, the nearest pixel of similar colour can be two pixels away
// (measured: single-triangle view_0000, the hypotenuse pixel (13, 21)).
lfm::VerifyResult verify_auto(const lfm::ImageU8& expected, const lfm::ImageU8& actual,
                              const lfm::ToleranceMap& map) {
  return lfm::test::verify_auto(expected, actual, map, kSwiftShaderDeviation);
}

struct Counts {
  int checked = 0, faults_caught = 0;
};

// Processes case `name` as golden/ does (svd K = 3), writes its viewer, and checks the page at
// every golden camera; the controls and the broken variants at the first camera.
// `edge_pixels_allowed`: pixels over threshold tolerated per camera (0 for the small cases;
// see the bunny test case for why the bunny needs a few).
void check_case(const std::string& name, const fs::path& tmp, Counts& counts, int edge_pixels_allowed = 0) {
  CAPTURE(name);
  lfm::ProcessOptions po;
  po.resample.threads = 2;
  po.factor.method = lfm::factor::Method::svd;
  po.factor.rank = 3;
  po.float_atlases = false;
  const lfm::PipelineInput in = lfm::read_input(std::string(LFM_SOURCE_DIR) + "/cases/" + name + ".json",
                                                tmp / name / "capture", 2, false);
  lfm::ResampledLightField lf = lfm::resample_input(in, po.resample);
  const lfm::Bundle b = lfm::bundle_light_field(lf, in, po, nullptr, nullptr, true);
  lfm::write_bundle(b, tmp / name / "bundle", false);
  const lfm::ViewerStats vs = lfm::write_viewer(tmp / name / "bundle", tmp / name / "view");
  CHECK(vs.atlases > 0);
  const fs::path page = tmp / name / "view" / "index.html";
  bool first = true;
  for (const auto& [gc, view] : lfm::golden_cameras(*in.scene_case, in.mesh)) {
    CAPTURE(gc.name);
    const lfm::ImageU8 expected = lfm::render_frame(b, view, lfm::raster::profile_exact());
    // SwiftShader (Vulkan) snaps vertices to 4 subpixel bits, not 8 (render.h).
    const lfm::ToleranceMap map = lfm::plan_tolerance_map(b, view, 2, kSwiftShaderSubpixelBits);
    const PageResult page_result = render_page(page, view);
    REQUIRE(page_result.status == "done");
    REQUIRE(page_result.image.width == view.width);
    if (first) MESSAGE("WebGL renderer: " << page_result.renderer);
    const lfm::VerifyResult r = verify_auto(expected, page_result.image, map);
    std::printf("viewer %-15s %-9s %s: max diff %d, mean %.3f, identical %.3f, over %lld\n", name.c_str(),
                gc.name.c_str(), r.status == lfm::VerifyStatus::pass ? "pass" : "FAIL", r.max_diff,
                r.mean_abs_diff, r.identical_fraction, static_cast<long long>(r.over_threshold));
    if (r.first_failure)
      std::printf("  first failure at (%d, %d): expected %d,%d,%d actual %d,%d,%d threshold %d%s; interior mean %.3f\n",
                  r.first_failure->x, r.first_failure->y, r.first_failure->expected[0],
                  r.first_failure->expected[1], r.first_failure->expected[2], r.first_failure->actual[0],
                  r.first_failure->actual[1], r.first_failure->actual[2], r.first_failure->threshold,
                  r.first_failure->outside_coverage ? " (outside coverage)" : "", r.interior_mean_abs_diff);
    if (r.status != lfm::VerifyStatus::pass && std::getenv("LFM_VIEWER_TEST_DUMP")) {
      const std::string stem = std::string(std::getenv("LFM_VIEWER_TEST_DUMP")) + "/" + name + "_" + gc.name;
      lfm::write_image(stem + "_expected.png", expected);
      lfm::write_image(stem + "_webgl.png", page_result.image);
    }
    if (edge_pixels_allowed == 0) {
      CHECK(r.status == lfm::VerifyStatus::pass);
    } else {
      CHECK_FALSE(r.mean_over_limit);
      CHECK(r.over_threshold <= edge_pixels_allowed);  // outside-coverage pixels included
    }
    ++counts.checked;
    if (first && edge_pixels_allowed == 0) {
      // The controls (on the small cases: 144 redraws of the bunny take minutes on a loaded
      // machine): a quarter turn changes the view; a full turn (72 steps of 5 degrees) and
      // zooming in and out again bring it back.
      const PageResult quarter = render_page(page, view, "", std::string(18, 'd'));
      REQUIRE(quarter.status == "done");
      CHECK(verify_auto(expected, quarter.image, map).status == lfm::VerifyStatus::fail);
      const PageResult full = render_page(page, view, "", std::string(72, 'd') + std::string(72, 'w') + "===---");
      REQUIRE(full.status == "done");
      const lfm::VerifyResult back = verify_auto(page_result.image, full.image, map);
      std::printf("viewer %-15s %-9s after a full turn and zoom, against its first frame: %s, max diff %d\n", name.c_str(), gc.name.c_str(),
                  back.status == lfm::VerifyStatus::pass ? "pass" : "FAIL", back.max_diff);
      CHECK(back.status == lfm::VerifyStatus::pass);
    }
    if (first) {  // the broken variants, at the case's first camera
      for (const char* fault : {"rgb-scale-on-unit-0", "drop-subtract", "mirror-view-map"}) {
        CAPTURE(fault);
        const PageResult broken = render_page(page, view, fault);
        REQUIRE(broken.status == "done");
        if (broken.image.pixels == page_result.image.pixels) {
          std::printf("viewer %-15s %-9s fault %s changes nothing here\n", name.c_str(), gc.name.c_str(), fault);
          continue;
        }
        const lfm::VerifyResult f = verify_auto(expected, broken.image, map);
        std::printf("viewer %-15s %-9s fault %-20s %s: max diff %d, mean %.3f\n", name.c_str(), gc.name.c_str(),
                    fault, f.status == lfm::VerifyStatus::pass ? "MISSED" : "caught", f.max_diff, f.mean_abs_diff);
        CHECK(f.status != lfm::VerifyStatus::pass);
        counts.faults_caught += f.status != lfm::VerifyStatus::pass;
      }
    }
    first = false;
  }
}

}  // namespace

TEST_CASE("the WebGL2 viewer passes lfm verify --tolerance auto at every golden camera of the small cases; its faults fail") {
  REQUIRE_MESSAGE(lfm::test::chromium_available(), "chromium is not installed (build.sh installs it)");
  const fs::path tmp = fs::temp_directory_path() / ("lfm-viewer-test-" + std::to_string(::getpid()));
  Counts counts;
  for (const char* name : {"cube", "occluder", "single-triangle"}) check_case(name, tmp, counts);
  fs::remove_all(tmp);
  CHECK(counts.checked >= 9);
  CHECK(counts.faults_caught >= 5);
}

// The bunny: at some cameras 1 to 3 pixels of about 43,000 differ by far more than the
// threshold (measured: front 3, high-left 1, close-side 2, rig views 0): pixels on silhouettes
// and on crossings of surfaces at nearly equal depth that SwiftShader's 4-bit snapping and its
// depth interpolation resolve differently from ours, where no pixel of matching colour lies
// within the deviation radius (close-side: one is a silhouette pixel SwiftShader paints and our
// plan leaves as background, more than the 1/4-pixel band from our edges). Everything else passes (interior mean 0.56-0.61). Open in
// issue 14: a comparator rule that tells these apart from a real fault.
TEST_CASE("the WebGL2 viewer at every golden camera of the bunny: at most 3 edge pixels per camera off") {
  REQUIRE_MESSAGE(lfm::test::chromium_available(), "chromium is not installed (build.sh installs it)");
  const fs::path tmp = fs::temp_directory_path() / ("lfm-viewer-bunny-test-" + std::to_string(::getpid()));
  Counts counts;
  check_case("bunny", tmp, counts, 3);
  fs::remove_all(tmp);
  CHECK(counts.checked >= 5);
  CHECK(counts.faults_caught >= 2);
}
