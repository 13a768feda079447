// The lfm program as a user meets it (issue 15): one exit-status scheme for every command
// (README "Exit statuses": 0 done, 1 a check failed, 2 usage error, 3 error; verify keeps
// idiff's), readable messages that name the option or file, one camera check for every command,
// and no partial output after a refusal, a failure or an interrupt. Every test runs build/lfm.
#include "ref/base/files.h"

#include <doctest/doctest.h>

#include "temp_dir.h"
#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

// Files under `dir` whose name has an lfm temporary's ".tmp." in it.
std::vector<std::string> temporaries_under(const fs::path& dir) {
  std::vector<std::string> found;
  if (!fs::exists(dir)) return found;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (contains(e.path().filename().string(), ".tmp.")) found.push_back(e.path().string());
  return found;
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
      {"factor " + matrix + " --tol -1", "--tol: expected a number >= 0, got -1"},
      {"factor " + matrix + " --tol nan", "--tol: expected a finite number"},
      {"factor " + matrix + " --max-iter -5", "--max-iter: expected an integer >= 0, got -5"},
      {"factor " + matrix + " --method frob", "--method"},
      {"process " + cube + " --out b --max-iter -1", "--max-iter"},
      {"process " + cube + " --out b --method frob", "--method"},
      {"process " + cube + " --out b --view-res 7", "--view-res"},
      {"render nowhere --camera c --out x.png --threads -3", "--threads: expected an integer >= 0, got -3"},
      {"render nowhere --camera c --out x.exr --float --profile llvmpipe", "--float renders without a profile"},
      {"render nowhere --camera c --out x.exr --float --fault drop-pass", "--fault"},
      {"render nowhere --camera c --out x.png --fov 20", "--fov goes with --look-at"},
      {"render nowhere --camera c --out x.png --profile frob", "--profile: unknown profile 'frob'"},
      {"render nowhere --camera c --look-at 1,2,3,0,0,0 --out x.png", "exactly one of --camera"},
      {"render nowhere --camera c --out x.png --size 0x5", "--size '0x5'"},
      {"draw nowhere.drawlist --profile exact --out x.png", "FILE"},
      {"bench factor --repetitions 0", "--repetitions: expected an integer >= 1, got 0"},
      {"bench raster --threads -1", "--threads: expected an integer >= 0, got -1"},
      {"eval " + cube + " --ranks 0", "--ranks"},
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

TEST_CASE("verify: images of another size than the bundle camera's viewport are exit 3, both sizes named") {
  TempDir t("verify_size");
  REQUIRE(run_lfm(t, "process " + case_path("cube.json") + " --out B --threads 2 --no-float-atlases").status == kOk);
  REQUIRE(run_lfm(t, "render B --camera corner --out full.png").status == kOk);
  REQUIRE(run_lfm(t, "render B --camera corner --size 32x32 --out small.png").status == kOk);
  Run r = run_lfm(t, "verify small.png small.png --bundle B --camera corner");
  CHECK(r.status == 3);  // kVerifyExitSizeMismatch
  CHECK(contains(r.out, "SIZE_MISMATCH"));
  CHECK(contains(r.out, "32x32"));
  CHECK(contains(r.out, "64x64"));
  r = run_lfm(t, "verify small.png small.png --bundle B --camera corner --json");
  CHECK(r.status == 3);
  const json j = json::parse(r.out);
  CHECK(j["status"] == "size_mismatch");
  CHECK(j["width"] == 32);
  CHECK(j["camera_width"] == 64);
  // The documented explicit way: --size says the camera was resized as lfm render --size does.
  r = run_lfm(t, "verify small.png small.png --bundle B --camera corner --size 32x32");
  CHECK(r.status == 0);
  CHECK(run_lfm(t, "verify full.png full.png --bundle B --camera corner").status == 0);
  r = run_lfm(t, "verify full.png full.png --bundle B --camera corner --size 32x32");
  CHECK(r.status == 3);
  CHECK(contains(r.out, "--size says 32x32"));
  CHECK(run_lfm(t, "verify full.png full.png --size 32x32").status == 5);  // needs --bundle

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
  CHECK(run_lfm(t, "verify " + expected + " four.png " + b).status == 2);
  Run r = run_lfm(t, "verify " + expected + " four.png " + b + " --subpixel-bits 4 --json");
  CHECK(r.status == 0);
  const json j = json::parse(r.out);
  CHECK(j["subpixel_bits"] == 4);
  CHECK(j["alternative_passes"].get<int>() >= 1);
  REQUIRE(run_lfm(t, "render K/cases/single-triangle/bundle --camera view_0000 --profile exact:subpixel_bits=4 "
                     "--fault mirror-view-map --out four-fault.png").status == kOk);
  CHECK(run_lfm(t, "verify " + expected + " four-fault.png " + b + " --subpixel-bits 4").status == 2);
  r = run_lfm(t, "verify " + expected + " four.png " + b + " --subpixel-bits 3");
  CHECK(r.status == 5);
  CHECK(contains(r.err, "--subpixel-bits must be at least 4"));
  r = run_lfm(t, "verify " + expected + " four.png --subpixel-bits 4");
  CHECK(r.status == 5);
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
