// The WebGL2 viewer (`lfm view`, ref/conform/viewer.h) as an implementation under test, checked
// by the conformance kit exactly as an outside implementation is: `lfm conform run KIT
// --driver webgl` renders every kit test with the page in headless Chromium (ANGLE on
// SwiftShader here), `lfm conform check KIT --profile exact` must pass every test with no
// pixel over threshold, under the rule built for the subpixel precision the browser declares
// (GL_SUBPIXEL_BITS, recorded in KIT/actual/implementation.json). The page's broken variants
// fail, named by test; the controls turn and zoom the view and come back.
#include "chromium.h"
#include "test_kit.h"
#include "verify_auto.h"
#include "raster/profile.h"
#include "ref/base/base64.h"
#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/compare/plan_tolerance.h"
#include "ref/compare/verify.h"
#include "ref/render/render.h"
#include "ref/conform/conform_check.h"
#include "ref/conform/viewer.h"
#include "ref/conform/viewer_browser.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Runs `lfm ARGS`, returns stdout; the exit status in *rc.
std::string lfm_cli(const std::string& args, int* rc) {
  std::string out;
  if (FILE* p = ::popen((std::string(LFM_EXE) + " " + args + " 2>/dev/null").c_str(), "r")) {
    char buf[1 << 16];
    std::size_t k;
    while ((k = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, k);
    const int status = ::pclose(p);
    *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  return out;
}

std::set<std::string> failed_tests(const json& report) {
  std::set<std::string> s;
  for (const json& t : report["tests"])
    if (t["status"] != "pass") s.insert(t["name"].get<std::string>());
  return s;
}

std::string names(const std::set<std::string>& s) {
  std::string o;
  for (const auto& n : s) o += (o.empty() ? "" : " ") + n;
  return o;
}

}  // namespace

TEST_CASE("base64_decode inverts base64_encode and refuses what is not base64") {
  for (const std::string& s : std::vector<std::string>{"", "a", "ab", "abc", "abcd", std::string("\0\xff\x10", 3)})
    CHECK(lfm::base64_decode(lfm::base64_encode(s)) == s);
  CHECK(lfm::base64_decode("YWJj\nZA==") == "abcd");
  CHECK_THROWS_AS(lfm::base64_decode("YW*j"), std::invalid_argument);
  CHECK_THROWS_AS(lfm::base64_decode("YWJjZ"), std::invalid_argument);
}

// (No semicolon in a test name: CMake's lists split the name doctest_discover_tests registers,
// and ctest would then run a filter that matches nothing.)
TEST_CASE("the WebGL2 viewer passes the kit: conform run --driver webgl then conform check --profile exact "
          "with no pixel over threshold on any test and its broken variants fail by name") {
  REQUIRE_MESSAGE(lfm::chromium_available(), "chromium is not installed (build.sh installs it)");
  const lfm::test::KitCopy copy("viewer");
  const std::string kit = copy.dir.string();
  int rc = -1;
  const json run = json::parse(lfm_cli("conform run " + kit + " --driver webgl --json", &rc));
  REQUIRE(rc == 0);
  MESSAGE("WebGL backend: " << run["renderer"].get<std::string>() << ", SUBPIXEL_BITS "
                            << run["subpixel_bits"].get<int>());
  CHECK(run["images"] == copy.kit().tests.size());
  CHECK(run["webgl"]["renderer"].get<std::string>().size() > 0);
  CHECK(run["subpixel_bits"].get<int>() >= lfm::kMinSubpixelBits);
  // The run report is the implementation's declaration, in the kit's layout.
  const json declared = json::parse(lfm::read_file(copy.dir / "actual" / lfm::kKitImplementationFile));
  CHECK(declared["subpixel_bits"] == run["subpixel_bits"]);
  CHECK(declared["renderer"] == run["renderer"]);

  const json check = json::parse(lfm_cli("conform check " + kit + " --profile exact --json", &rc));
  CHECK(rc == lfm::kExitOk);
  CHECK(check["subpixel_bits"] == run["subpixel_bits"]);
  CHECK_MESSAGE(failed_tests(check).empty(), "not passed: ", names(failed_tests(check)));
  for (const json& t : check["tests"]) {
    const json& v = t["verify"];
    CAPTURE(t["name"].get<std::string>());
    REQUIRE(v.is_object());
    CHECK(v["over_threshold"] == 0);
    CHECK(v["outside_coverage"] == 0);
    std::printf("viewer %-26s %s: max %d (edge- %d), mean %.3f, passed by the %d-bit rasterization %lld, "
                "by deviation %lld\n",
                t["name"].get<std::string>().c_str(), t["status"].get<std::string>().c_str(),
                v["max_diff"].get<int>(), t["max_diff_unambiguous"].get<int>(), v["mean_abs_diff"].get<double>(),
                v["subpixel_bits"].get<int>(), v["alternative_passes"].get<long long>(),
                v["deviation_passes"].get<long long>());
  }
  // The declared precision is what makes it pass: the 8-bit rule fails the silhouettes that
  // SwiftShader's 4-bit snapping resolves differently (ref/conform/README.md).
  if (run["subpixel_bits"].get<int>() < lfm::kDefaultSubpixelBits) {
    const json strict = json::parse(lfm_cli("conform check " + kit + " --profile exact --json --subpixel-bits 8", &rc));
    CHECK(rc == lfm::kExitFailure);
    CHECK(failed_tests(strict).count("bunny/front") == 1);
  }

  // The broken variants of the page, on one test of each case (and cube/view_0012, where the
  // subtracted term is so small that leaving it out stays within what rounding allows:
  // ref/conform/SPEC.md "Mistakes the kit catches", add-for-subtract). Every test whose image changes fails.
  // one-view-resolution changes only a bundle whose owners have view maps of several
  // resolutions (the cube's and the occluder's; the bunny's and the single triangle's have one N).
  const std::string some = "bunny/front,cube/corner,cube/view_0012,occluder/held_out,single-triangle/view_0000";
  for (const char* variant : {"rgb-scale-on-unit0", "drop-subtract", "mirror-view-map", "one-view-resolution"}) {
    CAPTURE(variant);
    const fs::path actual = copy.dir / (std::string("actual-") + variant);
    lfm_cli("conform run " + kit + " --driver webgl --variant " + variant + " --cases " + some + " --actual " +
                actual.string(),
            &rc);
    REQUIRE(rc == 0);
    const json r = json::parse(lfm_cli("conform check " + kit + " --json --no-reports --cases " + some +
                                           " --actual " + actual.string(),
                                       &rc));
    std::set<std::string> changed;
    for (const json& t : r["tests"]) {
      const std::string name = t["name"];
      const std::string file = name + ".png";
      if (lfm::read_file(actual / file) != lfm::read_file(copy.dir / "actual" / file)) changed.insert(name);
    }
    std::set<std::string> expected = changed;
    if (std::string(variant) == "drop-subtract") expected.erase("cube/view_0012");
    // At rig view 12 the cube's vertices with one-cell maps barely show: reading them at the
    // bundle's N moves the mean difference from 0.62 to 0.63, within what rounding allows.
    if (std::string(variant) == "one-view-resolution") expected.erase("cube/view_0012");
    std::printf("viewer variant %-20s fails: %s (changed: %s)\n", variant, names(failed_tests(r)).c_str(),
                names(changed).c_str());
    CHECK(rc == lfm::kExitFailure);
    CHECK(failed_tests(r) == expected);
    if (std::string(variant) == "one-view-resolution") {
      CHECK(changed.count("occluder/held_out") == 1);
      CHECK(changed.count("bunny/front") == 0);
      CHECK(changed.count("single-triangle/view_0000") == 0);
    } else {
      CHECK(failed_tests(r).count("bunny/front") == 1);  // the bunny never hides one
    }
  }

  // The page into an RGBA16F buffer (a departure, not a mistake): other bytes than its RGBA8
  // frames, and within the wide rule on every test it renders (ref/conform/SPEC.md,
  // the wide rule).
  {
    const fs::path actual = copy.dir / "actual-half-float-target";
    lfm_cli("conform run " + kit + " --driver webgl --variant half-float-target --cases " + some + " --actual " +
                actual.string(),
            &rc);
    REQUIRE(rc == 0);
    int changed = 0;
    for (const std::string name : {"bunny/front", "cube/corner", "occluder/held_out"})
      changed += lfm::read_file(actual / (name + ".png")) != lfm::read_file(copy.dir / "actual" / (name + ".png"));
    CHECK(changed == 3);
    const json r = json::parse(lfm_cli("conform check " + kit + " --profile wide --json --no-reports --cases " +
                                           some + " --actual " + actual.string(),
                                       &rc));
    std::printf("viewer half-float-target, check --profile wide: %s\n",
                failed_tests(r).empty() ? "every test passes" : names(failed_tests(r)).c_str());
    CHECK(rc == lfm::kExitOk);
    CHECK(failed_tests(r).empty());
  }
}

TEST_CASE("the viewer's controls: a quarter turn changes the view and a full turn with zooming in and out comes back") {
  REQUIRE_MESSAGE(lfm::chromium_available(), "chromium is not installed (build.sh installs it)");
  const lfm::Kit& kit = lfm::test::shared_kit();
  const fs::path tmp = fs::temp_directory_path() / ("lfm-viewer-controls-" + std::to_string(::getpid()));
  for (const char* name : {"cube", "occluder", "single-triangle"}) {
    CAPTURE(name);
    const lfm::KitTest* t = lfm::select_tests(kit, name).front();
    lfm::write_viewer(kit.dir / t->bundle, tmp / name);
    const lfm::Bundle b = lfm::read_bundle(kit.dir / t->bundle, false, false);
    const lfm::CameraView cam = lfm::bundle_camera(b, t->camera);
    const lfm::ToleranceMap map = lfm::plan_tolerance_map(b, cam, 2);
    const fs::path page = tmp / name / "index.html";
    const lfm::ImageU8 first = lfm::render_viewer(page, {t->camera}).frames.at(0);
    // 72 steps of 5 degrees about each axis, then = = = - - -.
    const lfm::ImageU8 quarter = lfm::render_viewer(page, {t->camera}, {"", std::string(18, 'd')}).frames.at(0);
    const lfm::ImageU8 full =
        lfm::render_viewer(page, {t->camera}, {"", std::string(72, 'd') + std::string(72, 'w') + "===---"}).frames.at(0);
    CHECK(lfm::test::verify_auto(first, quarter, map).status == lfm::VerifyStatus::fail);
    const lfm::VerifyResult back = lfm::test::verify_auto(first, full, map);
    std::printf("viewer %-15s %-9s after a full turn and zoom, against its first frame: %s, max diff %d\n", name,
                t->camera.c_str(), lfm::verify_status_name(back.status), back.max_diff);
    CHECK(back.status == lfm::VerifyStatus::pass);
  }
  // A page asked for a variant it does not have says so instead of drawing the correct frame.
  const lfm::KitTest* t = lfm::select_tests(kit, "cube").front();
  CHECK_THROWS_AS(lfm::render_viewer(tmp / "cube" / "index.html", {t->camera}, {"no-such-variant", ""}),
                  std::runtime_error);
  fs::remove_all(tmp);
}

TEST_CASE("the viewer decodes BC1 atlases by the EXT formula and passes, and uploads them through WEBGL_compressed_texture_s3tc") {
  REQUIRE_MESSAGE(lfm::chromium_available(), "chromium is not installed (build.sh installs it)");
  const lfm::Kit& kit = lfm::test::shared_kit();
  const fs::path tmp = fs::temp_directory_path() / ("lfm-viewer-bc1-" + std::to_string(::getpid()));
  for (const char* name : {"cube-bc1", "single-triangle-bc1"}) {
    CAPTURE(name);
    const lfm::KitTest* t = lfm::select_tests(kit, name).front();
    const lfm::Bundle b = lfm::read_bundle(kit.dir / t->bundle);
    REQUIRE(b.compression.mode == "bc1");
    lfm::write_viewer(kit.dir / t->bundle, tmp / name);
    const fs::path page = tmp / name / "index.html";
    const lfm::CameraView cam = lfm::bundle_camera(b, t->camera);
    const lfm::ToleranceMap map = lfm::plan_tolerance_map(b, cam, 2);
    const lfm::ImageU8 expected = lfm::load_image8((kit.dir / t->expected.at("exact")).string());
    const lfm::ViewerRender page_decode = lfm::render_viewer(page, {t->camera});
    CHECK(page_decode.webgl.bc1 == "decoded by the page");
    const lfm::VerifyResult v = lfm::test::verify_auto(expected, page_decode.frames.at(0), map);
    CHECK(v.status == lfm::VerifyStatus::pass);
    // Headless Chromium's WebGL2 (SwiftShader) has the extension (FACTS.md): the blocks are
    // uploaded and the browser decodes them, its own way (viewer.h: within the per-pixel
    // threshold, its mean not always within the exact rule's).
    const lfm::ViewerRender gpu = lfm::render_viewer(page, {t->camera}, {"bc1-s3tc-upload", ""});
    CHECK(gpu.webgl.s3tc);
    CHECK(gpu.webgl.bc1 == "WEBGL_compressed_texture_s3tc");
    const lfm::VerifyResult g = lfm::test::verify_auto(expected, gpu.frames.at(0), map);
    std::printf("viewer %-20s %-9s BC1 page decode: %s (max %d, mean %.3f); s3tc upload: %s (max %d, over %lld, mean %.3f)\n",
                name, t->camera.c_str(), lfm::verify_status_name(v.status), v.max_diff, v.mean_abs_diff,
                lfm::verify_status_name(g.status), g.max_diff, static_cast<long long>(g.over_threshold), g.mean_abs_diff);
    CHECK(g.over_threshold == 0);
  }
  fs::remove_all(tmp);
}

TEST_CASE("the viewer renders vq, vq+bc1, quant and pack bundles as lfm render does (exact, the kit's rule)") {
  REQUIRE_MESSAGE(lfm::chromium_available(), "chromium is not installed (build.sh installs it)");
  const lfm::Kit& kit = lfm::test::shared_kit();
  const fs::path tmp = fs::temp_directory_path() / ("lfm-viewer-vq-" + std::to_string(::getpid()));
  const lfm::KitTest* t = lfm::select_tests(kit, "cube").front();
  const lfm::Bundle plain = lfm::read_bundle(kit.dir / t->bundle);
  REQUIRE_FALSE(plain.compression.active());
  for (const char* mode : {"vq", "vq+bc1", "quant", "pack"}) {
    CAPTURE(mode);
    lfm::CompressOptions o;
    o.mode = mode;
    o.vq.codebook_size = 8;  // few enough to change the cube's texels
    if (std::string(mode) == "quant" || std::string(mode) == "pack") o.quant_steps = {1, 8};
    lfm::Bundle b = plain;
    lfm::compress_bundle(b, o, 2);
    const std::string name = std::string(mode) == "vq+bc1" ? "vqbc1" : mode;
    lfm::write_bundle(b, tmp / name, false, 2);
    lfm::write_viewer(tmp / name, tmp / (name + "-page"));
    const lfm::Bundle r = lfm::read_bundle(tmp / name);
    const lfm::CameraView cam = lfm::bundle_camera(r, t->camera);
    const lfm::ToleranceMap map = lfm::plan_tolerance_map(r, cam, 2);
    const lfm::ImageU8 expected = lfm::render_frame(r, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 2);
    const lfm::ViewerRender page = lfm::render_viewer(tmp / (name + "-page") / "index.html", {t->camera});
    CHECK(page.webgl.bc1 == (std::string(mode) == "vq+bc1" ? "decoded by the page" : "none"));
    const lfm::VerifyResult v = lfm::test::verify_auto(expected, page.frames.at(0), map);
    std::printf("viewer cube %-7s %-9s against lfm render: %s (max %d, mean %.3f)\n", mode, t->camera.c_str(),
                lfm::verify_status_name(v.status), v.max_diff, v.mean_abs_diff);
    CHECK(v.status == lfm::VerifyStatus::pass);
    // The compression changed the frame: the page is not drawing the plain bundle.
    CHECK(expected.pixels != lfm::render_frame(plain, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 2).pixels);
  }
  fs::remove_all(tmp);
}
