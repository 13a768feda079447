// Nothing lost, nothing let in (issue 30, findings 1, 3, 4, 5, 7, 8, 9): lfm replaces an
// output folder only when it is absent, empty or lfm's (raster/atomic_file.h, the output
// rule); a name read from a file stays inside its folder (ref/base/files.h path_inside, the
// path rule); lfm view reads a bundle through render's validating reader; a folder's name is
// escaped where a page writes it; a second run into one --out refuses; an interrupt leaves no
// temporary behind. Every case that could lose or reach a file keeps a canary file outside
// the output and checks it byte for byte. The tests run build/lfm, as a user does.
#include "raster/atomic_file.h"
#include "ref/base/escape.h"
#include "ref/base/files.h"
#include "ref/conform/conform_report.h"
#include "ref/conform/viewer.h"

#include <doctest/doctest.h>

#include "temp_dir.h"
#include "temporaries.h"
#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// LFM_TEST_EXE runs the scenarios against another lfm (an older build, to see them fail there).
const std::string kExe = std::getenv("LFM_TEST_EXE") ? std::getenv("LFM_TEST_EXE") : LFM_EXE;
const std::string kSource = LFM_SOURCE_DIR;

struct Run {
  int status = -1;  // exit status; -1 when ended by a signal (then `signal` says which)
  int signal = 0;
  std::string out, err;
};

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

// Starts `lfm ARGS...` (no shell: names with newlines and quotes arrive as they are) in `cwd`
// with `env` added, stdout and stderr into files of `t`; returns its pid.
pid_t start(const TempDir& t, const std::vector<std::string>& args, const fs::path& cwd,
            const std::map<std::string, std::string>& env = {}) {
  const std::string out = t.file("stdout.txt"), err = t.file("stderr.txt");
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(120);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(121);
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kExe.c_str()));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(kExe.c_str(), argv.data());
    ::_exit(122);
  }
  return pid;
}

Run finish(const TempDir& t, pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  Run r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  r.out = slurp(t.path / "stdout.txt");
  r.err = slurp(t.path / "stderr.txt");
  return r;
}

Run run_lfm(const TempDir& t, const std::vector<std::string>& args, const fs::path& cwd = {}) {
  return finish(t, start(t, args, cwd.empty() ? t.path : cwd));
}

// Waits (at most 120 s) until `ready` holds.
template <typename F>
bool wait_for(F&& ready) {
  for (int i = 0; i < 12000; ++i) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Every file under `dir` with its bytes: a folder's whole state, to compare after a refusal.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[e.path().lexically_relative(dir).string()] = e.is_regular_file() ? slurp(e.path()) : "<folder>";
  return files;
}

// A folder of the user's: files at two depths, none of them lfm's.
void user_folder(const fs::path& dir) {
  fs::create_directories(dir / "sub");
  spit(dir / "important.txt", "the user's own words\n");
  spit(dir / "sub" / "deep.txt", "deeper\n");
}

// The single-triangle case with its mesh path made absolute, in `dir`.
fs::path triangle_case(const fs::path& dir) {
  json c = json::parse(lfm::read_file(kSource + "/cases/single-triangle.json"));
  c["mesh"] = kSource + "/cases/meshes/single-triangle.obj";
  fs::create_directories(dir);
  spit(dir / "single-triangle.json", c.dump(1));
  return dir / "single-triangle.json";
}

// One bundle and one kit of the single-triangle case, made once for every test here.
struct Fixture {
  TempDir t{"output_safety_fixture"};
  fs::path bundle, kit;
  Fixture() {
    const fs::path cases = t.path / "cases";
    const fs::path c = triangle_case(cases);
    bundle = t.path / "B";
    kit = t.path / "K";
    const Run p = run_lfm(t, {"process", c.string(), "--out", bundle.string(), "--threads", "2", "--no-float-atlases"});
    REQUIRE_MESSAGE(p.status == 0, p.err);
    const Run k = run_lfm(t, {"conform", "export", "--out", kit.string(), "--cases-dir", cases.string(), "--threads", "2"});
    REQUIRE_MESSAGE(k.status == 0, k.err);
    // KIT/actual: our renderer's images, so that a check of the kit passes.
    const Run a = run_lfm(t, {"conform", "run", kit.string(), "--driver", "reference", "--threads", "2"});
    REQUIRE_MESSAGE(a.status == 0, a.err);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

fs::path copy_of(const fs::path& from, const fs::path& to) {
  fs::copy(from, to, fs::copy_options::recursive);
  return to;
}

void edit_json(const fs::path& file, const std::function<void(json&)>& edit) {
  json j = json::parse(lfm::read_file(file));
  edit(j);
  spit(file, j.dump(1));
}

// conform's error status: 4 in its own scheme, 3 once issue 25's one scheme applies to it
// (the kit's actual images are all there, so 3 is never "missing" here).
bool conform_error(int status) { return status == 3 || status == 4; }

}  // namespace

// ---- finding 1: the output rule ---------------------------------------------------------

TEST_CASE("the output rule: a folder replaces a folder only when it is absent, empty or lfm's") {
  TempDir d("rule");
  const lfm::OutputFolderRule marked{"a test page", {}};
  const fs::path target = d.path / "page";
  user_folder(target);
  const auto before = snapshot(target);
  // A folder temporary without a rule never removes a non-empty folder.
  {
    lfm::Temporary t(target);
    fs::create_directories(t.path());
    CHECK_THROWS_WITH_AS(t.commit(), doctest::Contains("not empty"), std::runtime_error);
  }
  // With a marker rule: refused before anything is made, naming the folder and what to do.
  CHECK_THROWS_WITH_AS([&] { lfm::Temporary t(target, marked); }(),
                       doctest::Contains((target.string() + " is not a test page").c_str()), std::runtime_error);
  CHECK_THROWS_WITH_AS(lfm::check_output_folder(target, marked, false), doctest::Contains("left alone"),
                       std::runtime_error);
  CHECK(snapshot(target) == before);
  // Absent, then lfm's (the marker): written, then replaced whole.
  const fs::path mine = d.path / "mine";
  for (const char* text : {"first", "second"}) {
    lfm::Temporary t(mine, marked);
    spit(t.path() / "index.html", text);
    t.commit();
  }
  CHECK(slurp(mine / "index.html") == "second");
  CHECK(contains(slurp(mine / lfm::kOutputMarkerFile), "a test page"));
  // Another kind's marker is not this kind's folder.
  CHECK_FALSE(lfm::output_folder_problem(mine, {"another page", {}}).empty());
  // The current folder, or one above it, is never replaced.
  CHECK(contains(lfm::output_folder_problem(fs::current_path(), marked), "current folder"));
  CHECK(contains(lfm::output_folder_problem(fs::current_path().parent_path(), marked), "current folder"));
  for (const auto& e : fs::directory_iterator(d.path)) CHECK_FALSE(contains(e.path().string(), ".tmp."));
}

TEST_CASE("a view page or a report that lfm wrote before it wrote markers is still lfm's") {
  TempDir d("legacy");
  const fs::path page = d.path / "page", report = d.path / "report";
  fs::create_directories(page);
  spit(page / "index.html", "<!DOCTYPE html>");
  spit(page / "bundle.js", "// lfm view: the bundle B (manifest.json and its atlases), written by lfm view.\n");
  CHECK(lfm::output_folder_problem(page, lfm::viewer_folder_rule()).empty());
  fs::create_directories(report / "diff");
  spit(report / "junit.xml", "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"lfm conform\" tests=\"1\">");
  CHECK(lfm::output_folder_problem(report, lfm::kit_report_folder_rule()).empty());
  // Neither is the other, and a user's file makes either the user's.
  CHECK_FALSE(lfm::output_folder_problem(page, lfm::kit_report_folder_rule()).empty());
  CHECK_FALSE(lfm::output_folder_problem(report, lfm::viewer_folder_rule()).empty());
  spit(page / "notes.txt", "mine");
  CHECK(contains(lfm::output_folder_problem(page, lfm::viewer_folder_rule()), "notes.txt"));
}

TEST_CASE("lfm view --out and lfm conform check --out leave a folder lfm did not write as it was") {
  const Fixture& f = fixture();
  TempDir t("view_out");
  spit(t.path / "canary.txt", "canary\n");
  const fs::path user = t.path / "user";
  user_folder(user);
  const auto before = snapshot(user);

  Run r = run_lfm(t, {"view", f.bundle.string(), "--out", user.string()});
  CHECK(r.status == 3);
  CHECK(contains(r.err, user.string()));
  CHECK(contains(r.err, "left alone"));
  CHECK(snapshot(user) == before);

  r = run_lfm(t, {"conform", "check", f.kit.string(), "--out", user.string()});
  CHECK(conform_error(r.status));
  CHECK(contains(r.err + r.out, user.string()));
  CHECK(snapshot(user) == before);

  // The current folder given by its absolute path.
  const auto here = snapshot(user);
  r = run_lfm(t, {"view", f.bundle.string(), "--out", user.string()}, user);
  CHECK(r.status == 3);
  CHECK(snapshot(user) == here);
  CHECK(slurp(t.path / "canary.txt") == "canary\n");

  // What lfm wrote is replaced by the next run of the same command.
  const fs::path page = t.path / "page";
  REQUIRE(run_lfm(t, {"view", f.bundle.string(), "--out", page.string()}).status == 0);
  r = run_lfm(t, {"view", f.bundle.string(), "--out", page.string()});
  CHECK_MESSAGE(r.status == 0, r.err);
  CHECK(fs::exists(page / "index.html"));
  const fs::path reports = t.path / "reports";
  for (int i = 0; i < 2; ++i) {
    r = run_lfm(t, {"conform", "check", f.kit.string(), "--out", reports.string()});
    CHECK_FALSE(conform_error(r.status));
    CHECK(fs::exists(reports / "junit.xml"));
  }
  // A view page is not a report.
  r = run_lfm(t, {"conform", "check", f.kit.string(), "--out", page.string()});
  CHECK(conform_error(r.status));
  CHECK(fs::exists(page / "bundle.js"));
  CHECK(temporaries_under(t.path).empty());
}

// ---- findings 3 and 7: the path rule ----------------------------------------------------

TEST_CASE("the path rule: relative, no '..', no symbolic link out of the folder") {
  TempDir d("paths");
  const fs::path in = d.path / "in", out = d.path / "out";
  fs::create_directories(in / "sub");
  fs::create_directories(out);
  spit(out / "secret.txt", "secret");
  fs::create_directory_symlink(out, in / "link");
  fs::create_directory_symlink(in / "sub", in / "inner");
  CHECK(lfm::path_inside(in, "sub/a.png", "f") == in / "sub/a.png");
  CHECK(lfm::path_inside(in, "inner/new.png", "f") == in / "inner/new.png");  // a link inside stays inside
  for (const char* bad : {"", "/etc/passwd", "../out/secret.txt", "sub/../../out/secret.txt", "a//b", "./a"})
    CHECK_THROWS_WITH_AS(lfm::path_inside(in, bad, "M: field"), doctest::Contains("M: field"), std::runtime_error);
  CHECK_THROWS_WITH_AS(lfm::path_inside(in, "link/secret.txt", "M"), doctest::Contains("symbolic link"),
                       std::runtime_error);
  CHECK_THROWS_WITH_AS(lfm::path_inside(in, "link/new.png", "M"), doctest::Contains("symbolic link"),
                       std::runtime_error);
  CHECK(lfm::plain_name("cube"));
  for (const char* bad : {"", ".", "..", "a/b", "a\nb"}) CHECK_FALSE(lfm::plain_name(bad));
}

TEST_CASE("a kit's test names and files stay inside the kit: conform run and check write and read nothing outside") {
  const Fixture& f = fixture();
  TempDir t("kit_paths");
  const json manifest = json::parse(lfm::read_file(f.kit / "manifest.json"));
  const std::string camera = manifest["tests"][0]["camera"];
  // A case of "../../escape" would put actual/../../escape/CAMERA.png beside the kit.
  const fs::path escape = t.path / "escape";
  fs::create_directories(escape);
  spit(escape / (camera + ".png"), "canary\n");
  const fs::path k1 = copy_of(f.kit, t.path / "K1");
  edit_json(k1 / "manifest.json", [&](json& m) {
    m["tests"][0]["case"] = "../../escape";
    m["tests"][0]["name"] = "../../escape/" + camera;
  });
  Run r = run_lfm(t, {"conform", "run", k1.string(), "--driver", "reference"});
  CHECK(conform_error(r.status));
  CHECK(contains(r.err + r.out, "tests[0].case"));
  r = run_lfm(t, {"conform", "check", k1.string()});
  CHECK(conform_error(r.status));
  CHECK(slurp(escape / (camera + ".png")) == "canary\n");
  CHECK(std::distance(fs::directory_iterator(escape), fs::directory_iterator()) == 1);

  // Absolute bundle and expected paths are not read.
  const fs::path outside_bundle = copy_of(f.kit / "cases" / "single-triangle" / "bundle", t.path / "outside-bundle");
  const fs::path k2 = copy_of(f.kit, t.path / "K2");
  edit_json(k2 / "manifest.json", [&](json& m) { m["tests"][0]["bundle"] = outside_bundle.string(); });
  r = run_lfm(t, {"conform", "check", k2.string()});
  CHECK(conform_error(r.status));
  CHECK(contains(r.err + r.out, "tests[0].bundle"));
  const fs::path k3 = copy_of(f.kit, t.path / "K3");
  const std::string exact = manifest["tests"][0]["expected"]["exact"];
  fs::copy_file(f.kit / exact, t.path / "secret.png");
  edit_json(k3 / "manifest.json", [&](json& m) { m["tests"][0]["expected"]["exact"] = (t.path / "secret.png").string(); });
  r = run_lfm(t, {"conform", "check", k3.string()});
  CHECK(conform_error(r.status));
  CHECK(contains(r.err + r.out, "tests[0].expected.exact"));

  // actual/CASE as a link to another folder: conform run does not write through it.
  const fs::path k4 = copy_of(f.kit, t.path / "K4");
  const fs::path elsewhere = t.path / "elsewhere";
  fs::create_directories(elsewhere);
  spit(elsewhere / (camera + ".png"), "canary\n");
  const fs::path linked = k4 / "actual" / manifest["tests"][0]["case"].get<std::string>();
  fs::remove_all(linked);
  fs::create_directories(linked.parent_path());
  fs::create_directory_symlink(elsewhere, linked);
  r = run_lfm(t, {"conform", "run", k4.string(), "--driver", "reference"});
  CHECK(conform_error(r.status));
  CHECK(contains(r.err + r.out, "symbolic link"));
  CHECK(slurp(elsewhere / (camera + ".png")) == "canary\n");
}

TEST_CASE("lfm process does not write through BUNDLE/capture when it is a link out of the bundle") {
  TempDir t("capture_link");
  const fs::path c = triangle_case(t.path / "cases");
  const fs::path b = t.path / "B";
  REQUIRE(run_lfm(t, {"process", c.string(), "--out", b.string(), "--threads", "2", "--no-float-atlases"}).status == 0);
  const fs::path elsewhere = t.path / "elsewhere";
  fs::create_directories(elsewhere);
  spit(elsewhere / "calibration.txt", "canary\n");
  fs::remove_all(b / "capture");
  fs::create_directory_symlink(elsewhere, b / "capture");
  const Run r = run_lfm(t, {"process", c.string(), "--out", b.string(), "--threads", "2", "--no-float-atlases"});
  CHECK(r.status == 3);
  CHECK(contains(r.err, "symbolic link"));
  CHECK(snapshot(elsewhere) == std::map<std::string, std::string>{{"calibration.txt", "canary\n"}});
}

// ---- finding 4: one bundle reader ------------------------------------------------------

TEST_CASE("lfm view refuses what lfm render refuses and embeds nothing from outside the bundle") {
  const Fixture& f = fixture();
  TempDir t("view_reader");
  spit(t.path / "secret.txt", "SECRET-TOKEN\n");
  const json m = json::parse(lfm::read_file(f.bundle / "manifest.json"));
  const std::string atlas = m["terms"][0]["surface"]["pos"];
  struct Damage {
    const char* name;
    std::function<void(const fs::path&)> apply;
    const char* names;  // what the message must name
  };
  const std::vector<Damage> damages = {
      {"absolute atlas", [&](const fs::path& b) {
         edit_json(b / "manifest.json", [&](json& j) { j["terms"][0]["surface"]["pos"] = (t.path / "secret.txt").string(); });
       }, "terms[0].surface.pos"},
      {"atlas above the bundle", [&](const fs::path& b) {
         edit_json(b / "manifest.json", [&](json& j) { j["terms"][0]["surface"]["pos"] = "../secret.txt"; });
       }, "terms[0].surface.pos"},
      {"atlas linked out", [&](const fs::path& b) {
         fs::copy_file(b / atlas, t.path / "linked.png");
         fs::remove(b / atlas);
         fs::create_symlink(t.path / "linked.png", b / atlas);
       }, "symbolic link"},
      {"truncated atlas", [&](const fs::path& b) {
         const std::string bytes = slurp(b / atlas);
         spit(b / atlas, bytes.substr(0, bytes.size() / 2));
       }, atlas.c_str()},
      {"terms not an array", [&](const fs::path& b) {
         edit_json(b / "manifest.json", [&](json& j) { j["terms"] = "x"; });
       }, "terms"},
  };
  int n = 0;
  for (const Damage& d : damages) {
    INFO(d.name);
    const fs::path b = copy_of(f.bundle, t.path / ("B" + std::to_string(n)));
    d.apply(b);
    const fs::path page = t.path / ("page" + std::to_string(n++));
    const Run render = run_lfm(t, {"render", b.string(), "--camera", "straight", "--out", (t.path / "r.png").string()});
    CHECK(render.status == 3);
    const Run view = run_lfm(t, {"view", b.string(), "--out", page.string()});
    CHECK(view.status == 3);
    CHECK(contains(view.err, d.names));
    CHECK_FALSE(contains(view.err, "at() with string"));
    CHECK_FALSE(fs::exists(page));
  }
}

// ---- finding 5: escaping at the writer --------------------------------------------------

TEST_CASE("escaping at the writer: HTML text and JavaScript string literals") {
  CHECK(lfm::html_escape("<img src=x onerror=\"a('b')\">&\x01") ==
        "&lt;img src=x onerror=&quot;a(&#39;b&#39;)&quot;&gt;&amp; ");
  CHECK(lfm::js_string("a\"b\\c\nd</script>") == "\"a\\\"b\\\\c\\u000ad\\u003c/script\\u003e\"");
  CHECK(lfm::js_string("x\xe2\x80\xa8y\xe2\x80\xa9z") == "\"x\\u2028y\\u2029z\"");
  CHECK(lfm::js_string("caf\xc3\xa9 \xff") == "\"caf\xc3\xa9 \\ufffd\"");
}

TEST_CASE("a bundle folder's name cannot run as script in lfm view's page") {
  const Fixture& f = fixture();
  TempDir t("view_name");
  for (const std::string& name : {std::string("b\nwindow.PWNED=1;//"), std::string("b\xe2\x80\xa8window.PWNED=1;//")}) {
    const fs::path b = copy_of(f.bundle, t.path / name);
    const fs::path page = t.path / "page";
    const Run r = run_lfm(t, {"view", b.string(), "--out", page.string()});
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const std::string js = slurp(page / "bundle.js");
    const std::string first = js.substr(0, js.find('\n'));
    INFO(first);
    CHECK(contains(first, "window.PWNED"));  // the name is there, inside the comment's string
    CHECK_FALSE(contains(first, "\xe2\x80\xa8"));
    CHECK(js.compare(first.size() + 1, 18, "window.LFM_BUNDLE ") == 0);  // the next line is the data
    fs::remove_all(b);
  }
}

// ---- finding 8: one run per --out -------------------------------------------------------

TEST_CASE("a second run into an --out that another run is writing refuses and touches nothing") {
  TempDir t("lock");
  const fs::path c = triangle_case(t.path / "cases");
  const fs::path b = t.path / "B";
  int ready[2], go[2];
  REQUIRE(::pipe(ready) == 0);
  REQUIRE(::pipe(go) == 0);
  const pid_t holder = ::fork();
  REQUIRE(holder >= 0);
  if (holder == 0) {  // another lfm run, holding B's lock (raster/atomic_file.h)
    lfm::lock_output_folder(b);
    char x = 1;
    if (::write(ready[1], &x, 1) != 1) ::_exit(3);
    if (::read(go[0], &x, 1) < 0) ::_exit(3);
    ::_exit(0);
  }
  char x = 0;
  REQUIRE(::read(ready[0], &x, 1) == 1);
  const Run second = run_lfm(t, {"process", c.string(), "--out", b.string(), "--threads", "2"});
  CHECK(second.status == 3);
  CHECK(contains(second.err, "being written by another lfm run"));
  CHECK(contains(second.err, std::to_string(holder)));
  CHECK_FALSE(fs::exists(b));
  REQUIRE(::write(go[1], &x, 1) == 1);
  int status = 0;
  ::waitpid(holder, &status, 0);
  // The lock ends with its process: the next run works and leaves no lock behind.
  const Run third = run_lfm(t, {"process", c.string(), "--out", b.string(), "--threads", "2"});
  CHECK_MESSAGE(third.status == 0, third.err);
  CHECK(fs::exists(b / "manifest.json"));
  CHECK(temporaries_under(t.path).empty());
  for (int fd : {ready[0], ready[1], go[0], go[1]}) ::close(fd);
}

// ---- finding 9: temporaries of interrupted runs -----------------------------------------

TEST_CASE("lfm chart interrupted while gnuplot runs leaves no temporary, and gnuplot ends too") {
  TempDir t("chart_interrupt");
  const fs::path bin = t.path / "bin";
  fs::create_directories(bin);
  // A gnuplot that never finishes: it notes its pid, then sleeps in its place.
  spit(bin / "gnuplot", "#!/bin/sh\necho $$ > \"$LFM_TEST_STARTED.tmp\"\nmv \"$LFM_TEST_STARTED.tmp\" \"$LFM_TEST_STARTED\"\nexec sleep 120\n");
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  for (const int sig : {SIGINT, SIGTERM}) {
    INFO(sig);
    const fs::path dir = copy_of(kSource + "/cases/sweep/bunny-60", t.path / ("sweep" + std::to_string(sig)));
    const fs::path started = t.path / ("started" + std::to_string(sig));
    const pid_t pid = start(t, {"chart", dir.string()}, t.path,
                            {{"PATH", bin.string() + ":" + std::getenv("PATH")}, {"LFM_TEST_STARTED", started.string()}});
    REQUIRE(wait_for([&] { return fs::exists(started); }));
    const pid_t gnuplot = std::stoi(slurp(started));
    ::kill(pid, sig);
    const Run r = finish(t, pid);
    CHECK(r.signal == sig);
    CHECK(temporaries_under(dir).empty());
    CHECK(wait_for([&] { return ::kill(gnuplot, 0) != 0; }));
  }
}

TEST_CASE("lfm library interrupted leaves no TMPDIR/lfm-library-PID folder") {
  TempDir t("library_interrupt");
  const fs::path tmp = t.path / "tmp";
  fs::create_directories(tmp);
  for (const int sig : {SIGINT, SIGTERM}) {
    INFO(sig);
    const pid_t pid = start(t, {"library", "--meshes", kSource + "/cases/meshes", "--out",
                                (t.path / ("lib" + std::to_string(sig))).string(), "--threads", "1"},
                            t.path, {{"TMPDIR", tmp.string()}});
    const fs::path work = tmp / ("lfm-library-" + std::to_string(pid));
    REQUIRE(wait_for([&] { return fs::exists(work); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::kill(pid, sig);
    const Run r = finish(t, pid);
    REQUIRE(r.signal == sig);  // interrupted, not finished
    CHECK_FALSE(fs::exists(work));
    CHECK(fs::is_empty(tmp));
  }
}
