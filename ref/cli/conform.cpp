// lfm conform export | check | run: the conformance kit (ref/conform/conform_kit.h), checking an
// implementation against it (conform_check.h, conform_report.h) and rendering it with this
// project's own implementations (conform_run.h; OpenGL through ref/gl's worker).
// Exit statuses (conform_check.h kConformExit*): 0 pass / done, 1 warnings only, 2 a test
// failed, 3 tests missing, 4 error (kit, files, driver), 5 usage. So that every usage error
// exits 5, each subcommand takes its arguments unparsed and parses them with its own
// CLI::App, as `lfm verify` does.
#include "ref/base/framebuffer_image.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/conform/conform_check.h"
#include "ref/conform/conform_kit.h"
#include "ref/conform/conform_report.h"
#include "ref/conform/conform_run.h"
#include "ref/conform/conform_webgl.h"
#include "raster/atomic_file.h"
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

struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

int all_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// Registers `name` under the conform group: `add` declares the options on the command's own
// App, `body` runs once they parsed.
lfm::cli::Command::Setup parsed_command(std::string name, std::string description,
                                        std::function<void(CLI::App&)> add, std::function<int()> body) {
  return [name, description, add, body](CLI::App& sub) -> lfm::cli::Command::Action {
    sub.prefix_command();
    sub.set_help_flag();
    auto app = std::make_shared<CLI::App>(description, "lfm conform " + name);
    add(*app);
    return [&sub, app, name, body] {
      std::vector<std::string> args = sub.remaining_for_passthrough();
      try {
        app->parse(args);
      } catch (const CLI::CallForHelp& e) {
        app->exit(e);
        return lfm::kConformExitPass;
      } catch (const CLI::ParseError& e) {
        app->exit(e);
        return lfm::kConformExitUsage;
      }
      try {
        return body();
      } catch (const UsageError& e) {
        std::fprintf(stderr, "lfm conform %s: usage error: %s\nRun with --help for more information.\n",
                     name.c_str(), e.what());
        return lfm::kConformExitUsage;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "lfm conform %s: error: %s\n", name.c_str(), e.what());
        return lfm::kConformExitError;
      }
    };
  };
}

lfm::Kit kit_or_usage(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": no such kit folder (make one with lfm conform export --out " + dir + ")");
  return lfm::read_kit(dir);
}

// ---- export ----------------------------------------------------------------------------

struct ExportArgs {
  std::string out, cases, cases_dir = "cases";
  int threads = all_threads();
  bool json = false;
};
ExportArgs export_args;

const lfm::cli::Command export_cmd{
    "conform", "export",
    "write the conformance kit: every golden case's bundle, cameras, expected images (exact, "
    "llvmpipe, softpipe, wide) and tolerances (exit 0 done, 4 error, 5 usage)",
    parsed_command(
        "export",
        "Write the conformance kit KIT for an outside renderer: every case of --cases-dir "
        "processed as golden/ is (svd, K = 3), its bundle, every golden camera with full "
        "parameters, the expected images under each profile and the tolerance each test uses. "
        "Deterministic. Exit status: 0 done, 4 error, 5 usage error.",
        [](CLI::App& app) {
          ExportArgs& a = export_args;
          app.add_option("--out", a.out, "kit folder to write (replaced whole if it is a kit)")->required();
          app.add_option("--cases", a.cases, "comma-separated case names (default: every case)");
          app.add_option("--cases-dir", a.cases_dir, "folder of case files")->capture_default_str();
          app.add_option("--threads", a.threads, "worker threads (the files do not depend on it)")
              ->check(lfm::cli::kThreadsCheck);
          app.add_flag("--json", a.json, "print one JSON object");
        },
        [] {
          const ExportArgs& a = export_args;
          const auto t0 = std::chrono::steady_clock::now();
          const auto cases = lfm::select_cases(lfm::list_cases(a.cases_dir), a.cases);
          lfm::KitExportOptions o;
          o.threads = a.threads;
          o.progress = lfm::stderr_is_terminal();
          const lfm::KitExportResult r = lfm::export_kit(cases, a.out, o);
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (a.json) {
            json cj = json::array();
            for (const auto& c : r.cases)
              cj.push_back({{"name", c.name}, {"tests", c.tests}, {"process_s", c.process_s}, {"render_s", c.render_s}});
            std::cout << json{{"out", a.out}, {"cases", cj}, {"tests", r.tests}, {"files", r.files},
                              {"bytes", r.bytes}, {"seconds", s}}.dump()
                      << "\n";
          } else {
            for (const auto& c : r.cases)
              std::printf("%s: %zu tests (process %.1f s, render %.1f s)\n", c.name.c_str(), c.tests,
                          c.process_s, c.render_s);
            std::printf("wrote %s: %zu tests, %zu files, %.1f KiB, in %.1f s\n", a.out.c_str(), r.tests,
                        r.files, r.bytes / 1024.0, s);
          }
          return lfm::kConformExitPass;
        })};

// ---- check -----------------------------------------------------------------------------

struct CheckArgs {
  std::string kit, profile = "exact", actual, out, cases;
  bool no_reports = false, json = false;
  int threads = all_threads();
  int subpixel_bits = 0;
};
CheckArgs check_args;

const lfm::cli::Command check_cmd{
    "conform", "check",
    "check KIT/actual/CASE/CAMERA.* against the kit with lfm verify's comparators: dEQP-style "
    "summary, diff images, JUnit XML, HTML (exit 0 pass, 1 warn, 2 fail, 3 missing, 4 error, 5 usage)",
    parsed_command(
        "check",
        "Check the images an implementation wrote into KIT/actual/CASE/CAMERA.<ext> against the "
        "kit's expected images under --profile (exact, wide: lfm verify --tolerance auto; llvmpipe, "
        "softpipe: identical). Exit status: 0 every test passed, 1 warnings only, 2 a test "
        "failed, 3 tests missing (none failed), 4 error, 5 usage error.",
        [](CLI::App& app) {
          CheckArgs& a = check_args;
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
        },
        [] {
          const CheckArgs& a = check_args;
          if (a.subpixel_bits != 0 && a.subpixel_bits < lfm::kMinSubpixelBits)
            throw UsageError("--subpixel-bits must be at least " + std::to_string(lfm::kMinSubpixelBits) +
                             " (OpenGL ES 3.0 and Vulkan require 4), got " + std::to_string(a.subpixel_bits));
          const auto& profiles = lfm::kit_profiles();
          if (std::find(profiles.begin(), profiles.end(), a.profile) == profiles.end())
            throw UsageError("--profile must be " + lfm::kit_profiles_text() + ", got '" + a.profile + "'");
          const lfm::Kit kit = kit_or_usage(a.kit);
          lfm::KitCheckOptions o;
          o.profile = a.profile;
          o.actual = a.actual;
          o.out = a.out;
          o.cases = a.cases;
          o.reports = !a.no_reports;
          o.threads = a.threads;
          o.subpixel_bits = a.subpixel_bits;
          const lfm::KitCheckReport rep = lfm::check_kit(kit, o);
          if (o.reports) lfm::write_kit_reports(kit, rep);
          if (a.json)
            std::cout << lfm::kit_report_json(rep).dump() << "\n";
          else
            std::cout << lfm::kit_summary(rep)
                      << (o.reports ? "reports: " + (rep.out / "report.html").string() + ", " +
                                          (rep.out / "junit.xml").string() + "\n"
                                    : std::string());
          return rep.exit_code;
        })};

// ---- run -------------------------------------------------------------------------------

struct RunArgs {
  std::string kit, driver, profile = "exact", fault = "none", variant = "none", actual, cases;
  int threads = all_threads();
  bool json = false;
};
RunArgs run_args;

const lfm::cli::Command run_cmd{
    "conform", "run",
    "render the kit with this project's implementations into KIT/actual: --driver reference "
    "(raster/ under --profile), llvmpipe|softpipe|egl (OpenGL) or webgl (the lfm view page in "
    "headless Chromium); --fault, --variant break it on purpose",
    parsed_command(
        "run",
        "Render every test of KIT into KIT/actual/CASE/CAMERA.png with --driver: reference (our "
        "rasterizer under --profile), or OpenGL through the GL worker (llvmpipe, softpipe: OSMesa; "
        "egl: a GPU, else Mesa surfaceless), or webgl: the WebGL2 viewer of lfm view in headless "
        "Chromium. --fault (lfm render's list) and --variant (README \"Writing your own "
        "renderer\") render a deliberately broken implementation. Writes the run report "
        "ACTUAL/implementation.json (webgl: the browser's renderer and SUBPIXEL_BITS). Exit "
        "status: 0 done, 4 error (no such driver, unreadable kit, no browser), 5 usage error.",
        [](CLI::App& app) {
          RunArgs& a = run_args;
          app.add_option("KIT", a.kit, "kit folder (lfm conform export)")->required();
          app.add_option("--driver", a.driver, "reference, llvmpipe, softpipe, egl or webgl")->required();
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
        },
        [] {
          const RunArgs& a = run_args;
          lfm::KitRunOptions o;
          const bool webgl = a.driver == "webgl";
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
            throw UsageError("--driver must be reference, llvmpipe, softpipe, egl or webgl, got '" + a.driver + "'");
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
          const lfm::Kit kit = kit_or_usage(a.kit);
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
          // The run report, also the implementation's declaration for conform check (replaced by
          // every run, so that a webgl run's subpixel_bits never outlives it).
          fs::create_directories(actual);
          lfm::write_file_atomic(actual / lfm::kKitImplementationFile, info.dump(1) + "\n");
          if (a.json) {
            std::cout << info.dump() << "\n";
          } else {
            for (const std::string& s : r.skipped) std::printf("skipped %s\n", s.c_str());
            std::printf("rendered %zu images with %s%s into %s in %.1f s\n", r.images, a.driver.c_str(),
                        info.contains("renderer") ? (" (" + info["renderer"].get<std::string>() + ")").c_str() : "",
                        actual.string().c_str(), r.seconds);
          }
          return lfm::kConformExitPass;
        })};

}  // namespace
