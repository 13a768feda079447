// The conformance kit in someone else's CI (ref/conform/README.md "The kit in a CI"): an outside
// renderer run per test by `lfm conform run --driver command` (tests/conform_renderer.cpp, a
// program of its own), whose crash, hang and wrong-size image are results of their own while
// the other tests still run; the expectations of `conform check` (a baseline, flakes, reruns)
// and their exit statuses; four shards merged into the report of one check, byte for byte; and
// a kit with a team's own case (a mesh not in cases/) that llvmpipe, softpipe and the WebGL
// viewer pass under their rules, with the versions a kit states and check enforces.
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/conform/conform_check.h"
#include "ref/conform/conform_command.h"
#include "ref/conform/conform_expect.h"
#include "ref/conform/conform_kit.h"
#include "ref/conform/conform_report.h"
#include "test_kit.h"

#include <doctest/doctest.h>

#include "temp_dir.h"

#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <map>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kExe = LFM_EXE;
const std::string kRenderer = LFM_CONFORM_RENDERER;

// The CLI through the shell of the test (lfm itself never runs a shell): its exit status.
int lfm_status(const std::string& args, const fs::path& log = "/dev/null") {
  const int rc = std::system((kExe + " " + args + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The template that runs the test renderer; `extra` its misbehaviours.
std::string renderer_template(const std::string& extra, const fs::path& state) {
  return kRenderer + " {bundle} {camera} {out} --camera-json {camera_json} --width {width} --height {height} "
                     "--test {test} --state " + state.string() + (extra.empty() ? "" : " " + extra);
}

std::map<std::string, std::string> results_of(const fs::path& results_json) {
  std::map<std::string, std::string> m;
  const json j = json::parse(lfm::read_file(results_json));  // alive for the loop
  for (const json& t : j["tests"]) m[t["name"]] = t["result"];
  return m;
}

void write(const fs::path& f, const std::string& s) { std::ofstream(f, std::ios::binary) << s; }

// Whether a process has ended: gone, or a zombie its new parent has not reaped yet.
bool process_ended(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  if (!in) return true;
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t paren = stat.rfind(')');
  return paren != std::string::npos && paren + 2 < stat.size() && (stat[paren + 2] == 'Z' || stat[paren + 2] == 'X');
}

}  // namespace

TEST_CASE("the command template: split once by the documented rules, placeholders per argument") {
  using lfm::split_command_template;
  CHECK(split_command_template("prog a  b\t'c d' \"e \\\" f\" g\\ h") ==
        std::vector<std::string>{"prog", "a", "b", "c d", "e \" f", "g h"});
  // Nothing a shell would expand: these are the program's characters.
  CHECK(split_command_template("prog $HOME *.png a|b >x ;") ==
        std::vector<std::string>{"prog", "$HOME", "*.png", "a|b", ">x", ";"});
  CHECK_THROWS_AS(split_command_template("prog 'open"), std::invalid_argument);
  CHECK_THROWS_AS(split_command_template("prog \"open"), std::invalid_argument);
  CHECK_THROWS_AS(split_command_template("prog \\"), std::invalid_argument);
  CHECK_THROWS_AS(split_command_template("   "), std::invalid_argument);
  CHECK_THROWS_AS(split_command_template("prog {nosuch}"), std::invalid_argument);
  const std::map<std::string, std::string> v = {{"case", "cube"}, {"camera", "corner"}, {"width", "32"}};
  CHECK(lfm::substitute_placeholders("--size={width}x{width}", v) == "--size=32x32");
  CHECK(lfm::substitute_placeholders("{case}/{camera}.{{png}}", v) == "cube/corner.{png}");
  CHECK_THROWS_AS(lfm::substitute_placeholders("{case", v), std::invalid_argument);
  CHECK_THROWS_AS(lfm::substitute_placeholders("case}", v), std::invalid_argument);
  // Shards: a deterministic round robin over the kit order, every test in exactly one.
  const lfm::KitShard s = lfm::parse_shard("2/4");
  CHECK((s.holds(1) && s.holds(5) && !s.holds(0) && !s.holds(2)));
  for (const char* bad : {"0/4", "5/4", "4", "a/b", "1/0", "1/4x", ""}) CHECK_THROWS_AS(lfm::parse_shard(bad), std::invalid_argument);
}

TEST_CASE("conform run --driver command: a crash, a hang, a wrong size and no image are results of their own, the others pass") {
  const lfm::test::KitCopy copy("ci-run");
  const lfm::Kit kit = copy.kit();
  TempDir t("ci-run");
  lfm::KitCommandOptions o;
  o.cases = "single-triangle,cube";
  o.jobs = 2;
  o.timeout_s = 15;  // the hang costs this long; the other tests need well under it, even on loaded cores
  o.argv = lfm::split_command_template(renderer_template(
      "--misbehave single-triangle/straight=crash --misbehave single-triangle/view_0000=hang "
      "--misbehave single-triangle/view_0004=wrong-size --misbehave cube/corner=exit3 "
      "--misbehave cube/view_0000=no-image", t.path));
  const auto t0 = std::chrono::steady_clock::now();
  const lfm::KitCommandRun run = lfm::run_kit_command(kit, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(run.tests.size() == 6);
  std::map<std::string, lfm::KitRunRecord> r;
  for (const auto& x : run.tests) r[x.name] = x.record;
  CHECK(r["single-triangle/straight"].result == lfm::KitResult::crash);
  CHECK(r["single-triangle/straight"].detail.find("signal 11") != std::string::npos);
  CHECK(r["single-triangle/view_0000"].result == lfm::KitResult::timeout);
  CHECK(r["single-triangle/view_0000"].seconds >= 15);
  CHECK(s < 120);  // the hang did not hold the run up past its timeout
  CHECK(r["single-triangle/view_0004"].result == lfm::KitResult::fail);
  CHECK(r["single-triangle/view_0004"].detail.find("wrote a 16x32 image") != std::string::npos);
  CHECK(r["cube/corner"].result == lfm::KitResult::crash);
  CHECK(r["cube/corner"].detail == "exit status 3");
  CHECK(r["cube/view_0000"].result == lfm::KitResult::crash);
  CHECK(r["cube/view_0000"].detail.find("no image") != std::string::npos);
  CHECK(r["cube/view_0012"].result == lfm::KitResult::pass);
  // The whole process group went at the timeout: the hanging renderer's own child too.
  const int child = std::atoi(lfm::read_file(t.path / "hang.pid").c_str());
  REQUIRE(child > 0);
  // SIGKILL went to the group when the run timed it out; the kernel may take a moment to end
  // a child on a loaded machine, so wait for it (at most 10 s).
  bool ended = process_ended(child);
  for (int i = 0; i < 200 && !ended; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ended = process_ended(child);
  }
  CHECK(ended);
  // Every test's stdout and stderr are kept, and its camera file.
  const fs::path logs = copy.dir / "actual" / "logs";
  CHECK(lfm::read_file(logs / "single-triangle" / "straight.stderr").find("single-triangle/straight crash") !=
        std::string::npos);
  CHECK(lfm::read_file(logs / "cube" / "view_0012.stdout").find("rendering cube/view_0012") != std::string::npos);
  CHECK(fs::is_regular_file(logs / "cube" / "corner.camera.json"));
  // No temporary is left in the actual folder.
  for (const std::string& f : lfm::files_under(copy.dir / "actual")) CHECK_MESSAGE(f.find(".tmp.") == std::string::npos, f);

  // check: Crash, Timeout, Fail (size) and Crash as they were, the renderer's stderr in the
  // reports, the right image Pass; exit 1.
  lfm::KitCheckOptions co;
  co.cases = o.cases;
  const lfm::KitCheckReport rep = lfm::check_kit(kit, co);
  lfm::write_kit_reports(kit, rep);
  std::map<std::string, lfm::KitResult> got;
  for (const auto& x : rep.results) got[x.test->name] = x.result;
  CHECK(got["single-triangle/straight"] == lfm::KitResult::crash);
  CHECK(got["single-triangle/view_0000"] == lfm::KitResult::timeout);
  CHECK(got["single-triangle/view_0004"] == lfm::KitResult::fail);
  CHECK(got["cube/corner"] == lfm::KitResult::crash);
  CHECK(got["cube/view_0000"] == lfm::KitResult::crash);
  CHECK(got["cube/view_0012"] == lfm::KitResult::pass);
  CHECK(rep.exit_code == lfm::kExitFailure);
  const std::string junit = lfm::read_file(copy.dir / "results" / "junit.xml");
  CHECK(junit.find("type=\"crash\"") != std::string::npos);
  CHECK(junit.find("type=\"timeout\"") != std::string::npos);
  CHECK(junit.find("<system-err>conform_renderer: single-triangle/straight crash") != std::string::npos);
  const std::string summary = lfm::kit_summary(rep);
  CHECK(summary.find("Crash:") != std::string::npos);
  CHECK(summary.find("Timeout:") != std::string::npos);

  // The CLI: a program that cannot start is an error (3), not a test result; bad templates and
  // options are usage errors (2).
  const std::string k = copy.dir.string();
  CHECK(lfm_status("conform run " + k + " --driver command --command '/nonexistent/renderer {out}' --cases cube") ==
        lfm::kExitError);
  CHECK(lfm_status("conform run " + k + " --driver command --command 'prog {nosuch}'") == lfm::kExitUsage);
  CHECK(lfm_status("conform run " + k + " --driver command") == lfm::kExitUsage);
  CHECK(lfm_status("conform run " + k + " --driver reference --command prog") == lfm::kExitUsage);
  CHECK(lfm_status("conform run " + k + " --driver command --command prog --timeout 0") == lfm::kExitUsage);
  CHECK(lfm_status("conform check " + k + " --shard 5/4") == lfm::kExitUsage);
}

TEST_CASE("conform check expectations: a baseline keeps a known failure at exit 0, UnexpectedPass, flakes, reruns") {
  const lfm::test::KitCopy copy("ci-expect");
  TempDir t("ci-expect");
  const std::string k = copy.dir.string(), sel = " --cases single-triangle";
  auto run = [&](const std::string& extra) {
    return lfm_status("conform run " + k + " --driver command --jobs 2 --command '" +
                      renderer_template(extra, t.path) + "'" + sel);
  };
  REQUIRE(run("--misbehave single-triangle/straight=black") == lfm::kExitOk);
  // The failure without a baseline fails the check.
  CHECK(lfm_status("conform check " + k + sel) == lfm::kExitFailure);
  CHECK(results_of(copy.dir / "results" / "results.json")["single-triangle/straight"] == "Fail");
  // The baseline a check writes is deqp-runner's: one test,result line per failure.
  CHECK(lfm_status("conform check " + k + sel + " --write-baseline " + (t.path / "written.csv").string()) ==
        lfm::kExitFailure);
  CHECK(lfm::read_file(t.path / "written.csv") == "single-triangle/straight,Fail\n");
  // With it the check stays green: ExpectedFail.
  write(t.path / "baseline.csv", "# known failures\nsingle-triangle/straight,Fail\n");
  const std::string with_baseline = " --baseline " + (t.path / "baseline.csv").string();
  CHECK(lfm_status("conform check " + k + sel + with_baseline, t.path / "out.txt") == lfm::kExitOk);
  CHECK(results_of(copy.dir / "results" / "results.json")["single-triangle/straight"] == "ExpectedFail");
  CHECK(lfm::read_file(t.path / "out.txt").find("ExpectedFail:") != std::string::npos);
  const std::string junit = lfm::read_file(copy.dir / "results" / "junit.xml");
  CHECK(junit.find("failures=\"0\"") != std::string::npos);
  CHECK(junit.find("ExpectedFail (Fail)") != std::string::npos);
  // A flakes file keeps the same failure green as Flake.
  write(t.path / "flakes.txt", "# flaky on some drivers\n^single-triangle/str\n");
  CHECK(lfm_status("conform check " + k + sel + " --flakes " + (t.path / "flakes.txt").string()) == lfm::kExitOk);
  CHECK(results_of(copy.dir / "results" / "results.json")["single-triangle/straight"] == "Flake");
  // Fixed: the baseline entry now passes, UnexpectedPass, which fails (update the baseline).
  REQUIRE(run("") == lfm::kExitOk);
  CHECK(lfm_status("conform check " + k + sel + with_baseline) == lfm::kExitFailure);
  CHECK(results_of(copy.dir / "results" / "results.json")["single-triangle/straight"] == "UnexpectedPass");
  CHECK(lfm::read_file(copy.dir / "results" / "junit.xml").find("type=\"unexpected-pass\"") != std::string::npos);
  CHECK(lfm_status("conform check " + k + sel) == lfm::kExitOk);
  // A test that fails once and passes when rerun with the run's command is a Flake; without
  // reruns it is a Fail.
  REQUIRE(run("--misbehave single-triangle/view_0004=flaky") == lfm::kExitOk);
  CHECK(lfm_status("conform check " + k + sel) == lfm::kExitFailure);
  CHECK(lfm_status("conform check " + k + sel + " --rerun-failures 2") == lfm::kExitOk);
  CHECK(results_of(copy.dir / "results" / "results.json")["single-triangle/view_0004"] == "Flake");
  // A test that fails every time stays a Fail after its reruns.
  REQUIRE(run("--misbehave single-triangle/view_0004=black") == lfm::kExitOk);
  CHECK(lfm_status("conform check " + k + sel + " --rerun-failures 2") == lfm::kExitFailure);
  // Bad files name their line: exit 3.
  write(t.path / "bad.csv", "single-triangle/straight,Fail\nsingle-triangle/view_0000,Sometimes\n");
  CHECK(lfm_status("conform check " + k + sel + " --baseline " + (t.path / "bad.csv").string(), t.path / "err.txt") ==
        lfm::kExitError);
  CHECK(lfm::read_file(t.path / "err.txt").find("bad.csv:2:") != std::string::npos);
  write(t.path / "unknown.csv", "nosuch/test,Fail\n");
  CHECK(lfm_status("conform check " + k + sel + " --baseline " + (t.path / "unknown.csv").string()) == lfm::kExitError);
  write(t.path / "badre.txt", "ok\n(unclosed\n");
  CHECK(lfm_status("conform check " + k + sel + " --flakes " + (t.path / "badre.txt").string(), t.path / "err.txt") ==
        lfm::kExitError);
  CHECK(lfm::read_file(t.path / "err.txt").find("badre.txt:2:") != std::string::npos);
  // Reruns need a command run's actual folder.
  REQUIRE(lfm_status("conform run " + k + " --driver reference" + sel) == lfm::kExitOk);
  CHECK(lfm_status("conform check " + k + sel + " --rerun-failures 1") == lfm::kExitError);
}

TEST_CASE("four shards, run and checked apart, merge into the report of one check byte for byte") {
  const lfm::test::KitCopy copy("ci-shards");
  TempDir t("ci-shards");
  const std::string k = copy.dir.string(), sel = " --cases single-triangle,cube,occluder";
  const std::string cmd = " --driver command --command '" +
                          renderer_template("--misbehave cube/view_0000=black --misbehave occluder/held_out=crash", t.path) + "'";
  for (int i = 1; i <= 4; ++i)
    REQUIRE(lfm_status("conform run " + k + cmd + sel + " --shard " + std::to_string(i) + "/4") == lfm::kExitOk);
  // The shards' runs together rendered every test once.
  const json runs = json::parse(lfm::read_file(copy.dir / "actual" / "run.json"));
  CHECK(runs["tests"].size() == 9);
  const std::string whole = (t.path / "whole").string();
  CHECK(lfm_status("conform check " + k + sel + " --out " + whole) == lfm::kExitFailure);
  std::string shards;
  for (int i = 1; i <= 4; ++i) {
    const std::string out = (t.path / ("shard" + std::to_string(i))).string();
    const int st = lfm_status("conform check " + k + sel + " --shard " + std::to_string(i) + "/4 --out " + out);
    CHECK((st == lfm::kExitOk || st == lfm::kExitFailure));
    CHECK(json::parse(lfm::read_file(fs::path(out) / "results.json"))["shard"] == std::to_string(i) + "/4");
    shards += " " + out;
  }
  const std::string merged = (t.path / "merged").string();
  CHECK(lfm_status("conform merge " + k + shards + " --out " + merged) == lfm::kExitFailure);
  const auto a = lfm::files_under(whole), b = lfm::files_under(merged);
  CHECK(a == b);
  CHECK(a.size() > 10);
  for (const std::string& f : a) {
    INFO(f);
    CHECK(lfm::read_file(fs::path(whole) / f) == lfm::read_file(fs::path(merged) / f));
  }
  // A merge refuses an incomplete or doubled set of shards.
  CHECK(lfm_status("conform merge " + k + " " + (t.path / "shard1").string() + " " + (t.path / "shard2").string() +
                   " --out " + (t.path / "m2").string()) == lfm::kExitError);
  CHECK(lfm_status("conform merge " + k + shards + " " + (t.path / "shard1").string() + " --out " +
                   (t.path / "m3").string()) == lfm::kExitError);
}

TEST_CASE("a kit with a team's own case (a mesh not in cases/) passes llvmpipe, softpipe and the WebGL viewer, and the versions a kit states") {
  TempDir t("ci-user");
  // Their mesh, their material, their cameras: an open pyramid, in a folder of theirs.
  fs::create_directories(t.path / "team" / "meshes");
  write(t.path / "team" / "meshes" / "pyramid.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 0.8\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n");
  write(t.path / "team" / "pyramid.json", R"({
  "name": "pyramid",
  "mesh": "meshes/pyramid.obj",
  "material": {
    "albedo": {"pattern": "checker", "a": [0.7, 0.3, 0.2], "b": [0.2, 0.4, 0.8], "scale": 0.5},
    "gloss": {"model": "blinn-phong", "specular": [0.4, 0.4, 0.4], "shininess": 30},
    "lights": [{"position": [2, 1, 4], "intensity": 40}]
  },
  "rig": {"layout": "hemisphere", "count": 12, "distance": 5, "fov_deg": 40, "width": 40, "height": 40, "up": [0, 0, 1]},
  "render_cameras": [{"name": "above", "position": [0.5, 0.3, 5], "up": [0, 1, 0]}]
})");
  const std::string k = (t.path / "kit").string();
  REQUIRE(lfm_status("conform export --out " + k + " --cases single-triangle --cases-dir " + LFM_SOURCE_DIR +
                     "/cases --case " + (t.path / "team" / "pyramid.json").string(), t.path / "export.txt") ==
          lfm::kExitOk);
  const lfm::Kit kit = lfm::read_kit(k);
  CHECK(kit.manifest["lfm_version"] == lfm::kLfmVersion);
  std::vector<std::string> theirs;
  for (const lfm::KitTest& x : kit.tests)
    if (x.case_name == "pyramid") {
      theirs.push_back(x.name);
      for (const std::string& p : lfm::kit_profiles()) CHECK(fs::is_regular_file(kit.dir / x.expected.at(p)));
    }
  CHECK(theirs == std::vector<std::string>{"pyramid/above", "pyramid/view_0000", "pyramid/view_0006"});
  // A name taken by cases/ is refused.
  CHECK(lfm_status("conform export --out " + (t.path / "k2").string() + " --cases-dir " + LFM_SOURCE_DIR +
                   "/cases --case " + LFM_SOURCE_DIR + "/cases/cube.json") == lfm::kExitUsage);
#ifdef LFM_WITH_GL
  for (const std::string driver : {"llvmpipe", "softpipe"}) {
    INFO(driver);
    REQUIRE(lfm_status("conform run " + k + " --driver " + driver) == lfm::kExitOk);
    CHECK(lfm_status("conform check " + k + " --profile " + driver) == lfm::kExitOk);  // identical bytes
    CHECK(lfm_status("conform check " + k + " --profile exact") == lfm::kExitOk);      // within tolerance
    CHECK(results_of(kit.dir / "results" / "results.json")["pyramid/above"] == "Pass");
  }
#endif
  REQUIRE(lfm_status("conform run " + k + " --driver webgl --cases pyramid") == lfm::kExitOk);
  CHECK(lfm_status("conform check " + k + " --profile exact --cases pyramid") == lfm::kExitOk);
  CHECK(results_of(kit.dir / "results" / "results.json").size() == 3);

  // Versions: a kit of another format version is refused with what to do (exit 3), and so is
  // an actual folder a conform run of another version wrote.
  CHECK(lfm_status("--version", t.path / "version.txt") == lfm::kExitOk);
  CHECK(lfm::read_file(t.path / "version.txt") == std::string("lfm ") + lfm::kLfmVersion + "\n");
  json impl = json::parse(lfm::read_file(kit.dir / "actual" / "implementation.json"));
  CHECK(impl["format"] == lfm::kKitActualFormat);
  impl["version"] = lfm::kKitVersion + 1;
  write(kit.dir / "actual" / "implementation.json", lfm::json_text(impl));
  CHECK(lfm_status("conform check " + k + " --cases pyramid", t.path / "err.txt") == lfm::kExitError);
  CHECK(lfm::read_file(t.path / "err.txt").find("render the kit again") != std::string::npos);
  json m = kit.manifest;
  m["version"] = lfm::kKitVersion + 1;
  m["lfm_version"] = "9.9.9";
  write(kit.dir / "manifest.json", lfm::json_text(m));
  CHECK(lfm_status("conform check " + k, t.path / "err.txt") == lfm::kExitError);
  const std::string err = lfm::read_file(t.path / "err.txt");
  CHECK(err.find("made by lfm 9.9.9") != std::string::npos);
  CHECK(err.find("export the kit again") != std::string::npos);
}
