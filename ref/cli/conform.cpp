// lfm conform export | check | run: the conformance kit (ref/conform/conform_kit.h), checking an
// implementation against it (conform_check.h, conform_report.h) and rendering it with this
// project's own implementations (conform_run.h; OpenGL through ref/gl's worker).
// Exit status, as every command's (ref/base/exit_status.h): 0 done, or every test passed
// (warnings printed); 1 a test failed or is missing; 2 usage error; 3 error (kit, files,
// driver).
#include "ref/base/framebuffer_image.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/conform/conform_check.h"
#include "ref/conform/conform_command.h"
#include "ref/conform/conform_expect.h"
#include "ref/conform/conform_kit.h"
#include "ref/conform/conform_report.h"
#include "ref/conform/conform_run.h"
#include "ref/conform/conform_webgl.h"
#include "raster/atomic_file.h"
#include "ref/base/files.h"
#include "ref/golden/golden.h"
#ifdef LFM_WITH_GL
#include "ref/gl/gl_render.h"
#endif

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using lfm::cli::UsageError;

int all_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// A conform subcommand: `add` declares its options on `sub` (the long `help` goes under them),
// `body` runs once they parsed; main.cpp turns UsageError into exit 2 and any other error into
// exit 3, as for every command.
template <typename Args>
lfm::cli::Command::Setup conform_command(std::string help, std::function<void(CLI::App&, Args&)> add,
                                         std::function<int(const Args&)> body) {
  return [help, add, body](CLI::App& sub) -> lfm::cli::Command::Action {
    auto a = std::make_shared<Args>();
    add(sub, *a);
    sub.footer(help);
    return [a, body] { return body(*a); };
  };
}

lfm::Kit read_kit_folder(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": no such kit folder (make one with lfm conform export --out " + dir + ")");
  return lfm::read_kit(dir);
}

// ---- export ----------------------------------------------------------------------------

struct ExportArgs {
  std::string out, cases, cases_dir = "cases";
  std::vector<std::string> user_cases;
  int threads = all_threads();
  bool json = false;
};

const lfm::cli::Command export_cmd{
    "conform", "export",
    "write the conformance kit: every golden case's bundle, cameras, expected images (exact, "
    "llvmpipe, softpipe, wide) and tolerances (exit 0 done, 2 usage error, 3 error)",
    conform_command<ExportArgs>(
        "Write the conformance kit KIT for an outside renderer: every case of --cases-dir "
        "processed as golden/ is (svd, K = 3), its bundle, every golden camera with full "
        "parameters, the expected images under each profile and the tolerance each test uses. "
        "Deterministic. Exit status: 0 done, 2 usage error, 3 error.",
        [](CLI::App& app, ExportArgs& a) {
          app.add_option("--out", a.out, "kit folder to write (replaced whole if it is a kit)")->required();
          app.add_option("--cases", a.cases, "comma-separated case names (default: every case)");
          app.add_option("--cases-dir", a.cases_dir, "folder of case files")->capture_default_str();
          app.add_option("--case", a.user_cases,
                         "a case file of your own to add (repeatable): its mesh, material and "
                         "cameras, the mesh resolved from the case file's folder; the test names are "
                         "the file's name without .json");
          app.add_option("--threads", a.threads, "worker threads (the files do not depend on it)")
              ->check(lfm::cli::kThreadsCheck);
          app.add_flag("--json", a.json, "print one JSON object");
        },
        [](const ExportArgs& a) {
          const auto t0 = std::chrono::steady_clock::now();
          auto cases = lfm::select_cases(lfm::list_cases(a.cases_dir), a.cases);
          // The team's own cases, named by their files, after the project's (kit order).
          for (const std::string& f : a.user_cases) {
            const std::string name = fs::path(f).stem().string();
            if (fs::path(f).extension() != ".json" || !lfm::plain_name(name))
              throw UsageError("--case " + f + ": expected a case file NAME.json (NAME names the tests)");
            for (const lfm::GoldenCase& c : cases)
              if (c.name == name)
                throw UsageError("--case " + f + ": a case named '" + name + "' is already in the kit (" +
                                 c.file.string() + "): rename the file");
            if (!fs::is_regular_file(f)) throw std::runtime_error("--case " + f + ": no such file");
            cases.push_back({name, fs::path(f)});
          }
          lfm::KitExportOptions o;
          o.threads = a.threads;
          o.progress = lfm::stderr_is_terminal();
          const lfm::KitExportResult r = lfm::export_kit(cases, a.out, o);
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (a.json) {
            json cj = json::array();
            for (const auto& c : r.cases)
              cj.push_back({{"name", c.name}, {"tests", c.tests}, {"process_s", c.process_s}, {"render_s", c.render_s}});
            std::cout << lfm::json_text(json{{"out", a.out}, {"cases", cj}, {"tests", r.tests},
                                             {"files", r.files}, {"bytes", r.bytes}, {"seconds", s}})
                      << "\n";
          } else {
            for (const auto& c : r.cases)
              std::printf("%s: %zu tests (process %.1f s, render %.1f s)\n", c.name.c_str(), c.tests,
                          c.process_s, c.render_s);
            std::printf("wrote %s: %zu tests, %zu files, %.1f KiB, in %.1f s\n", a.out.c_str(), r.tests,
                        r.files, r.bytes / 1024.0, s);
          }
          return lfm::cli::kExitOk;
        })};

// ---- check -----------------------------------------------------------------------------

struct CheckArgs {
  std::string kit, profile = "exact", actual, out, cases;
  bool no_reports = false, json = false;
  int threads = all_threads();
  int subpixel_bits = 0;
  std::string baseline, flakes, write_baseline, shard;
  int rerun_failures = 0;
};

lfm::KitShard shard_option(const std::string& s) {
  if (s.empty()) return {};
  try {
    return lfm::parse_shard(s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

const lfm::cli::Command check_cmd{
    "conform", "check",
    "check KIT/actual/CASE/CAMERA.* against the kit with lfm verify's comparators: dEQP-style "
    "summary, diff images, JUnit XML, HTML; --baseline, --flakes, --shard as deqp-runner's (exit 0 "
    "nothing unexpected; 1 a test failed, crashed, timed out, is missing or passed unexpectedly; "
    "2 usage error; 3 error)",
    conform_command<CheckArgs>(
        "Check the images an implementation wrote into KIT/actual/CASE/CAMERA.<ext> against the "
        "kit's expected images under --profile (exact, wide: lfm verify --tolerance auto; llvmpipe, "
        "softpipe: identical). Results are deqp-runner's: Pass, Warn, Fail, Crash, Timeout, Missing, "
        "and with --baseline, --flakes, --rerun-failures also ExpectedFail, UnexpectedPass, Flake. "
        "Exit status: 0 nothing unexpected (warnings, ExpectedFail and Flake do not fail), 1 a "
        "result is Fail, Crash, Timeout, Missing or UnexpectedPass, 2 usage error, 3 error (the "
        "kit, a folder or a file given cannot be read or written).",
        [](CLI::App& app, CheckArgs& a) {
          app.add_option("KIT", a.kit, "kit folder (lfm conform export)")->required();
          app.add_option("--profile", a.profile, "expected images and rule: exact (any correct "
                                                 "implementation), llvmpipe or softpipe (that Mesa driver), "
                                                 "wide (an implementation with a half-float colour buffer)")
              ->capture_default_str();
          app.add_option("--actual", a.actual, "folder of the images to check (default KIT/actual)");
          app.add_option("--out", a.out, "reports folder, replaced whole (default KIT/results)");
          app.add_option("--cases", a.cases, "comma-separated cases or CASE/CAMERA tests (default: all)");
          app.add_flag("--no-reports", a.no_reports, "print the summary only, write no files");
          app.add_option("--threads", a.threads, "threads for the tolerance maps")->check(lfm::cli::kThreadsCheck);
          app.add_option("--subpixel-bits", a.subpixel_bits,
                         "the implementation's subpixel precision for the exact rule (default: what "
                         "ACTUAL/implementation.json declares, else 8; at least 4)");
          app.add_flag("--json", a.json, "print results.json's object instead of the summary");
          app.add_option("--baseline", a.baseline,
                         "known failures, one CASE/CAMERA,RESULT line each (deqp-runner's baseline: "
                         "Fail, Crash, Timeout, Missing): they report ExpectedFail, or UnexpectedPass "
                         "when they pass");
          app.add_option("--flakes", a.flakes, "regular expressions of flaky tests, one a line: a "
                                               "failing test that matches reports Flake");
          app.add_option("--rerun-failures", a.rerun_failures,
                         "rerun each unexpected failure up to N times with the run's --command; one "
                         "that passes on a rerun reports Flake")
              ->check(CLI::Range(0, 100));
          app.add_option("--write-baseline", a.write_baseline,
                         "write this check's failing tests as a baseline file (CASE/CAMERA,RESULT lines)");
          app.add_option("--shard", a.shard, "check only shard i of n (1 <= i <= n; the tests at "
                                             "kit positions k with k mod n = i - 1); lfm conform "
                                             "merge joins the shards' reports");
        },
        [](const CheckArgs& a) {
          const lfm::KitShard shard = shard_option(a.shard);
          if (a.subpixel_bits != 0 && a.subpixel_bits < lfm::kMinSubpixelBits)
            throw UsageError("--subpixel-bits must be at least " + std::to_string(lfm::kMinSubpixelBits) +
                             " (OpenGL ES 3.0 and Vulkan require 4), got " + std::to_string(a.subpixel_bits));
          const auto& profiles = lfm::kit_profiles();
          if (std::find(profiles.begin(), profiles.end(), a.profile) == profiles.end())
            throw UsageError("--profile must be " + lfm::kit_profiles_text() + ", got '" + a.profile + "'");
          const lfm::Kit kit = read_kit_folder(a.kit);
          lfm::KitCheckOptions o;
          o.profile = a.profile;
          o.actual = a.actual;
          o.out = a.out;
          o.cases = a.cases;
          o.reports = !a.no_reports;
          o.threads = a.threads;
          o.subpixel_bits = a.subpixel_bits;
          o.shard = shard;
          if (!a.baseline.empty()) {
            o.baseline = lfm::read_baseline(a.baseline);
            for (const auto& [test, r] : o.baseline)
              if (std::none_of(kit.tests.begin(), kit.tests.end(), [&](const lfm::KitTest& t) { return t.name == test; }))
                throw std::runtime_error(a.baseline + ": " + test + " is not a test of the kit " + a.kit +
                                         " (remove its line, or check the kit it was written for)");
          }
          if (!a.flakes.empty()) o.flakes = lfm::read_flakes(a.flakes);
          const fs::path actual = a.actual.empty() ? fs::path(a.kit) / lfm::kKitActualDir : fs::path(a.actual);
          if (a.rerun_failures > 0) o.rerun = lfm::command_rerun(kit, actual, o, a.rerun_failures);
          const lfm::KitCheckReport rep = lfm::check_kit(kit, o);
          if (!a.write_baseline.empty()) {
            std::vector<std::pair<std::string, lfm::KitResult>> raw;
            for (const lfm::KitTestResult& r : rep.results)
              if (r.result != lfm::KitResult::flake) raw.emplace_back(r.test->name, r.raw);
            lfm::write_file_atomic(a.write_baseline, lfm::baseline_text(raw));
          }
          if (o.reports) lfm::write_kit_reports(kit, rep);
          if (a.json)
            std::cout << lfm::json_text(lfm::kit_report_json(rep)) << "\n";
          else
            std::cout << lfm::kit_summary(rep)
                      << (o.reports ? "reports: " + (rep.out / "report.html").string() + ", " +
                                          (rep.out / "junit.xml").string() + "\n"
                                    : std::string());
          // Warnings pass (exit 0) but are said on stderr too, which a script's log keeps.
          if (rep.warned)
            std::fprintf(stderr, "lfm conform check: warning: %d of %zu tests warn (a few pixels within "
                         "twice their threshold): warnings do not fail\n", rep.warned, rep.results.size());
          return rep.exit_code;
        })};

// ---- run -------------------------------------------------------------------------------

struct RunArgs {
  std::string kit, driver, profile = "exact", fault = "none", variant = "none", actual, cases;
  int threads = all_threads();
  bool json = false;
  std::string command, shard;
  int jobs = all_threads();
  double timeout_s = lfm::kDefaultTestTimeoutS;
};

const lfm::cli::Command run_cmd{
    "conform", "run",
    "render the kit with this project's implementations into KIT/actual: --driver reference "
    "(raster/ under --profile), llvmpipe|softpipe|egl (OpenGL) or webgl (the lfm view page in "
    "headless Chromium), or command (any program per test: --command, --jobs, --timeout); "
    "--fault, --variant break it on purpose",
    conform_command<RunArgs>(
        "Render every test of KIT into KIT/actual/CASE/CAMERA.png with --driver: reference (our "
        "rasterizer under --profile), or OpenGL through the GL worker (llvmpipe, softpipe: OSMesa; "
        "egl: a GPU, else Mesa surfaceless), or webgl: the WebGL2 viewer of lfm view in headless "
        "Chromium; or command: --command's program once per test, --jobs at a time, each killed "
        "after --timeout seconds, its results (Crash, Timeout, Fail for a wrong size) in "
        "ACTUAL/run.json and its stdout and stderr in ACTUAL/logs/. --fault (lfm render's list) and --variant (ref/conform/SPEC.md "
        "\"Mistakes the kit catches\") render a deliberately broken implementation. Writes the run report "
        "ACTUAL/implementation.json (webgl: the browser's renderer and SUBPIXEL_BITS). Exit "
        "status: 0 done, 2 usage error, 3 error (an unreadable kit, no OpenGL, no browser).",
        [](CLI::App& app, RunArgs& a) {
          app.add_option("KIT", a.kit, "kit folder (lfm conform export)")->required();
          app.add_option("--driver", a.driver, "reference, llvmpipe, softpipe, egl, webgl, or command "
                                               "(your program, --command)")->required();
          app.add_option("--profile", a.profile,
                         "the reference driver's profile: exact, llvmpipe, softpipe or wide")
              ->capture_default_str();
          app.add_option("--fault", a.fault, "render a seeded fault (lfm render --fault's names)")->capture_default_str();
          app.add_option("--variant", a.variant,
                         "render a departure from the spec: float-matrices, double-matrix, "
                         "float-view-coords, depth-pass-no-color, and (GL drivers) "
                         "window-framebuffer, rgb-scale-on-unit0, half-float-target; webgl: rgb-scale-on-unit0, "
                         "drop-subtract, mirror-view-map, one-view-resolution, half-float-target")
              ->capture_default_str();
          app.add_option("--actual", a.actual, "folder to write into (default KIT/actual)");
          app.add_option("--cases", a.cases, "comma-separated cases or CASE/CAMERA tests (default: all)");
          app.add_option("--threads", a.threads, "threads of the reference driver")->check(lfm::cli::kThreadsCheck);
          app.add_flag("--json", a.json, "print one JSON object");
          app.add_option("--command", a.command,
                         "--driver command: the program to run per test and its arguments, split once "
                         "(blanks; '...', \"...\" and \\ quote; no shell), with {kit} {bundle} "
                         "{cameras_json} {camera_json} {out} {width} {height} {case} {camera} {test} "
                         "replaced (ref/conform/README.md)");
          app.add_option("--jobs", a.jobs, "--driver command: tests run at a time")->check(lfm::cli::kThreadsCheck);
          app.add_option("--timeout", a.timeout_s, "--driver command: seconds a test may run before its "
                                                   "process group is killed (Timeout)")
              ->check(CLI::Range(0.001, lfm::kMaxTestTimeoutS))
              ->capture_default_str();
          app.add_option("--shard", a.shard, "render only shard i of n (1 <= i <= n; the tests at kit "
                                             "positions k with k mod n = i - 1)");
        },
        [](const RunArgs& a) {
          lfm::KitRunOptions o;
          o.shard = shard_option(a.shard);
          const bool command = a.driver == "command";
          if (command != !a.command.empty())
            throw UsageError(command ? "--driver command needs --command 'PROGRAM ARGS...'"
                                     : "--command is --driver command's");
          if (command) {
            if (a.fault != "none" || a.variant != "none" || a.profile != "exact")
              throw UsageError("--driver command runs your program: --fault, --variant and --profile are lfm's drivers'");
            std::vector<std::string> argv;
            try {
              argv = lfm::split_command_template(a.command);
            } catch (const std::invalid_argument& e) {
              throw UsageError(e.what());
            }
            const lfm::Kit kit = read_kit_folder(a.kit);
            lfm::KitCommandOptions co;
            co.argv = argv;
            co.actual = a.actual;
            co.cases = a.cases;
            co.shard = o.shard;
            co.jobs = a.jobs;
            co.timeout_s = a.timeout_s;
            co.progress = lfm::stderr_is_terminal();
            const fs::path actual = a.actual.empty() ? fs::path(a.kit) / lfm::kKitActualDir : fs::path(a.actual);
            fs::create_directories(actual);
            const lfm::KitCommandRun r = lfm::run_kit_command(kit, co);
            json counts = json::object();
            std::size_t images = 0;
            for (const lfm::KitCommandTest& t : r.tests) {
              const std::string n = lfm::result_name(t.record.result);
              counts[n] = counts.value(n, 0) + 1;
              images += t.record.result == lfm::KitResult::pass || t.record.result == lfm::KitResult::fail;
            }
            const json info = {{"format", lfm::kKitActualFormat}, {"version", lfm::kKitVersion},
                               {"lfm_version", lfm::kLfmVersion}, {"driver", "command"},
                               {"command", a.command}, {"command_argv", argv}, {"jobs", a.jobs},
                               {"timeout_s", a.timeout_s}, {"shard", o.shard.text()}, {"cases", a.cases},
                               {"tests", r.tests.size()}, {"images", images}, {"results", counts},
                               {"actual", actual.string()}, {"seconds", r.seconds}};
            lfm::write_file_atomic(actual / lfm::kKitImplementationFile, lfm::json_text(info, 1) + "\n");
            if (a.json) {
              std::cout << lfm::json_text(info) << "\n";
            } else {
              for (const lfm::KitCommandTest& t : r.tests)
                if (t.record.result != lfm::KitResult::pass)
                  std::printf("%s: %s (%s)\n", t.name.c_str(), lfm::result_name(t.record.result), t.record.detail.c_str());
              std::printf("ran %s for %zu tests (%s) into %s in %.1f s; lfm conform check %s judges the images\n",
                          argv[0].c_str(), r.tests.size(), lfm::json_text(counts).c_str(), actual.string().c_str(),
                          r.seconds, a.kit.c_str());
            }
            return lfm::cli::kExitOk;
          }
          const bool webgl = a.driver == "webgl";
          if (webgl && !o.shard.all()) throw UsageError("--shard: the webgl driver renders whole cases");
          try {
            o.fault = lfm::parse_fault(a.fault);
            if (!webgl) o.variant = lfm::parse_variant(a.variant);  // the page has its own list
          } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
          }
          if (webgl) {
            const auto& vs = lfm::viewer_variants();
            if (a.variant != "none" && std::find(vs.begin(), vs.end(), a.variant) == vs.end()) {
              std::string names;
              for (const std::string& v : vs) names += (names.empty() ? "" : ", ") + v;
              throw UsageError("--driver webgl: the viewer page has no variant '" + a.variant + "' (" + names + ")");
            }
            if (o.fault != lfm::RenderFault::none)
              throw UsageError("--driver webgl: the page renders the bundle itself, --fault needs the draw list");
            if (a.profile != "exact") throw UsageError("--profile is the reference driver's; webgl is itself");
          }
          if (o.fault != lfm::RenderFault::none && o.variant != lfm::KitVariant::none)
            throw UsageError("--fault and --variant exclude each other");
          const bool gl = a.driver != "reference" && !webgl;
          if (a.driver != "reference" && a.driver != "llvmpipe" && a.driver != "softpipe" && a.driver != "egl" && !webgl)
            throw UsageError("--driver must be reference, llvmpipe, softpipe, egl, webgl or command, got '" + a.driver + "'");
          if (!gl && lfm::variant_needs_gl(o.variant))
            throw UsageError("--variant " + a.variant + " changes GL state: give a GL --driver");
          if (gl && a.profile != "exact")
            throw UsageError("--profile is the reference driver's; a GL driver is itself");
          const lfm::raster::Profile* profile = nullptr;
          if (!gl) {
            try {
              profile = &lfm::raster::profile_by_name(a.profile);
            } catch (const std::exception& e) {
              throw UsageError(e.what());
            }
          }
          const lfm::Kit kit = read_kit_folder(a.kit);
          o.actual = a.actual;
          o.cases = a.cases;
          o.progress = lfm::stderr_is_terminal();
          json info = {{"driver", a.driver}, {"fault", a.fault}, {"variant", a.variant}};
          lfm::KitRunResult r;
          if (webgl) {
            const lfm::KitWebglRun w = lfm::run_kit_webgl(kit, o, a.variant);
            r = w.run;
            info["renderer"] = w.webgl.renderer;
            info["webgl"] = lfm::webgl_info_json(w.webgl);
            info["subpixel_bits"] = w.webgl.subpixel_bits;  // the declaration conform check reads
          } else if (!gl) {
            info["profile"] = a.profile;
            r = lfm::run_kit(kit, o, lfm::reference_renderer(*profile, a.threads));
          } else {
#ifdef LFM_WITH_GL
            lfm::gl::GlSession session(lfm::gl::driver_by_name(a.driver));
            lfm::gl::GlVariant v;
            v.window_framebuffer = o.variant == lfm::KitVariant::window_framebuffer;
            v.rgb_scale_on_unit0 = o.variant == lfm::KitVariant::rgb_scale_on_unit0;
            v.half_float_target = o.variant == lfm::KitVariant::half_float_target;
            info["renderer"] = session.renderer();
            info["gl_version"] = session.version();
            info["platform"] = session.platform();
            r = lfm::run_kit(kit, o, [&](const lfm::raster::DrawList& list) {
              const lfm::gl::GlImage img = session.render(list, v);
              return lfm::bottom_up_rgba_to_image(img.width, img.height, img.color.data(), true);
            });
#else
            throw std::runtime_error("this lfm was built without OpenGL (LFM_WITH_GL off): use --driver reference");
#endif
          }
          const fs::path actual = a.actual.empty() ? fs::path(a.kit) / lfm::kKitActualDir : fs::path(a.actual);
          info["images"] = r.images;
          info["skipped"] = r.skipped;
          info["actual"] = actual.string();
          info["seconds"] = r.seconds;
          info["format"] = lfm::kKitActualFormat;
          info["version"] = lfm::kKitVersion;
          info["lfm_version"] = lfm::kLfmVersion;
          info["shard"] = o.shard.text();
          // A command run's crash records are not this run's.
          std::error_code ec;
          fs::remove(actual / lfm::kKitRunFile, ec);
          // The run report, also the implementation's declaration for conform check (replaced by
          // every run, so that a webgl run's subpixel_bits never outlives it).
          fs::create_directories(actual);
          lfm::write_file_atomic(actual / lfm::kKitImplementationFile, lfm::json_text(info, 1) + "\n");
          if (a.json) {
            std::cout << lfm::json_text(info) << "\n";
          } else {
            for (const std::string& s : r.skipped) std::printf("skipped %s\n", s.c_str());
            std::printf("rendered %zu images with %s%s into %s in %.1f s\n", r.images, a.driver.c_str(),
                        info.contains("renderer") ? (" (" + info["renderer"].get<std::string>() + ")").c_str() : "",
                        actual.string().c_str(), r.seconds);
          }
          return lfm::cli::kExitOk;
        })};

// ---- merge -----------------------------------------------------------------------------

struct MergeArgs {
  std::string kit, out;
  std::vector<std::string> shards;
  bool json = false;
};

const lfm::cli::Command merge_cmd{
    "conform", "merge",
    "merge the reports of conform check --shard 1/n ... n/n into one report, equal to a single "
    "check's (exit 0 nothing unexpected; 1 a result is unexpected; 2 usage error; 3 error)",
    conform_command<MergeArgs>(
        "Merge the report folders of every shard of one conform check (--shard i/n, each its "
        "own --out) into the report of the whole run: results.json, junit.xml, report.html, the "
        "diff and actual images, in kit order, byte for byte what one check of every test "
        "writes. Exit status: 0 nothing unexpected, 1 a result is Fail, Crash, Timeout, Missing "
        "or UnexpectedPass, 2 usage error, 3 error (a shard missing or given twice, reports of "
        "different checks).",
        [](CLI::App& app, MergeArgs& a) {
          app.add_option("KIT", a.kit, "kit folder the shards checked")->required();
          app.add_option("SHARD", a.shards, "the shards' report folders (conform check --out)")->required();
          app.add_option("--out", a.out, "merged reports folder, replaced whole")->required();
          app.add_flag("--json", a.json, "print results.json's object instead of the summary");
        },
        [](const MergeArgs& a) {
          const lfm::Kit kit = read_kit_folder(a.kit);
          std::vector<fs::path> dirs(a.shards.begin(), a.shards.end());
          lfm::check_output_folder(a.out, lfm::kit_report_folder_rule());
          const lfm::KitCheckReport rep = lfm::merge_kit_reports(kit, dirs, a.out);
          lfm::write_kit_reports(kit, rep);
          if (a.json)
            std::cout << lfm::json_text(lfm::kit_report_json(rep)) << "\n";
          else
            std::cout << lfm::kit_summary(rep) << "reports: " << (rep.out / "report.html").string() << ", "
                      << (rep.out / "junit.xml").string() << "\n";
          return rep.exit_code;
        })};

}  // namespace
