// lfm glcheck: raster/ against real OpenGL (ref/gl/README.md), on deterministic
// random scenes (ref/gl/cross_check.h) or on draw-list files (--draws, ref/gl/draw_file_check.h),
// each compared exactly; --export-scene writes a random scene as a draw-list file. This file
// parses, checks and prints; the JSON is ref/gl/cross_check_json.h's.
#ifdef LFM_WITH_GL

#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/gl/cross_check.h"
#include "ref/gl/cross_check_json.h"
#include "ref/gl/draw_file_check.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

// The bar for the matching profiles (llvmpipe, softpipe): at most one covered pixel
// in ten thousand may differ.
constexpr double kDefaultMinIdentical = 0.9999;

struct Opts {
  std::string scenes = "random:300";
  std::uint64_t seed = 1;
  int first = 0;
  std::string driver = "llvmpipe";
  std::string profile;  // empty: the driver's own (gl::default_profile_for)
  std::string executor = "fused";
  int threads = 0;
  bool json = false;
  std::string diff_dir;
  double min_identical = kDefaultMinIdentical;
  std::vector<std::string> draws;          // --draws: draw-list files
  std::string save_gl;                     // --save-gl: folder for DIR/<stem>.gl.png
  std::vector<std::string> export_scene;   // --export-scene N DIR
};

// random:N (make_random_scene) or bc1:N (the same scenes with bc1 textures).
int parse_scene_count(const std::string& spec, bool& bc1) {
  bc1 = spec.rfind("bc1:", 0) == 0;
  const std::string prefix = bc1 ? "bc1:" : "random:";
  std::size_t used = 0;
  int n = -1;
  if (spec.rfind(prefix, 0) == 0) {
    try {
      n = std::stoi(spec.substr(prefix.size()), &used);
    } catch (const std::exception&) {
      n = -1;
    }
  }
  if (n < 1 || used != spec.size() - prefix.size())
    throw lfm::cli::UsageError("--scenes '" + spec + "': expected random:N or bc1:N with N >= 1");
  return n;
}

// The comparison figures as text, shared by both modes.
void print_totals(const lfm::gl::SuiteComparison& t) {
  std::printf("  covered pixels     %lld\n", static_cast<long long>(t.pixels));
  std::printf("  identical          %lld (%.6f)\n", static_cast<long long>(t.identical),
              t.identical_fraction());
  std::printf("  max diff           %d (p99 %d, p99.9 %d)\n", t.max_diff, t.percentile(0.99),
              t.percentile(0.999));
  std::printf("  coverage mismatch  %lld\n", static_cast<long long>(t.coverage_mismatch));
  std::printf("  writes mismatch    %lld\n", static_cast<long long>(t.writes_mismatch));
  std::printf("  max channel diff per pixel:");
  const auto h = t.histogram();
  for (std::size_t b = 0; b < h.size(); ++b)
    std::printf(" %s:%lld", lfm::gl::kDiffBucketNames[b], static_cast<long long>(h[b]));
  std::printf("\n");
}

void print_first_diff(const lfm::gl::ImageComparison& c) {
  if (c.has_first_diff)
    std::printf("; first at %d,%d ours %d,%d,%d,%d gl %d,%d,%d,%d", c.first_diff.x,
                c.first_diff.y, c.first_diff.a[0], c.first_diff.a[1], c.first_diff.a[2],
                c.first_diff.a[3], c.first_diff.b[0], c.first_diff.b[1], c.first_diff.b[2],
                c.first_diff.b[3]);
}

void print_failures(const std::vector<lfm::gl::SceneFailure>& failures) {
  std::printf("  failing scenes     %zu\n", failures.size());
  constexpr std::size_t kListed = 20;
  for (std::size_t i = 0; i < failures.size() && i < kListed; ++i) {
    const auto& f = failures[i];
    const auto& c = f.comparison;
    std::printf("    scene %d: %lld of %lld differ, max %d, coverage %lld (%s)", f.index,
                static_cast<long long>(c.differing()), static_cast<long long>(c.pixels), c.max_diff,
                static_cast<long long>(c.coverage_mismatch), f.description.c_str());
    print_first_diff(c);
    std::printf("\n");
  }
  if (failures.size() > kListed) std::printf("    ... (--json lists all)\n");
}

void print_summary(const Opts& o, const lfm::gl::CrossCheckContext& ctx, const lfm::gl::GlSession& s,
                   const lfm::gl::CrossCheckReport& r, bool pass) {
  const auto& t = r.totals;
  std::printf("glcheck: %lld scenes (seed %llu), raster profile %s (%s) vs %s [%s, %s, %s]\n",
              static_cast<long long>(t.scenes), static_cast<unsigned long long>(o.seed),
              ctx.profile.c_str(), ctx.executor.c_str(), ctx.driver.c_str(), s.renderer().c_str(),
              s.platform().c_str(), ctx.target.c_str());
  if (o.scenes.rfind("bc1:", 0) == 0)
    std::printf("  bc1 textures       decoded %s; the context %s GL_EXT_texture_compression_s3tc\n",
                lfm::raster::bc1_decode_name(lfm::raster::parse_profile(ctx.profile).bc1_decode),
                s.s3tc() ? "lists" : "does not list");
  print_totals(t);
  print_failures(r.failures);
  std::printf("  %s: identical fraction %s %.6f\n", pass ? "PASS" : "FAIL", pass ? ">=" : "<",
              o.min_identical);
}

void print_draws(const lfm::gl::CrossCheckContext& ctx, const lfm::gl::GlSession& session,
                 const std::vector<lfm::gl::DrawFileCheck>& checks) {
  for (const lfm::gl::DrawFileCheck& fc : checks) {
    std::printf("glcheck: %s (%s), raster profile %s (%s) vs %s [%s, %s]\n", fc.file.c_str(),
                fc.description.c_str(), ctx.profile.c_str(), ctx.executor.c_str(),
                ctx.driver.c_str(), session.renderer().c_str(), session.platform().c_str());
    print_totals(fc.totals);
    if (!fc.gl_image.empty()) std::printf("  GL image           %s\n", fc.gl_image.c_str());
    std::printf("  %s", fc.identical() ? "IDENTICAL" : "DIFFERENT");
    print_first_diff(fc.comparison);
    std::printf("\n");
  }
  const lfm::gl::DrawFilesSummary s = lfm::gl::summarize(checks);
  std::printf("glcheck: %zu files, %zu identical: %s\n", checks.size(),
              checks.size() - s.failures.size(), s.pass() ? "PASS" : "FAIL");
}

int run_export(const Opts& o) {
  const std::string& n_text = o.export_scene[0];
  int index = -1;
  std::size_t used = 0;
  try {
    index = std::stoi(n_text, &used);
  } catch (const std::exception&) {
    index = -1;
  }
  if (index < 0 || used != n_text.size())
    throw lfm::cli::UsageError("--export-scene '" + n_text + "': expected a scene index >= 0");
  const lfm::gl::ExportedScene e = lfm::gl::export_random_scene(o.seed, index, o.export_scene[1]);
  if (o.json)
    std::cout << lfm::json_text(lfm::gl::exported_scene_json(e), 2) << "\n";
  else
    std::printf("glcheck: scene %d (seed %llu, %s) -> %s\n", e.index,
                static_cast<unsigned long long>(e.seed), e.description.c_str(), e.file.c_str());
  return lfm::cli::kExitOk;
}

int run_check(const Opts& o) {
  // Options are checked before a GL worker starts.
  bool bc1 = false;
  const int count = o.draws.empty() ? parse_scene_count(o.scenes, bc1) : 0;
  if (!o.profile.empty())
    lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(o.profile); });
  for (const std::string& f : o.draws)  // a missing input is an error (exit 3), found before GL starts
    if (!std::filesystem::is_regular_file(f))
      throw std::runtime_error("--draws " + f + ": no such file (write one with lfm export-draws)");
  lfm::gl::GlSession session(lfm::gl::driver_by_name(o.driver));
  lfm::gl::CrossCheckContext ctx{
      o.driver, o.profile.empty() ? lfm::gl::default_profile_for(session) : o.profile, o.executor};
  const lfm::raster::Profile profile = lfm::raster::parse_profile(ctx.profile);
  // The GL colour buffer follows the profile: a half_float profile is an RGBA16F target.
  lfm::gl::GlVariant variant;
  variant.half_float_target = profile.blend == lfm::raster::BlendArithmetic::half_float;
  if (variant.half_float_target) ctx.target = "rgba16f";
  lfm::raster::ExecuteOptions execute;
  execute.executor = o.executor == "plain" ? lfm::raster::Executor::plain : lfm::raster::Executor::fused;
  execute.threads = o.threads;
  const bool draws = !o.draws.empty();
  lfm::Progress bar("glcheck", draws ? static_cast<long>(o.draws.size()) : count,
                    draws ? "files" : "scenes", lfm::stderr_is_terminal());
  const auto progress = [&bar](int done, int) { bar.update(done); };
  if (draws) {
    lfm::gl::DrawFileCheckOptions options;
    options.execute = execute;
    options.variant = variant;
    options.diff_dir = o.diff_dir;
    options.save_gl = o.save_gl;
    options.progress = progress;
    const std::vector<lfm::gl::DrawFileCheck> checks =
        lfm::gl::check_draw_files(session, profile, o.draws, options);
    if (o.json)
      std::cout << lfm::json_text(lfm::gl::draw_files_json(ctx, session, checks), 2) << "\n";
    else
      print_draws(ctx, session, checks);
    return lfm::gl::summarize(checks).pass() ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
  }
  lfm::gl::CrossCheckOptions options;
  options.seed = o.seed;
  options.first = o.first;
  options.count = count;
  options.bc1 = bc1;
  options.execute = execute;
  options.variant = variant;
  options.diff_dir = o.diff_dir;
  options.progress = progress;
  const lfm::gl::CrossCheckReport report = lfm::gl::cross_check(session, profile, options);
  const bool pass = report.totals.identical_fraction() >= o.min_identical;
  if (o.json)
    std::cout << lfm::json_text(lfm::gl::cross_check_json(ctx, session, options, report, o.min_identical, pass), 2)
              << "\n";
  else
    print_summary(o, ctx, session, report, pass);
  return pass ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
}

const lfm::cli::Command reg{
    "", "glcheck",
    "compare raster/ with real OpenGL (OSMesa llvmpipe/softpipe, EGL) on random scenes or "
    "draw-list files",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Opts>();
      CLI::Option* scenes = app.add_option("--scenes", o->scenes,
                     "scene set: random:N, or bc1:N (the same scenes with bc1 textures)")->capture_default_str();
      CLI::Option* seed = app.add_option("--seed", o->seed, "random scene seed")->capture_default_str();
      CLI::Option* first = app.add_option("--first", o->first, "index of the first scene")->capture_default_str()
          ->check(lfm::cli::integer_at_least(0));
      app.add_option("--driver", o->driver, "GL driver")
          ->check(CLI::IsMember({"llvmpipe", "softpipe", "egl"}))->capture_default_str();
      app.add_option("--profile", o->profile,
                     "raster profile: exact, llvmpipe, softpipe or wide, optionally NAME:field=value,... "
                     "(see lfm profiles); default: the driver's own (llvmpipe for llvmpipe, "
                     "softpipe for softpipe, for egl the one its GL_RENDERER names, else exact); "
                     "a profile with blend=half_float renders GL into an RGBA16F target");
      app.add_option("--executor", o->executor, "raster executor")
          ->check(CLI::IsMember({"plain", "fused"}))->capture_default_str();
      app.add_option("--threads", o->threads, "raster threads (0: all cores)")
          ->capture_default_str()->check(lfm::cli::kRasterThreadsCheck);
      app.add_flag("--json", o->json, "print one JSON object");
      app.add_option("--diff-dir", o->diff_dir,
                     "write DIR/scene_NNNN/{ours,gl,diff}.png for each failing scene "
                     "(with --draws: DIR/<file stem>/...)");
      CLI::Option* min_identical = app.add_option("--min-identical", o->min_identical,
                     "exit 0 only if identical_fraction reaches this")
          ->capture_default_str()->check(CLI::Range(0.0, 1.0));
      CLI::Option* draws = app.add_option("--draws", o->draws,
                     "draw-list files (FILE[,FILE...]) instead of random scenes; each must be "
                     "identical (colour and fragment counts) for exit 0")
          ->delimiter(',');  // a missing file: run_check, exit 3
      CLI::Option* save_gl = app.add_option("--save-gl", o->save_gl,
                     "with --draws: write each GL image as DIR/<file stem>.gl.png (RGB8, top row first)");
      CLI::Option* export_scene = app.add_option("--export-scene", o->export_scene,
                     "write random scene N (under --seed) as DIR/scene_NNNN.drawlist and exit")
          ->expected(2)->type_name("N DIR");
      draws->excludes(scenes)->excludes(seed)->excludes(first)->excludes(min_identical);
      save_gl->needs(draws);
      export_scene->excludes(draws)->excludes(scenes)->excludes(first)->excludes(min_identical);
      return [o] { return o->export_scene.empty() ? run_check(*o) : run_export(*o); };
    }};

}  // namespace

#endif  // LFM_WITH_GL
