// The conformance kit (issue 14): `lfm conform export` is deterministic and its exact images
// are golden/ byte for byte; the kit, rendered by the project's own implementations (our
// rasterizer, OSMesa llvmpipe and softpipe through the GL worker), passes `lfm conform check`
// with max difference 0 under the matching profile and within tolerance under exact; every
// seeded fault and every spec-breaking variant is reported as failing, with the failing tests
// named, and the reports and exit statuses are what ref/conform/SPEC.md says.
#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/framebuffer_image.h"
#include "ref/bundle/bundle.h"
#include "ref/render/bc1_faults.h"
#include "ref/render/render.h"
#include "ref/conform/conform_check.h"
#include "ref/conform/conform_kit.h"
#include "ref/conform/conform_report.h"
#include "ref/conform/conform_run.h"
#include "ref/golden/golden.h"
#include "test_kit.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_render.h"
#endif

#include <doctest/doctest.h>

#include "temp_dir.h"
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;

const fs::path kCases = fs::path(LFM_SOURCE_DIR) / "cases";
const fs::path kGolden = fs::path(LFM_SOURCE_DIR) / "golden";

int run_status(const std::string& cmd) {
  const int rc = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

lfm::KitCheckReport check(const lfm::Kit& kit, const std::string& profile, bool reports = false) {
  lfm::KitCheckOptions o;
  o.profile = profile;
  o.reports = reports;
  lfm::KitCheckReport r = lfm::check_kit(kit, o);
  if (reports) lfm::write_kit_reports(kit, r);
  return r;
}

std::set<std::string> not_passed(const lfm::KitCheckReport& r) {
  std::set<std::string> s;
  for (const auto& t : r.results)
    if (t.status != lfm::KitTestStatus::pass) s.insert(t.test->name);
  return s;
}

std::string names(const std::set<std::string>& s) {
  std::string o;
  for (const auto& n : s) o += (o.empty() ? "" : " ") + n;
  return o;
}

// Every test passes; `zero`: every one with max difference 0.
void require_all_pass(const lfm::KitCheckReport& r, bool zero) {
  CHECK(r.exit_code == lfm::kExitOk);
  CHECK_MESSAGE(not_passed(r).empty(), "not passed: ", names(not_passed(r)));
  for (const auto& t : r.results) {
    CAPTURE(t.test->name);
    REQUIRE(t.verify.has_value());
    if (zero) CHECK(t.verify->max_diff == 0);
  }
}

void print_report(const char* what, const lfm::KitCheckReport& r) {
  std::printf("---- %s\n%s", what, lfm::kit_summary(r).c_str());
}


// The spec's arithmetic (ref/conform/SPEC.md), written out from the kit's JSON
// files alone, as an outside implementer would: it must give render.h's draw list bit for bit.
// Returns the number of floats that differ.
std::size_t spec_mismatches(const lfm::Kit& kit, const lfm::KitTest& test) {
  using nlohmann::json;
  const json m = json::parse(lfm::read_file(kit.dir / test.bundle / "manifest.json"));
  const json cameras = json::parse(lfm::read_file(kit.dir / "cases" / test.case_name / "cameras.json"));
  json cam;
  for (const json& c : cameras["cameras"])
    if (c["name"] == test.camera) cam = c;
  REQUIRE(cam.is_object());
  double R[9], t[3];
  for (int i = 0; i < 9; ++i) R[i] = cam["rotation"][i];
  for (int i = 0; i < 3; ++i) t[i] = cam["translation"][i];
  const double W = cam["width"], H = cam["height"], fx = cam["fx"], fy = cam["fy"], cx = cam["cx"],
               cy = cam["cy"], skew = cam["skew"];
  const json& verts = m["mesh"]["vertices"];
  std::vector<std::array<double, 3>> P, Xc;
  double zmin = INFINITY, zmax = -INFINITY;
  for (const json& v : verts) {
    const std::array<double, 3> p{v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
    std::array<double, 3> c{};
    for (int i = 0; i < 3; ++i) c[i] = R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2] + t[i];
    zmin = std::min(zmin, c[2]);
    zmax = std::max(zmax, c[2]);
    P.push_back(p);
    Xc.push_back(c);
  }
  double n = 1, f = 2;
  if (zmax > 0) {
    f = zmax * (1 + 0.01);
    n = std::max(zmin > 0 ? zmin * (1 - 0.01) : 0.0, 1e-4 * f);
  }
  const lfm::Bundle b = lfm::read_bundle(kit.dir / test.bundle, false, /*load_texels=*/false);
  const lfm::raster::DrawList L = lfm::build_draw_list(b, lfm::bundle_camera(b, test.camera));
  std::size_t bad = 0;
  auto same = [&](float a, double exact) {
    const float e = static_cast<float>(exact);  // rounded once, to nearest
    bad += std::memcmp(&a, &e, sizeof a) != 0;
  };
  for (std::size_t i = 0; i < Xc.size(); ++i) {
    const double X = Xc[i][0], Y = Xc[i][1], Z = Xc[i][2];
    same(L.positions[i].x, (2 / W) * (fx * X + skew * Y + (cx + 0.5) * Z) - Z);
    same(L.positions[i].y, Z - (2 / H) * (fy * Y + (cy + 0.5) * Z));
    same(L.positions[i].z, ((f + n) * Z - 2 * f * n) / (f - n));
    same(L.positions[i].w, Z);
  }
  double C[3];
  for (int i = 0; i < 3; ++i) C[i] = -(R[i] * t[0] + R[3 + i] * t[1] + R[6 + i] * t[2]);
  const int slots = m["slots"];
  const json& tris = m["mesh"]["triangles"];
  // Version 2 (adaptive rank): owner o has ranks[o] terms; term k's atlases have their own sizes.
  // Version 3 (compressed atlases) has every version-2 field when it has owners.ranks.
  const bool v2 = m["version"] == 2 || (m["version"] == 3 && m["owners"].contains("ranks"));
  auto rank_of = [&](int o) { return v2 ? m["owners"]["ranks"][o].get<int>() : m["rank"].get<int>(); };
  for (std::size_t pi = 0; pi < m["passes"].size(); ++pi) {
    const json& pass = m["passes"][pi];
    if (pass["kind"] != "term") continue;
    const int j = pass["slot"], k = pass["term"];
    const json& term = m["terms"][k];
    const json& sa = v2 ? term["surface_atlas"] : m["surface_maps"]["atlas"];
    const json& va = v2 ? term["view_atlas"] : m["view_maps"]["atlas"];
    const double Ws = sa[0], Hs = sa[1], Wv = va[0], Hv = va[1];
    std::size_t e = 0;  // the triangle's entry in the pass
    for (std::size_t tr = 0; tr < tris.size(); ++tr) {
      const int owner = slots == 3 ? tris[tr][j].get<int>() : static_cast<int>(tr);
      if (rank_of(owner) <= k) continue;  // the pass does not draw it
      if (L.passes[pi].triangles.at(e) != tr) ++bad;
      const std::size_t at = e++;
      const double S = m["surface_maps"]["triangle_size"][tr];
      const double bx = m["surface_maps"]["blocks"][tr][j][0], by = m["surface_maps"]["blocks"][tr][j][1];
      const json& fr = m["owners"]["frames"][owner];
      const double tx = m["view_maps"]["tiles"][owner][0], ty = m["view_maps"]["tiles"][owner][1];
      // Version 2: the owner's own view resolution.
      const double N = v2 ? m["view_maps"]["resolutions"][owner].get<double>() : m["view_maps"]["resolution"].get<double>();
      const double corner[3][2] = {{0.5, 0.5}, {S - 0.5, 0.5}, {0.5, S - 0.5}};
      for (int c = 0; c < 3; ++c) {
        const lfm::raster::TexCoord a = L.passes[pi].texcoord0[at * 3 + c], v = L.passes[pi].texcoord1[at * 3 + c];
        same(a.s, (bx + corner[c][0]) / Ws);
        same(a.t, (by + corner[c][1]) / Hs);
        const auto& p = P[tris[tr][c].get<int>()];
        double d[3] = {C[0] - p[0], C[1] - p[1], C[2] - p[2]};
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (double& e : d) e /= len;
        const double x = d[0] * fr[0].get<double>() + d[1] * fr[1].get<double>() + d[2] * fr[2].get<double>();
        const double y = d[0] * fr[3].get<double>() + d[1] * fr[4].get<double>() + d[2] * fr[5].get<double>();
        same(v.s, (tx + 1 + (x + 1) * N / 2) / Wv);
        same(v.t, (ty + 1 + (y + 1) * N / 2) / Hv);
      }
    }
    if (e != L.passes[pi].triangles.size()) ++bad;
  }
  return bad;
}

}  // namespace

TEST_CASE("conform export is deterministic, its exact images are golden/, and check's exit statuses") {
  TempDir t("export");
  const auto cases = lfm::select_cases(lfm::list_cases(kCases), "cube,cube-grey,occluder,single-triangle");
  // One export with one thread against the shared kit's (two threads, every case): the files of
  // these cases are the same bytes, and so are their tests in the manifest.
  lfm::KitExportOptions one;
  const lfm::KitExportResult a = lfm::export_kit(cases, t.path / "a", one);
  CHECK(a.tests == 12);
  const lfm::Kit& shared = lfm::test::shared_kit();
  const auto fa = lfm::files_under(t.path / "a");
  std::size_t compared = 0;
  for (const std::string& f : fa) {
    INFO(f);
    if (f == lfm::kKitManifestFile || f == lfm::kKitChecksumFile) continue;  // name every test of the kit
    CHECK(lfm::read_file(t.path / "a" / f) == lfm::read_file(shared.dir / f));
    ++compared;
  }
  CHECK(compared + 2 == fa.size());
  {
    const auto ma = nlohmann::json::parse(lfm::read_file(t.path / "a" / lfm::kKitManifestFile));
    std::map<std::string, nlohmann::json> in_shared;
    for (const auto& e : shared.manifest["tests"]) in_shared[e["name"]] = e;
    for (const auto& e : ma["tests"]) CHECK(e == in_shared.at(e["name"]));
    CHECK(ma["profiles"] == shared.manifest["profiles"]);
  }
  // expected/exact/CASE/CAMERA.png is golden/CASE/CAMERA.png, and nothing is left out.
  const lfm::Kit kit = lfm::read_kit(t.path / "a");
  REQUIRE(kit.tests.size() == 12);
  for (const lfm::KitTest& test : kit.tests) {
    INFO(test.name);
    CHECK(lfm::read_file(kit.dir / test.expected.at("exact")) ==
          lfm::read_file(kGolden / test.case_name / (test.camera + ".png")));
    // Every golden camera is a camera of the kit's bundle, with full parameters beside it.
    const auto cams = nlohmann::json::parse(lfm::read_file(kit.dir / "cases" / test.case_name / "cameras.json"));
    bool found = false;
    for (const auto& c : cams["cameras"])
      if (c["name"] == test.camera) {
        found = true;
        CHECK(c["width"] == test.width);
        CHECK(c["near"].get<double>() > 0);
        CHECK(c["far"].get<double>() > c["near"].get<double>());
        CHECK(c["gl_projection"].size() == 16);
      }
    CHECK(found);
  }
  // (spec_mismatches: every test of the kit, in the end-to-end test case.)
  // SHA256SUMS covers every other file.
  const std::string sums = lfm::read_file(kit.dir / lfm::kKitChecksumFile);
  CHECK(static_cast<std::size_t>(std::count(sums.begin(), sums.end(), '\n')) == fa.size() - 1);
  CHECK(lfm::select_tests(kit, "cube,occluder/held_out").size() == 4);
  CHECK_THROWS_AS(lfm::select_tests(kit, "nosuch"), std::runtime_error);
  // Exporting over something that is not a kit is refused, and leaves it alone.
  fs::create_directories(t.path / "other");
  lfm::write_file_atomic(t.path / "other" / "keep.txt", "x");
  CHECK_THROWS_AS(lfm::export_kit(cases, t.path / "other", one), std::runtime_error);
  CHECK(fs::exists(t.path / "other" / "keep.txt"));

  // Exit statuses of the CLI (every command's): 1 nothing rendered yet (tests missing), 0 all
  // pass, 1 one broken, 2 usage, 3 no kit.
  const std::string exe = LFM_EXE, k = (t.path / "a").string();
  CHECK(run_status(exe + " conform check " + k) == lfm::kExitFailure);
  CHECK(run_status(exe + " conform run " + k + " --driver reference") == lfm::kExitOk);
  CHECK(run_status(exe + " conform check " + k) == lfm::kExitOk);
  CHECK(run_status(exe + " conform run " + k + " --driver reference --fault mirror-view-map --cases cube/corner") ==
        lfm::kExitOk);
  CHECK(run_status(exe + " conform check " + k) == lfm::kExitFailure);
  CHECK(run_status(exe + " conform check " + k + " --profile nosuch") == lfm::kExitUsage);
  CHECK(run_status(exe + " conform check " + k + " --nosuch-option") == lfm::kExitUsage);
  CHECK(run_status(exe + " conform run " + k + " --driver reference --fault drop-pass --variant float-matrices") ==
        lfm::kExitUsage);
  CHECK(run_status(exe + " conform check " + (t.path / "nowhere").string()) == lfm::kExitError);
  // The reports of the last check: one failure, named, in JUnit and HTML.
  const std::string junit = lfm::read_file(kit.dir / "results" / "junit.xml");
  CHECK(junit.find("failures=\"1\"") != std::string::npos);
  CHECK(junit.find("<failure message=") != std::string::npos);
  const std::string html = lfm::read_file(kit.dir / "results" / "report.html");
  CHECK(html.find("cube/corner <span class=\"fail\">fail</span>") != std::string::npos);
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  CHECK(html.find("http") == std::string::npos);  // self-contained
  CHECK(fs::is_regular_file(kit.dir / "results" / "diff" / "cube" / "corner.png"));
}

TEST_CASE("conform kit end to end: Mesa drivers pass at max difference 0 under their profiles and within "
          "tolerance under exact, every seeded fault and variant is caught by name") {
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  const lfm::test::KitCopy copy("e2e");  // the shared kit (tests/test_kit.h)
  const lfm::Kit kit = copy.kit();
  REQUIRE(kit.tests.size() >= 15);
  for (const lfm::KitTest& test : kit.tests) {
    INFO(test.name);
    CHECK(spec_mismatches(kit, test) == 0);
  }
  const std::set<std::string> bunny = {"bunny/close-side", "bunny/front", "bunny/high-left",
                                       "bunny/view_0000", "bunny/view_0150"};

  // Our own rasterizer (the expected images of the other profiles are its output by
  // construction: render_frame is build_draw_list then execute).
  lfm::KitRunOptions ro;
  lfm::run_kit(kit, ro, lfm::reference_renderer(lfm::raster::profile_exact(), 2));
  require_all_pass(check(kit, "exact"), true);
  // The RGBA8 model's frames are within the wide rule too (the rule bounds rounding, whichever
  // side does it), and the wide profile's own frames are its expected images.
  require_all_pass(check(kit, "wide"), false);
  lfm::run_kit(kit, ro, lfm::reference_renderer(lfm::raster::profile_wide(), 2));
  require_all_pass(check(kit, "wide"), true);
  require_all_pass(check(kit, "exact"), false);
  lfm::run_kit(kit, ro, lfm::reference_renderer(lfm::raster::profile_exact(), 2));

  // Seeded faults: every faulted image that differs from the correct one fails, named.
  for (lfm::RenderFault f : lfm::all_faults()) {
    CAPTURE(lfm::to_string(f));
    if (lfm::is_bc1_fault(f)) continue;  // the compressed cases only: below
    lfm::KitRunOptions fo;
    fo.fault = f;
    const lfm::KitRunResult run = lfm::run_kit(kit, fo, lfm::reference_renderer(lfm::raster::profile_exact(), 2));
    const lfm::KitCheckReport r = check(kit, "exact");
    std::set<std::string> changed, failed;
    for (const auto& res : r.results) {
      if (res.status == lfm::KitTestStatus::missing) continue;  // the fault does not apply
      if (res.verify->max_diff > 0) changed.insert(res.test->name);
      if (res.status == lfm::KitTestStatus::fail) failed.insert(res.test->name);
    }
    // ref/compare/README.md: adding the cube's tiny subtracted term at rig view 12 stays within
    // what rounding allows (max 8, mean 0.34); `conform check --profile exact` cannot see it.
    std::set<std::string> expected = changed;
    if (f == lfm::RenderFault::add_for_subtract) {
      for (const char* c : {"cube/view_0012", "cube-grey/view_0012", "cube-adaptive/view_0012", "cube-bc1/view_0012"})
        expected.erase(c);
    }
    // The single triangle's BC1 view map mirrored changes its straight view by max 5, mean 0.86,
    // within the exact rule's mean of 1.0 (`lfm conform export --cases single-triangle-bc1`,
    // `conform run --driver reference --fault mirror-view-map`, `conform check --profile exact`).
    if (f == lfm::RenderFault::mirror_view_map) expected.erase("single-triangle-bc1/straight");
    std::printf("fault %-22s fails %zu of %zu tests (%zu unchanged, %zu skipped): %s\n",
                std::string(lfm::to_string(f)).c_str(), failed.size(), r.results.size(),
                r.results.size() - changed.size() - run.skipped.size(), run.skipped.size(), names(failed).c_str());
    CHECK_MESSAGE(failed == expected, "failed: ", names(failed), "; changed: ", names(changed));
    CHECK(r.exit_code == lfm::kExitFailure);
    for (const std::string& b : bunny) CHECK(failed.count(b) == 1);  // the bunny never hides a fault
  }

  // BC1 decode faults (ref/render/bc1_faults.h) apply to the compressed cases only; under the
  // bit-exact llvmpipe rule every test of those cases fails (under exact's rule the transposed
  // blocks fail them all, the thirds and the ignored 3-colour mode change a few LSB: ref/conform/SPEC.md).
  for (lfm::RenderFault f : lfm::all_faults()) {
    if (!lfm::is_bc1_fault(f)) continue;
    CAPTURE(lfm::to_string(f));
    lfm::KitRunOptions fo;
    fo.fault = f;
    lfm::run_kit(kit, fo, lfm::reference_renderer(lfm::raster::profile_llvmpipe(), 2));
    const lfm::KitCheckReport r = check(kit, "llvmpipe");
    int compressed = 0;
    for (const auto& res : r.results)
      if (res.status != lfm::KitTestStatus::missing) {
        ++compressed;
        CHECK_MESSAGE(res.status == lfm::KitTestStatus::fail, res.test->name);
      }
    CHECK(compressed >= 6);
  }

  // Spec-breaking variants of the draw list (any driver): the black depth pre-pass matters on
  // a non-black background only; float matrices are not bit-exact but stay within tolerance.
  {
    lfm::KitRunOptions vo;
    vo.variant = lfm::KitVariant::depth_pass_no_color;
    lfm::run_kit(kit, vo, lfm::reference_renderer(lfm::raster::profile_exact(), 2));
    const lfm::KitCheckReport r = check(kit, "exact");
    CHECK(names(not_passed(r)) == "cube-grey/corner cube-grey/view_0000 cube-grey/view_0012");
    vo.variant = lfm::KitVariant::float_matrices;
    lfm::run_kit(kit, vo, lfm::reference_renderer(lfm::raster::profile_llvmpipe(), 2));
    const lfm::KitCheckReport fm = check(kit, "llvmpipe");
    print_report("float-matrices, our llvmpipe profile, check --profile llvmpipe", fm);
    CHECK(fm.exit_code == lfm::kExitFailure);
    CHECK(not_passed(fm).count("bunny/front") == 1);
    require_all_pass(check(kit, "exact"), false);
  }

#ifdef LFM_WITH_GL
  for (const char* driver : {"llvmpipe", "softpipe"}) {
    CAPTURE(driver);
    t0 = clock::now();
    lfm::gl::GlSession session(lfm::gl::driver_by_name(driver));
    auto gl_renderer = [&session](const lfm::gl::GlVariant& v) -> lfm::KitRenderer {
      return [&session, v](const lfm::raster::DrawList& list) {
        const lfm::gl::GlImage img = session.render(list, v);
        return lfm::bottom_up_rgba_to_image(img.width, img.height, img.color.data(), true);
      };
    };
    lfm::run_kit(kit, ro, gl_renderer({}));
    require_all_pass(check(kit, driver), true);
    const lfm::KitCheckReport exact = check(kit, "exact", true);
    print_report((std::string(driver) + " through OpenGL, check --profile exact").c_str(), exact);
    require_all_pass(exact, false);
    CHECK(fs::is_regular_file(kit.dir / "results" / "report.html"));
    // GL variants: RGB_SCALE on the wrong unit fails the bunny (its terms have RGB_SCALE > 1)
    // under every rule; the window-system framebuffer is not bit-exact.
    // (On one bunny camera: the small cases' terms all have RGB_SCALE 1, and ref/conform/SPEC.md
    // has every bunny camera's figures.)
    const std::set<std::string> front = {"bunny/front"};
    lfm::KitRunOptions bo;
    bo.cases = "bunny/front";
    lfm::gl::GlVariant unit0;
    unit0.rgb_scale_on_unit0 = true;
    lfm::run_kit(kit, bo, gl_renderer(unit0));
    lfm::KitCheckOptions co;
    co.cases = "bunny/front";
    const lfm::KitCheckReport u0 = lfm::check_kit(kit, co);
    print_report((std::string(driver) + " rgb-scale-on-unit0, check --profile exact").c_str(), u0);
    CHECK(names(not_passed(u0)) == names(front));
    // GL state departures that stay within the exact rule but are not the driver's bytes: the
    // window-system framebuffer (a few units at most), and an RGBA16F colour buffer (not the
    // spec's RGBA8: no per-pass rounding; ref/conform/SPEC.md "Mistakes the kit catches").
    auto within_exact_not_driver = [&](const lfm::gl::GlVariant& v, const char* name) {
      lfm::run_kit(kit, bo, gl_renderer(v));
      co.profile = driver;
      const lfm::KitCheckReport r = lfm::check_kit(kit, co);
      print_report((std::string(driver) + " " + name + ", check --profile " + driver).c_str(), r);
      CHECK(names(not_passed(r)) == names(front));
      co.profile = "exact";
      require_all_pass(lfm::check_kit(kit, co), false);
    };
    lfm::gl::GlVariant window, half;
    window.window_framebuffer = true;
    half.half_float_target = true;
    within_exact_not_driver(window, "window-framebuffer");
    within_exact_not_driver(half, "half-float-target");
    // The wide rule is for such an implementation: llvmpipe into RGBA16F passes it on every test
    // (the exact rule fails one by the mean, ref/conform/SPEC.md "Drawing a frame").
    if (std::string(driver) == "llvmpipe") {
      lfm::run_kit(kit, ro, gl_renderer(half));
      const lfm::KitCheckReport wide = check(kit, "wide");
      print_report("llvmpipe half-float-target, check --profile wide", wide);
      require_all_pass(wide, false);
      CHECK(wide.results.size() == kit.tests.size());
    }
    std::printf("%s: %.1f s\n", driver, std::chrono::duration<double>(clock::now() - t0).count());
  }
#endif
}

TEST_CASE("conform: the kit's SPEC.md and README.md are the bytes of ref/conform/SPEC.md and KIT_README.md") {
  const fs::path dir = fs::path(LFM_SOURCE_DIR) / "ref" / "conform";
  CHECK(std::string(lfm::kRendererSpec) == lfm::read_file(dir / "SPEC.md"));
  CHECK(std::string(lfm::kKitReadme) == lfm::read_file(dir / "KIT_README.md"));
  CHECK(std::string(lfm::kKitReadme).find("SPEC.md") != std::string::npos);
}
