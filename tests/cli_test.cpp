// The lfm program as a user meets it (issue 15): one exit-status scheme for every command
// (ref/cli/README.md "Exit statuses", ref/base/exit_status.h: 0 done or passed, warnings
// printed; 1 a check failed; 2 usage error; 3 error), checked on every command `lfm --help`
// lists; readable messages that name the option or file, one camera check for every command,
// and no partial output after a refusal, a failure or an interrupt. Every test runs build/lfm.
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/manifest_arrays.h"

#include <doctest/doctest.h>

#include "temp_dir.h"
#include "temporaries.h"
#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kExe = LFM_EXE;
const std::string kSource = LFM_SOURCE_DIR;

struct Run {
  int status = -1;  // the exit status, or -1 when the process did not exit normally
  std::string out, err;
};

// Runs `lfm ARGS` through the shell from `dir` (default: the temporary folder's), capturing
// stdout and stderr.
Run run_lfm(const TempDir& t, const std::string& args, const std::string& dir = "") {
  const std::string out = t.file("stdout.txt"), err = t.file("stderr.txt");
  const std::string cmd = "cd '" + (dir.empty() ? t.path.string() : dir) + "' && " + kExe + " " +
                          args + " > '" + out + "' 2> '" + err + "'";
  const int rc = std::system(cmd.c_str());
  Run r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = lfm::read_file(out);
  r.err = lfm::read_file(err);
  return r;
}

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

std::string case_path(const std::string& name) { return kSource + "/cases/" + name; }

// The cube case with its mesh path made absolute, edited by `edit`, written into `t`.
template <typename F>
std::string cube_case(const TempDir& t, const std::string& name, F&& edit) {
  json c = json::parse(lfm::read_file(case_path("cube.json")));
  c["mesh"] = kSource + "/cases/meshes/cube.obj";
  edit(c);
  const std::string path = t.file(name);
  std::ofstream(path) << c.dump(1);
  return path;
}

constexpr int kOk = 0, kFailure = 1, kUsage = 2, kError = 3;

}  // namespace

TEST_CASE("unknown commands and options are usage errors (exit 2) with a message, --help exits 0") {
  TempDir t("usage");
  Run r = run_lfm(t, "frobnicate");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "unknown command 'frobnicate'; run lfm --help"));
  r = run_lfm(t, "bench frobnicate");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "unknown command 'bench frobnicate'"));
  CHECK(contains(r.err, "raster"));  // the group's commands are listed
  r = run_lfm(t, "");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "no command given"));
  r = run_lfm(t, "--frobnicate");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "unknown option '--frobnicate'"));
  r = run_lfm(t, "render");  // a missing required argument: CLI11's words, our status
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "lfm render: usage error: BUNDLE is required"));
  CHECK(contains(r.err, "lfm render --help"));
  r = run_lfm(t, "render B --camera c --out x.png --look-at 1,2");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "--look-at"));
  for (const char* help : {"--help", "render --help", "bench --help", "bench raster --help",
                                  "verify --help", "--version"}) {
    r = run_lfm(t, help);
    CHECK_MESSAGE(r.status == kOk, help);
    CHECK_MESSAGE(!r.out.empty(), help);
  }
  CHECK(contains(run_lfm(t, "--help").out, "2 usage error"));
}

TEST_CASE("out-of-range and contradictory options are refused naming the option, before any work") {
  TempDir t("options");
  const std::string cube = case_path("cube.json"), matrix = case_path("matrices/good.txt");
  struct Bad {
    std::string args, says;
  };
  const std::vector<Bad> bad = {
      {"capture " + cube + " --out cap --threads 0", "--threads: expected an integer >= 1, got 0"},
      {"visibility " + cube + " --threads -2", "--threads: expected an integer >= 1, got -2"},
      {"visibility " + cube + " --no-footprint-visibility=maybe", "--footprint-visibility = maybe"},
      {"visibility " + cube + " --rings --crease-angle 200", "--crease-angle"},
      {"visibility " + cube + " --footprint-trace --no-footprint-visibility",
       "--footprint-trace compares rule 5 on and off: drop --no-footprint-visibility"},
      {"visibility " + cube + " --footprint-trace=maybe", "--footprint-trace"},
      {"process " + cube + " --out b --no-footprint-visibility=maybe", "--footprint-visibility = maybe"},
      {"resample " + cube + " --out R --no-footprint-visibility=maybe", "--footprint-visibility = maybe"},
      {"factor " + matrix + " --tol -1", "--tol: expected a number >= 0, got -1"},
      {"factor " + matrix + " --tol nan", "--tol: expected a finite number"},
      {"factor " + matrix + " --max-iter -5", "--max-iter: expected an integer >= 0, got -5"},
      {"factor " + matrix + " --method frob", "--method"},
      {"process " + cube + " --out b --max-iter -1", "--max-iter"},
      {"process " + cube + " --out b --crease-angle 181", "--crease-angle"},
      {"process " + cube + " --out b --ring-split 2", "--ring-split"},
      {"process " + cube + " --out b --method frob", "--method"},
      {"process " + cube + " --out b --view-res 7", "--view-res"},
      {"process " + cube + " --out b --compress dxt9", "--compress: 'dxt9' is not a compression"},
      {"process " + cube + " --out b --compress vq+bc1 --vq-block 2", "--compress: vq+bc1 needs VQ blocks of 4"},
      {"process " + cube + " --out b --compress bc1 --full-manifest=maybe", "--full-manifest"},
      {"compress B --out C --compress bc1 --full-manifest=maybe", "--full-manifest"},
      {"compress B --out C --compress bc1 --full-manifest --compact-manifest", "excludes"},
      {"render nowhere --camera c --out x.png --threads -3", "--threads: expected an integer >= 0, got -3"},
      {"render nowhere --camera c --out x.exr --float --profile llvmpipe", "--float renders without a profile"},
      {"render nowhere --camera c --out x.exr --float --fault drop-pass", "--fault"},
      {"render nowhere --camera c --out x.png --fov 20", "--fov goes with --look-at"},
      {"render nowhere --camera c --out x.png --profile frob", "--profile: unknown profile 'frob'"},
      {"render nowhere --camera c --look-at 1,2,3,0,0,0 --out x.png", "exactly one of --camera"},
      {"render nowhere --camera c --out x.png --size 0x5", "--size '0x5'"},
      {"bench factor --repetitions 0", "--repetitions: expected an integer >= 1, got 0"},
      {"bench raster --threads -1", "--threads: expected an integer >= 0, got -1"},
      {"eval " + cube + " --ranks 0", "--ranks"},
      {"explain " + cube + " --out E --triangles 1,-2", "--triangles"},
      {"eval " + cube + " --crease-angle -5", "--crease-angle"},
      {"eval " + cube + " --ring-split 1.5", "--ring-split"},
      {"eval " + cube + " --footprint-visibility=maybe", "--footprint-visibility"},
      {"eval " + cube + " --no-footprint-visibility=maybe", "--footprint-visibility = maybe"},
      {"library edges m.off --between 60,40", "--between: expected LO,HI with LO < HI"},
      {"library edges m.off --between 40,200", "--between"},
      {"library --meshes m --out L --crease-angle 200", "--crease-angle"},
      {"library --meshes m --out L --ring-split -0.1", "--ring-split"},
      {"glcheck --first -1", "--first: expected an integer >= 0, got -1"},
      {"glcheck --scenes random:0", "--scenes 'random:0'"},
      {"golden --threads 0", "--threads: expected an integer >= 1, got 0"},
  };
  for (const Bad& b : bad) {
    const Run r = run_lfm(t, b.args);
    INFO("lfm " << b.args << "\nstderr: " << r.err);
    CHECK(r.status == kUsage);
    CHECK(contains(r.err, b.says));
    CHECK(contains(r.err, "usage error"));
    CHECK(r.err.size() < 400);  // no 300-digit range bounds
  }
  CHECK_FALSE(fs::exists(t.path / "cap"));
  CHECK_FALSE(fs::exists(t.path / "b"));
}

TEST_CASE("every command refuses the cameras the case reader refuses") {
  TempDir t("cameras");
  // --look-at: checked before the bundle is read, so no bundle is needed to see the refusal.
  struct Bad {
    std::string args, option, says;
  };
  const std::vector<Bad> bad = {
      {"--look-at 0,0,0,0,0,0", "--look-at", "the eye sits on the target"},
      {"--look-at 5,4,3,0,0,0 --fov 0", "--fov", "above 0 and below 179"},
      {"--look-at 5,4,3,0,0,0 --fov 360", "--fov", "not 360"},
      {"--look-at 5,4,3,0,0,0 --fov -20", "--fov", "not -20"},
      {"--look-at 0,5,0,0,0,0", "--look-at", "parallel to the view direction"},
      {"--look-at 1,1,1,0,0,0,2,2,2", "--look-at", "parallel to the view direction"},
      {"--look-at 1,1,1,0,0,0,0,0,0", "--look-at", "the up vector must be a finite, non-zero vector"},
  };
  for (const std::string& command : {std::string("render nowhere --out x.png "),
                                     std::string("export-draws nowhere --out x.drawlist ")})
    for (const Bad& b : bad) {
      const Run r = run_lfm(t, command + b.args);
      INFO("lfm " << command << b.args << "\nstderr: " << r.err);
      CHECK(r.status == kUsage);
      CHECK(contains(r.err, "usage error: " + b.option + ": "));
      CHECK(contains(r.err, b.says));
    }
  // The case reader and `lfm truth` refuse the same cameras, naming the case and the camera.
  const std::string parallel = cube_case(t, "parallel.json", [](json& c) {
    c["render_cameras"] = json::array({{{"name", "top"}, {"position", {0, 5, 0}}, {"target", {0, 0, 0}}}});
  });
  Run r = run_lfm(t, "truth " + parallel + " --camera top --out top.png");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "render camera 'top'"));
  CHECK(contains(r.err, "parallel to the view direction"));
  CHECK_FALSE(fs::exists(t.path / "top.png"));
  const std::string wide = cube_case(t, "wide.json", [](json& c) { c["rig"]["fov_deg"] = 360; });
  r = run_lfm(t, "truth " + wide + " --camera 0 --out w.png");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "rig.fov_deg"));
  CHECK(contains(r.err, "above 0 and below 179"));
  const std::string on_target = cube_case(t, "on_target.json", [](json& c) {
    c["render_cameras"] = json::array({{{"name", "inside"}, {"position", {0, 0, 0}}, {"target", {0, 0, 0}}}});
  });
  r = run_lfm(t, "truth " + on_target + " --camera inside --out i.png");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "the eye sits on the target"));
}

TEST_CASE("process validates the whole case, every camera included, before any capture work") {
  TempDir t("process_case");
  const std::string bad = cube_case(t, "bad.json", [](json& c) {
    c["render_cameras"] = json::array({{{"name", "corner"}, {"position", {5, 4, 3}}},
                                       {{"name", "top"}, {"position", {0, 5, 0}}, {"target", {0, 0, 0}}}});
  });
  const Run r = run_lfm(t, "process " + bad + " --out B");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "bad.json: render camera 'top'"));
  CHECK_FALSE(fs::exists(t.path / "B"));  // not even the capture folder
}

TEST_CASE("a bundle folder is replaced whole: process --rank 1 over K = 3 leaves no old atlas") {
  TempDir t("bundle_swap");
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out B --threads 2").status == kOk);
  REQUIRE(fs::exists(t.path / "B/surface_2_pos.png"));
  REQUIRE(fs::exists(t.path / "B/capture/calibration.txt"));
  const Run r = run_lfm(t, "process " + case_path("cube.json") + " --out B --rank 1 --threads 2");
  REQUIRE(r.status == kOk);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(t.path / "B")) names.push_back(e.path().filename().string());
  for (const std::string& n : names) {
    INFO(n);
    CHECK_FALSE(contains(n, "_1_"));
    CHECK_FALSE(contains(n, "_2_"));
    CHECK_FALSE(contains(n, ".tmp."));
  }
  // The default capture folder (OUT/capture) is carried over into the new bundle folder.
  CHECK(fs::exists(t.path / "B/capture/calibration.txt"));
  CHECK(fs::exists(t.path / "B/capture/images/view_0000.png"));
  CHECK(json::parse(lfm::read_file(t.path / "B/manifest.json"))["rank"] == 1);
  CHECK(fs::exists(t.path / "B/float/surface_0_pos.exr"));
  CHECK_FALSE(fs::exists(t.path / "B/float/surface_2_pos.exr"));
  for (const auto& e : fs::directory_iterator(t.path)) CHECK_FALSE(contains(e.path().string(), ".tmp."));
  // A folder holding anything else is refused before any work, and left as it was.
  fs::create_directories(t.path / "mine");
  std::ofstream(t.path / "mine/notes.txt") << "keep me";
  const Run refused = run_lfm(t, "process " + case_path("cube.json") + " --out mine");
  CHECK(refused.status == kError);
  CHECK(contains(refused.err, "notes.txt"));
  CHECK(lfm::read_file(t.path / "mine/notes.txt") == "keep me");
  CHECK_FALSE(fs::exists(t.path / "mine/capture"));
  // A --capture-dir inside the bundle folder (other than OUT/capture) would be swapped away.
  const Run inside = run_lfm(t, "process " + case_path("cube.json") + " --out B --capture-dir B/cap");
  CHECK(inside.status == kError);
  CHECK(contains(inside.err, "inside the bundle folder"));
}

TEST_CASE("process --compress and compress write the compact manifest, --full-manifest the JSON form") {
  TempDir t("compact_default");
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out P --threads 2 --no-float-atlases").status == kOk);
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out Q --threads 2 --no-float-atlases --compress bc1")
              .status == kOk);
  REQUIRE(run_lfm(t, "compress P --compress bc1 --out C --threads 2").status == kOk);
  REQUIRE(run_lfm(t, "compress P --compress bc1 --full-manifest --out F --threads 2").status == kOk);
  CHECK_FALSE(fs::exists(t.path / "P/manifest_arrays.bin"));  // uncompressed: the JSON form
  CHECK(fs::exists(t.path / "Q/manifest_arrays.bin"));
  CHECK(fs::exists(t.path / "C/manifest_arrays.bin"));
  CHECK_FALSE(fs::exists(t.path / "F/manifest_arrays.bin"));
  // lfm compress gives the bytes lfm process --compress writes; the full form the same text.
  for (const char* f : {"manifest.json", "manifest_arrays.bin", "surface_0_pos.ktx"})
    CHECK(lfm::read_file(t.path / "Q" / f) == lfm::read_file(t.path / "C" / f));
  CHECK(lfm::manifest_json_text(t.path / "C/manifest.json") == lfm::read_file(t.path / "F/manifest.json"));
  // process --compress --full-manifest: the bytes of compress --full-manifest on the same bundle.
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") +
                         " --out R --threads 2 --no-float-atlases --compress bc1 --full-manifest")
              .status == kOk);
  CHECK_FALSE(fs::exists(t.path / "R/manifest_arrays.bin"));
  for (const char* f : {"manifest.json", "surface_0_pos.ktx", "view_0_pos.ktx"})
    CHECK(lfm::read_file(t.path / "R" / f) == lfm::read_file(t.path / "F" / f));
  REQUIRE(run_lfm(t, "render C --camera corner --out c.png").status == kOk);
  REQUIRE(run_lfm(t, "render F --camera corner --out f.png").status == kOk);
  CHECK(lfm::read_file(t.path / "c.png") == lfm::read_file(t.path / "f.png"));
}

TEST_CASE("verify: images of another size than the bundle camera's viewport fail (exit 1), both sizes named") {
  TempDir t("verify_size");
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out B --threads 2 --no-float-atlases").status == kOk);
  REQUIRE(run_lfm(t, "render B --camera corner --out full.png").status == kOk);
  REQUIRE(run_lfm(t, "render B --camera corner --size 32x32 --out small.png").status == kOk);
  Run r = run_lfm(t, "verify small.png small.png --bundle B --camera corner");
  CHECK(r.status == kFailure);  // a size mismatch
  CHECK(contains(r.out, "SIZE_MISMATCH"));
  CHECK(contains(r.out, "32x32"));
  CHECK(contains(r.out, "64x64"));
  r = run_lfm(t, "verify small.png small.png --bundle B --camera corner --json");
  CHECK(r.status == kFailure);
  const json j = json::parse(r.out);
  CHECK(j["status"] == "size_mismatch");
  CHECK(j["width"] == 32);
  CHECK(j["camera_width"] == 64);
  CHECK(j["exit_code"] == kFailure);
  // The documented explicit way: --size says the camera was resized as lfm render --size does.
  r = run_lfm(t, "verify small.png small.png --bundle B --camera corner --size 32x32");
  CHECK(r.status == 0);
  CHECK(run_lfm(t, "verify full.png full.png --bundle B --camera corner").status == 0);
  r = run_lfm(t, "verify full.png full.png --bundle B --camera corner --size 32x32");
  CHECK(r.status == kFailure);
  CHECK(contains(r.out, "--size says 32x32"));
  CHECK(run_lfm(t, "verify full.png full.png --size 32x32").status == kUsage);  // needs --bundle

  // The bundle reader refuses a camera the calibration reader would refuse, naming it.
  const json manifest = json::parse(lfm::read_file(t.path / "B/manifest.json"));
  for (const auto& [field, value, says] :
       {std::tuple{std::string("rotation"), json(2.0), std::string("orthonormal")},
        std::tuple{std::string("fx"), json(-300.0), std::string("focal lengths fx, fy must be positive")}}) {
    json m = manifest;
    if (field == "rotation") m["cameras"][0]["rotation"][0] = value;
    else m["cameras"][0][field] = value;
    lfm::write_file_atomic(t.path / "B/manifest.json", m.dump());
    r = run_lfm(t, "render B --camera corner --out bad.png");
    INFO(r.err);
    CHECK(r.status == kError);
    CHECK(contains(r.err, "cameras[0]." + field));
    CHECK(contains(r.err, says));
  }
}

// The quick start's step 6: verify takes lfm render's camera options (the same function parses
// and resolves them), so the options that rendered a frame verify it, --look-at included.
TEST_CASE("verify --bundle takes render's camera options: --look-at, --fov, --size") {
  TempDir t("verify_look_at");
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out B --threads 2 --no-float-atlases").status == kOk);
  const std::string look = " --look-at 5,4,3,0,0,0";
  REQUIRE(run_lfm(t, "render B" + look + " --out ours.png").status == kOk);
  REQUIRE(run_lfm(t, "render B" + look + " --profile llvmpipe --out yours.png").status == kOk);
  Run r = run_lfm(t, "verify ours.png yours.png --bundle B" + look + " --tolerance auto");
  INFO(r.out << r.err);
  CHECK(r.status == kOk);
  CHECK(contains(r.out, "coverage map"));
  REQUIRE(run_lfm(t, "render B" + look + " --fov 20 --size 96x64 --out narrow.png").status == kOk);
  CHECK(run_lfm(t, "verify narrow.png narrow.png --bundle B" + look + " --fov 20 --size 96x64").status == kOk);
  // The frame --look-at draws is 512x512 unless --size: other images are a size mismatch.
  r = run_lfm(t, "verify narrow.png narrow.png --bundle B" + look + " --fov 20");
  CHECK(r.status == kFailure);
  CHECK(contains(r.out, "lfm render --look-at draws 512x512"));
  CHECK(contains(r.out, "--size 96x64"));
  // A camera the bundle lacks is an error whose advice verify can follow.
  r = run_lfm(t, "verify ours.png yours.png --bundle B --camera front");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "no camera 'front'"));
  CHECK(contains(r.err, "--look-at"));
  CHECK(contains(run_lfm(t, "verify --help").out, "--look-at"));
  // render's camera rules, word for word.
  r = run_lfm(t, "verify ours.png yours.png --bundle B --camera corner" + look);
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "exactly one of --camera"));
  r = run_lfm(t, "verify ours.png yours.png --bundle B --look-at 0,0,0,0,0,0");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "the eye sits on the target"));
  r = run_lfm(t, "verify ours.png yours.png --bundle B");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "--look-at"));
  CHECK(run_lfm(t, "verify ours.png yours.png" + look).status == kUsage);  // needs --bundle
}

// A renderer that snaps vertices to 4 subpixel bits (OpenGL ES's minimum; SwiftShader under
// Chromium): our rasterizer under exact:subpixel_bits=4 stands in for it. The 8-bit rule fails
// it at the hypotenuse of single-triangle's rig view 0 (a pixel the coarser snapping covers
// with another colour), `--subpixel-bits 4` models it and passes, and still catches a fault.
TEST_CASE("verify --subpixel-bits: the rule for an implementation's declared precision") {
  TempDir t("verify_subpixel");
  REQUIRE(run_lfm(t, "conform export --out K --cases single-triangle --cases-dir " + kSource + "/cases").status == kOk);
  const std::string b = "--bundle K/cases/single-triangle/bundle --camera view_0000";
  const std::string expected = "K/expected/exact/single-triangle/view_0000.png";
  REQUIRE(run_lfm(t, "render K/cases/single-triangle/bundle --camera view_0000 --profile exact:subpixel_bits=4 "
                     "--out four.png").status == kOk);
  CHECK(run_lfm(t, "verify " + expected + " four.png " + b).status == kFailure);
  Run r = run_lfm(t, "verify " + expected + " four.png " + b + " --subpixel-bits 4 --json");
  CHECK(r.status == 0);
  const json j = json::parse(r.out);
  CHECK(j["subpixel_bits"] == 4);
  CHECK(j["alternative_passes"].get<int>() >= 1);
  REQUIRE(run_lfm(t, "render K/cases/single-triangle/bundle --camera view_0000 --profile exact:subpixel_bits=4 "
                     "--fault mirror-view-map --out four-fault.png").status == kOk);
  CHECK(run_lfm(t, "verify " + expected + " four-fault.png " + b + " --subpixel-bits 4").status == kFailure);
  r = run_lfm(t, "verify " + expected + " four.png " + b + " --subpixel-bits 3");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "--subpixel-bits must be at least 4"));
  r = run_lfm(t, "verify " + expected + " four.png --subpixel-bits 4");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "--subpixel-bits goes with --bundle"));
}

#ifdef LFM_WITH_GL
TEST_CASE("glcheck with its defaults passes: each driver is compared with its own profile") {
  TempDir t("glcheck");
  Run r = run_lfm(t, "glcheck --scenes random:20 --json");
  INFO(r.err);
  CHECK(r.status == kOk);
  json j = json::parse(r.out);
  CHECK(j["profile"] == "llvmpipe");
  CHECK(j["pass"] == true);
  r = run_lfm(t, "glcheck --scenes random:20 --driver softpipe");
  CHECK(r.status == kOk);
  CHECK(contains(r.out, "raster profile softpipe"));
  CHECK(contains(r.out, "PASS"));
  // A named profile still wins, and a failed check is exit 1, not an error.
  r = run_lfm(t, "glcheck --scenes random:20 --profile exact");
  CHECK(r.status == kFailure);
  CHECK(contains(r.out, "FAIL"));
  CHECK(contains(run_lfm(t, "glcheck --help").out, "the driver's own"));
}
#endif

TEST_CASE("an interrupted resample leaves no temporary file behind") {
  // SIGINT at three points: while the capture writes images, while textures and while matrices
  // are written. Whatever was being written is removed (raster/atomic_file.h), and the process
  // ends by the signal (or had already finished).
  TempDir t("interrupt");
  const std::vector<std::string> wait_for = {"capture/images", "textures", "matrices"};
  int interrupted = 0;
  for (std::size_t k = 0; k < wait_for.size(); ++k) {
    const fs::path out = t.path / ("D" + std::to_string(k));
    std::vector<std::string> args = {kExe, "resample", case_path("cube.json"), "--out", out.string(),
                                     "--keep-intermediate", "--threads", "2"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    REQUIRE(posix_spawn(&pid, kExe.c_str(), &actions, nullptr, argv.data(), environ) == 0);
    posix_spawn_file_actions_destroy(&actions);
    const fs::path watched = out / wait_for[k];
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    bool exited = false;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      std::error_code ec;
      if (fs::is_directory(watched, ec) && !fs::is_empty(watched, ec)) break;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (!exited) {
      ::kill(pid, SIGINT);
      REQUIRE(waitpid(pid, &status, 0) == pid);
    }
    interrupted += WIFSIGNALED(status);
    INFO("interrupted while writing " << wait_for[k]);
    CHECK(((WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) || (WIFEXITED(status) && WEXITSTATUS(status) == 0)));
    const std::vector<std::string> left = temporaries_under(out);
    for (const std::string& f : left) CHECK_MESSAGE(false, "left behind: " << f);
  }
  CHECK(interrupted > 0);  // the first at least: the capture alone takes longer than the poll
}

TEST_CASE("a capture that runs out of memory says which view and how big, and leaves no folder") {
  TempDir t("oom");
  const std::string huge = cube_case(t, "huge.json", [](json& c) {
    c["rig"]["width"] = 16384;
    c["rig"]["height"] = 16384;
    c["rig"]["count"] = 2;
  });
  // 2 GB of address space: the program runs, one 16384x16384 view (about 19 GB) does not fit.
  const std::string cmd = "cd '" + t.path.string() + "' && ulimit -v 2000000 && " + kExe + " capture " +
                          huge + " --out H --threads 1 2> err.txt";
  const int rc = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(rc));
  const std::string err = lfm::read_file(t.path / "err.txt");
  INFO(err);
  CHECK(WEXITSTATUS(rc) == kError);
  CHECK(contains(err, "out of memory rendering view 0"));
  CHECK(contains(err, "16384x16384"));
  CHECK(contains(err, "MB"));
  CHECK_FALSE(contains(err, "std::bad_alloc"));
  CHECK_FALSE(fs::exists(t.path / "H"));
}

TEST_CASE("demo from a folder without cases/ says what to do and creates no --out folder") {
  TempDir t("demo");
  const Run r = run_lfm(t, "demo --out D");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "cases/bunny.json"));
  CHECK(contains(r.err, "--case"));
  CHECK_FALSE(fs::exists(t.path / "D"));
  CHECK(run_lfm(t, "render nowhere --camera c --out x.png").status == kError);  // input unreadable
}

// ---- one exit-status scheme, every command ---------------------------------------------------

namespace {

// The commands `lfm [COMMAND...] --help` lists under "Subcommands:", as "NAME" or "GROUP NAME".
std::vector<std::string> listed_subcommands(const TempDir& t, const std::string& command) {
  const Run r = run_lfm(t, command + (command.empty() ? "" : " ") + "--help");
  REQUIRE_MESSAGE(r.status == kOk, "lfm " << command << " --help: " << r.err);
  std::vector<std::string> names;
  const auto at = r.out.find("\nSubcommands:\n");
  if (at == std::string::npos) return names;
  std::istringstream in(r.out.substr(at + 14));
  std::string line;
  while (std::getline(in, line) && line.rfind("  ", 0) == 0) {
    const std::string name = line.substr(2, line.find(' ', 2) - 2);
    names.push_back(command.empty() ? name : command + " " + name);
  }
  return names;
}

// Every command and subcommand of `lfm --help`, depth first.
std::vector<std::string> every_command(const TempDir& t, const std::string& command = "") {
  std::vector<std::string> all;
  for (const std::string& c : listed_subcommands(t, command)) {
    all.push_back(c);
    for (const std::string& sub : every_command(t, c)) all.push_back(sub);
  }
  return all;
}

// One row per command: arguments that are a usage error (exit 2), arguments whose work cannot be
// done (exit 3: an input that does not exist), and for the commands with a verdict, arguments
// whose check fails (exit 1) and passes (exit 0). `none` says why a command has no runtime
// error to provoke. `$T` is the test's folder, `$S` the source folder.
struct ExitRow {
  std::string command, usage, error, fail = "", pass = "";
};

const std::vector<ExitRow>& exit_table() {
  static const std::vector<ExitRow> rows = {
      {"adapt", "adapt $S/cases/cube.json", "adapt nosuch.json --out A"},
      {"bench", "bench", "none: a group, its commands do the work"},
      {"bench capture", "bench capture --threads 0", "bench capture --case nosuch.json"},
      {"bench factor", "bench factor --repetitions 0",
       "none: no input file; its --chart is written after a minute of timed runs"},
      {"bench process", "bench process --threads 0", "bench process --case nosuch.json"},
      {"bench raster", "bench raster --threads -1", "none: no input file (a synthetic frame)"},
      {"bench render", "bench render --frames 0", "bench render --bundle nosuch"},
      {"bench resample", "bench resample --threads 0", "bench resample --case nosuch.json"},
      {"capture", "capture $S/cases/cube.json --out cap --threads 0", "capture nosuch.json --out cap"},
      {"chart", "chart", "chart nosuch-dir"},
      {"check", "check", "check nosuch-dir", "check $T/damaged", "check $T/resampled"},
      {"compress", "compress nowhere --out C --compress dxt9", "compress nowhere --out C --compress bc1"},
      {"conform", "conform", "none: a group, its commands do the work"},
      {"conform check", "conform check $T/kit --profile nosuch", "conform check nosuch",
       "conform check $T/kit --actual $T/broken", "conform check $T/kit"},
      {"conform export", "conform export", "conform export --out K --cases-dir nosuch"},
      {"conform merge", "conform merge $T/kit --out $T/M", "conform merge $T/kit $T/nosuch --out $T/M",
       "conform merge $T/kit $T/bad-report --out $T/M1", "conform merge $T/kit $T/good-report --out $T/M2"},
      {"conform run", "conform run nosuch --driver frob", "conform run nosuch --driver reference"},
      {"demo", "demo --rank -1", "demo --case nosuch.json --out D"},
      {"draw", "draw x.drawlist --profile frob --out x.png", "draw nosuch.drawlist --profile exact --out x.png"},
      {"eval", "eval $S/cases/cube.json --ranks 0", "eval nosuch.json"},
      {"explain", "explain", "explain nosuch.json --out E"},
      {"export-draws", "export-draws nowhere --out x.drawlist", "export-draws nowhere --camera c --out x.drawlist"},
      {"factor", "factor $S/cases/matrices/good.txt --tol -1", "factor nosuch.txt"},
#ifdef LFM_WITH_GL
      {"glcheck", "glcheck --first -1", "glcheck --draws nosuch.drawlist",
       "glcheck --scenes random:20 --profile exact", "glcheck --scenes random:20"},
#endif
      {"golden", "golden --threads 0", "golden --check --out nosuch-golden --cases-dir $S/cases",
       "golden --check --out $T/golden-changed --cases-dir $S/cases --cases single-triangle",
       "golden --check --out $T/golden --cases-dir $S/cases --cases single-triangle"},
      {"library", "library --out L", "library --meshes nosuch --out L"},
      {"library case", "library case", "library case nosuch.obj --out C"},
      {"library edges", "library edges", "library edges nosuch.off"},
      {"library merge", "library merge", "library merge nosuch --out M"},
      {"process", "process $S/cases/cube.json --out b --method frob", "process nosuch.json --out B"},
      {"profiles", "profiles frob", "none: reads and writes nothing"},
      {"render", "render nowhere --camera c --out x.png --profile frob", "render nowhere --camera c --out x.png"},
      {"resample", "resample $S/cases/cube.json --out R --view-res 7", "resample nosuch.json --out R"},
      {"stability", "stability --reduced=frob", "none: no input file"},
      {"sweep", "sweep $S/cases/cube.json", "sweep nosuch.json --out S"},
      {"truth", "truth $S/cases/cube.json --out t.png", "truth nosuch.json --camera front --out t.png"},
      {"verify", "verify $T/e.png", "verify nosuch.png $T/e.png", "verify $T/e.png $T/a.png",
       "verify $T/e.png $T/e.png"},
      {"view", "view", "view nosuch --out V"},
      {"visibility", "visibility $S/cases/cube.json --threads -2", "visibility nosuch.json"},
  };
  return rows;
}

std::string expand(std::string args, const TempDir& t) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"$T", t.path.string()}, {"$S", kSource}})
    for (auto at = args.find(key); at != std::string::npos; at = args.find(key, at + value.size()))
      args.replace(at, key.size(), value);
  return args;
}

// The inputs of the verdict rows: two images that differ, a finished and a damaged resampling
// folder, a kit with an implementation's images that pass and one that fails, a golden
// folder and a changed copy.
void make_verdict_inputs(const TempDir& t) {
  lfm::ImageU8 e;
  e.width = 8;
  e.height = 8;
  e.channels = 3;
  e.pixels.assign(8 * 8 * 3, 200);
  lfm::write_image(t.file("e.png"), e);
  e.pixels[3 * 9] = 0;
  lfm::write_image(t.file("a.png"), e);
  REQUIRE(run_lfm(t, "resample " + case_path("single-triangle.json") + " --out resampled --threads 2").status == kOk);
  fs::copy(t.path / "resampled", t.path / "damaged", fs::copy_options::recursive);
  fs::resize_file(t.path / "damaged" / "resampled.lfr", 300);
  REQUIRE(run_lfm(t, "conform export --out kit --cases single-triangle --cases-dir " + kSource + "/cases").status == kOk);
  REQUIRE(run_lfm(t, "conform run kit --driver reference").status == kOk);
  REQUIRE(run_lfm(t, "conform run kit --driver reference --fault mirror-view-map --actual broken").status == kOk);
  // Reports of a whole check (one shard of one) for conform merge.
  REQUIRE(run_lfm(t, "conform check kit --out good-report").status == kOk);
  REQUIRE(run_lfm(t, "conform check kit --actual broken --out bad-report").status == kFailure);
  for (const char* g : {"golden", "golden-changed"}) {
    fs::create_directories(t.path / g);
    fs::copy(kSource + "/golden/single-triangle", t.path / g / "single-triangle", fs::copy_options::recursive);
    for (const char* f : {"SHA256SUMS", "README.md"}) fs::copy(kSource + "/golden/" + f, t.path / g / f);
  }
  fs::copy(t.path / "golden-changed/single-triangle/view_0000.png", t.path / "golden-changed/single-triangle/straight.png",
           fs::copy_options::overwrite_existing);
}

}  // namespace

TEST_CASE("every command of lfm --help: usage errors exit 2, runtime errors 3, verdicts 0 or 1") {
  TempDir t("exit_table");
  const std::vector<std::string> commands = every_command(t);
  REQUIRE(commands.size() > 30);
  std::map<std::string, const ExitRow*> rows;
  for (const ExitRow& row : exit_table()) rows[row.command] = &row;
  for (const std::string& c : commands) CHECK_MESSAGE(rows.count(c) == 1, "no row for lfm " << c);
  for (const auto& [name, row] : rows)
    CHECK_MESSAGE(std::find(commands.begin(), commands.end(), name) != commands.end(),
                  "a row for lfm " << name << ", which lfm --help does not list");
  make_verdict_inputs(t);
  for (const ExitRow& row : exit_table()) {
    Run r = run_lfm(t, expand(row.usage, t));
    INFO("lfm " << expand(row.usage, t) << "\nstderr: " << r.err);
    CHECK(r.status == kUsage);
    CHECK(contains(r.err, "usage error"));
    if (row.error.rfind("none: ", 0) != 0) {
      r = run_lfm(t, expand(row.error, t));
      INFO("lfm " << expand(row.error, t) << "\nstderr: " << r.err);
      CHECK(r.status == kError);
      CHECK(contains(r.err, "error: "));
      CHECK_FALSE(contains(r.err, "usage error"));
    }
    if (!row.fail.empty()) {
      r = run_lfm(t, expand(row.fail, t));
      INFO("lfm " << expand(row.fail, t) << "\nstdout: " << r.out << "\nstderr: " << r.err);
      CHECK(r.status == kFailure);
      r = run_lfm(t, expand(row.pass, t));
      INFO("lfm " << expand(row.pass, t) << "\nstdout: " << r.out << "\nstderr: " << r.err);
      CHECK(r.status == kOk);
    }
  }
}

// Issue 30, finding 10: an unknown option is named before a missing required one, by every
// command (CLI11 alone reports the missing one first).
TEST_CASE("every command names an unknown option first, before a missing required argument") {
  TempDir t("bogus");
  for (const std::string& c : every_command(t)) {
    const Run r = run_lfm(t, c + " --bogus-option");
    INFO("lfm " << c << " --bogus-option\nstderr: " << r.err);
    CHECK(r.status == kUsage);
    CHECK(contains(r.err, "--bogus-option"));
  }
  const Run r = run_lfm(t, "render B --bogus");
  CHECK(r.status == kUsage);
  CHECK(contains(r.err, "lfm render: usage error: The following argument was not expected: --bogus"));
  CHECK_FALSE(contains(r.err, "--out is required"));
}

// Issue 30, finding 10: a missing input is an error (3), neither a failed check (1) nor a usage
// error (2).
TEST_CASE("a missing input is an error (exit 3): check DIR, draw FILE") {
  TempDir t("missing_input");
  Run r = run_lfm(t, "check nosuch-dir");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "nosuch-dir: no such folder"));
  fs::create_directories(t.path / "empty");
  r = run_lfm(t, "check empty");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "resampled.lfr is missing"));
  r = run_lfm(t, "draw nosuch.drawlist --profile exact --out x.png");
  CHECK(r.status == kError);
  CHECK(contains(r.err, "nosuch.drawlist"));
  CHECK_FALSE(fs::exists(t.path / "x.png"));
}

// Issue 30, finding 10: a file name that is not UTF-8 (byte 0xff) reaches JSON through the
// library's table and case, and explain's page; it is written as U+FFFD (ref/base/json_text.h),
// never as nlohmann's type_error 316.
TEST_CASE("a mesh or case named with a byte that is not UTF-8 runs to the end") {
  TempDir t("utf8");
  const std::string odd = "\xff" "cube";
  fs::create_directories(t.path / "meshes");
  fs::copy(kSource + "/cases/meshes/cube.obj", t.path / "meshes" / (odd + ".obj"));
  Run r = run_lfm(t, "library case 'meshes/" + odd + ".obj' --out C");
  INFO(r.err);
  CHECK(r.status == kOk);
  CHECK(json::parse(lfm::read_file(t.path / "C/case.json"))["name"] == "\xef\xbf\xbd" "cube");
  r = run_lfm(t, "library --meshes meshes --out L --views 8 --size 32 --settings svd:1 --threads 2");
  INFO(r.err);
  CHECK(r.status == kOk);
  CHECK_FALSE(contains(r.err, "type_error"));
  const json results = json::parse(lfm::read_file(t.path / "L/results.json"));
  CHECK(contains(results.dump(), "\xef\xbf\xbd" "cube"));
  json c = json::parse(lfm::read_file(case_path("single-triangle.json")));
  c["mesh"] = kSource + "/cases/" + c["mesh"].get<std::string>();
  std::ofstream(t.path / (odd + ".json")) << c.dump();
  r = run_lfm(t, "explain '" + odd + ".json' --out E");
  INFO(r.err);
  CHECK(r.status == kOk);
  CHECK_FALSE(contains(r.err, "type_error"));
}

// Every JSON text lfm writes goes through lfm::json_text (ref/base/json_text.h), so that no
// writer can throw type_error 316 on a name.
TEST_CASE("every JSON text is written through lfm::json_text") {
  int files = 0;
  for (const char* top : {"ref", "raster"})
    for (const auto& e : fs::recursive_directory_iterator(kSource + "/" + top)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".cpp" && ext != ".h")) continue;
      const std::string rel = fs::relative(e.path(), kSource).generic_string();
      if (rel == "ref/base/json_text.h") continue;
      ++files;
      CHECK_MESSAGE(!contains(lfm::read_file(e.path()), ".dump("), rel << " calls dump(): use lfm::json_text");
    }
  CHECK(files > 100);
}
