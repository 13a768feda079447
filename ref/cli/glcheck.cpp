// lfm glcheck: raster/ against real OpenGL (README "OpenGL cross-check"), on deterministic
// random scenes (the work is ref/gl/cross_check.h; this file parses and prints), or on
// draw-list files (--draws, raster/draw_list_io.h), each compared exactly; --export-scene
// writes a random scene as a draw-list file.
#ifdef LFM_WITH_GL

#include "raster/draw_list_io.h"
#include "ref/cli/command.h"
#include "ref/gl/cross_check.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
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
  std::string profile = "exact";
  std::string executor = "fused";
  int threads = 0;
  bool json = false;
  std::string diff_dir;
  double min_identical = kDefaultMinIdentical;
  std::vector<std::string> draws;          // --draws: draw-list files
  std::string save_gl;                     // --save-gl: folder for DIR/<stem>.gl.png
  std::vector<std::string> export_scene;   // --export-scene N DIR
};

int parse_scene_count(const std::string& spec) {
  const std::string prefix = "random:";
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
    throw std::invalid_argument("--scenes '" + spec + "': expected random:N with N >= 1");
  return n;
}

nlohmann::json rgba(const std::array<std::uint8_t, 4>& c) { return {c[0], c[1], c[2], c[3]}; }

// The comparison figures, shared by the random-scene report and each --draws file.
void add_totals(nlohmann::json& j, const lfm::gl::SuiteComparison& t) {
  j["scenes"] = t.scenes;
  j["pixels"] = t.pixels;
  j["identical"] = t.identical;
  j["identical_fraction"] = t.identical_fraction();
  j["max_diff"] = t.max_diff;
  j["coverage_mismatch"] = t.coverage_mismatch;
  j["writes_mismatch"] = t.writes_mismatch;
  nlohmann::json hist = nlohmann::json::object();
  const auto h = t.histogram();
  for (std::size_t b = 0; b < h.size(); ++b) hist[lfm::gl::kDiffBucketNames[b]] = h[b];
  j["histogram"] = hist;
  j["p99"] = t.percentile(0.99);
  j["p999"] = t.percentile(0.999);
}

nlohmann::json failure_json(const lfm::gl::SceneFailure& f) {
  const auto& c = f.comparison;
  nlohmann::json e{{"index", f.index},
                   {"description", f.description},
                   {"pixels", c.pixels},
                   {"differing", c.differing()},
                   {"max_diff", c.max_diff},
                   {"coverage_mismatch", c.coverage_mismatch},
                   {"writes_mismatch", c.writes_mismatch}};
  if (c.has_first_diff)
    e["first"] = {{"x", c.first_diff.x},           {"y", c.first_diff.y},
                  {"ours", rgba(c.first_diff.a)},   {"gl", rgba(c.first_diff.b)},
                  {"ours_writes", c.first_diff.writes_a}, {"gl_writes", c.first_diff.writes_b}};
  return e;
}

void add_failures(nlohmann::json& j, const std::vector<lfm::gl::SceneFailure>& failures) {
  j["failing_scenes"] = failures.size();
  nlohmann::json list = nlohmann::json::array();
  for (const auto& f : failures) list.push_back(failure_json(f));
  j["failures"] = std::move(list);
}

void add_context(nlohmann::json& j, const Opts& o, const lfm::gl::GlSession& s) {
  j["driver"] = o.driver;
  j["renderer"] = s.renderer();
  j["gl_version"] = s.version();
  j["platform"] = s.platform();
  j["profile"] = o.profile;
  j["executor"] = o.executor;
}

nlohmann::json to_json(const Opts& o, const lfm::gl::GlSession& s,
                       const lfm::gl::CrossCheckReport& r, bool pass) {
  nlohmann::json j;
  add_totals(j, r.totals);
  add_context(j, o, s);
  j["seed"] = o.seed;
  j["first"] = o.first;
  j["min_identical"] = o.min_identical;
  j["pass"] = pass;
  add_failures(j, r.failures);
  return j;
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

void print_summary(const Opts& o, const lfm::gl::GlSession& s, const lfm::gl::CrossCheckReport& r,
                   bool pass) {
  const auto& t = r.totals;
  std::printf("glcheck: %lld scenes (seed %llu), raster profile %s (%s) vs %s [%s, %s]\n",
              static_cast<long long>(t.scenes), static_cast<unsigned long long>(o.seed),
              o.profile.c_str(), o.executor.c_str(), o.driver.c_str(), s.renderer().c_str(),
              s.platform().c_str());
  print_totals(t);
  print_failures(r.failures);
  std::printf("  %s: identical fraction %s %.6f\n", pass ? "PASS" : "FAIL", pass ? ">=" : "<",
              o.min_identical);
}

// ---- --draws: draw-list files, each compared exactly ---------------------------------------

struct FileCheck {
  std::string file, stem, description, gl_image;
  lfm::gl::ImageComparison comparison;
  lfm::gl::SuiteComparison totals;               // of this one file
  std::vector<lfm::gl::SceneFailure> failures;   // this file, when it is not identical
  bool identical() const { return failures.empty(); }
};

std::string describe(const lfm::raster::DrawList& l) {
  const auto& v = l.viewport;
  return std::to_string(l.width) + "x" + std::to_string(l.height) + " vp " + std::to_string(v.x) +
         "," + std::to_string(v.y) + " " + std::to_string(v.width) + "x" +
         std::to_string(v.height) + "; " + std::to_string(l.triangles.size()) + " triangles, " +
         std::to_string(l.textures.size()) + " textures, " + std::to_string(l.passes.size()) +
         " passes";
}

void create_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir + ": " + ec.message());
}

// Image names come from the file stems: two files with the same stem would overwrite each
// other's images, so they are refused before any work.
void check_stems(const std::vector<std::string>& files) {
  std::map<std::string, std::string> seen;
  for (const std::string& f : files) {
    const std::string stem = std::filesystem::path(f).stem().string();
    if (auto [it, fresh] = seen.emplace(stem, f); !fresh)
      throw std::invalid_argument("--draws: " + it->second + " and " + f + " have the same name " +
                                  stem + "; their images would collide (rename one)");
  }
}

std::vector<FileCheck> check_files(const Opts& o, lfm::gl::GlSession& session,
                                   const lfm::raster::Profile& profile,
                                   const lfm::raster::ExecuteOptions& execute) {
  namespace fs = std::filesystem;
  if (!o.save_gl.empty() || !o.diff_dir.empty()) check_stems(o.draws);
  if (!o.save_gl.empty()) create_folder(o.save_gl);
  std::vector<FileCheck> checks;
  for (std::size_t i = 0; i < o.draws.size(); ++i) {
    FileCheck fc;
    fc.file = o.draws[i];
    fc.stem = fs::path(fc.file).stem().string();
    const lfm::raster::DrawList list = lfm::raster::read_draw_list(fc.file);
    fc.description = describe(list);
    const lfm::raster::Framebuffer ours = lfm::raster::execute(list, profile, execute);
    const lfm::gl::GlImage theirs = session.render(list);
    const lfm::gl::ImageComparison c = lfm::gl::compare_images(lfm::gl::view(ours), lfm::gl::view(theirs));
    fc.comparison = c;
    fc.totals.add(c);
    if (c.differing() > 0 || c.writes_mismatch > 0) {
      fc.failures.push_back({static_cast<int>(i), fc.description, c});
      if (!o.diff_dir.empty()) {
        const fs::path dir = fs::path(o.diff_dir) / fc.stem;
        create_folder(dir.string());
        lfm::gl::write_png_rgb((dir / "ours.png").string(), ours.width, ours.height,
                               ours.color.data(), 4);
        lfm::gl::write_png_rgb((dir / "gl.png").string(), theirs.width, theirs.height,
                               theirs.color.data(), 4);
        const std::vector<std::uint8_t> mask = lfm::gl::diff_mask(lfm::gl::view(ours), lfm::gl::view(theirs));
        lfm::gl::write_png_rgb((dir / "diff.png").string(), theirs.width, theirs.height,
                               mask.data(), 3);
      }
    }
    if (!o.save_gl.empty()) {
      fc.gl_image = (fs::path(o.save_gl) / (fc.stem + ".gl.png")).string();
      lfm::gl::write_png_rgb(fc.gl_image, theirs.width, theirs.height, theirs.color.data(), 4);
    }
    checks.push_back(std::move(fc));
    if (lfm::cli::progress_enabled())
      std::fprintf(stderr, "\rglcheck: file %zu/%zu%s", i + 1, o.draws.size(),
                   i + 1 == o.draws.size() ? "\n" : "");
  }
  return checks;
}

nlohmann::json file_json(const FileCheck& fc) {
  nlohmann::json j;
  j["file"] = fc.file;
  j["description"] = fc.description;
  add_totals(j, fc.totals);
  j["pass"] = fc.identical();
  add_failures(j, fc.failures);
  if (!fc.gl_image.empty()) j["gl_image"] = fc.gl_image;
  return j;
}

int run_draws(const Opts& o, const lfm::raster::Profile& profile,
              const lfm::raster::ExecuteOptions& execute) {
  lfm::gl::GlSession session(lfm::gl::driver_by_name(o.driver));
  const std::vector<FileCheck> checks = check_files(o, session, profile, execute);
  lfm::gl::SuiteComparison all;
  std::vector<lfm::gl::SceneFailure> failures;  // index: the file's position in --draws
  for (const FileCheck& fc : checks) {
    all.add(fc.comparison);
    failures.insert(failures.end(), fc.failures.begin(), fc.failures.end());
  }
  const bool pass = failures.empty();
  if (o.json) {
    nlohmann::json j;
    add_totals(j, all);
    add_context(j, o, session);
    j["mode"] = "draws";
    j["pass"] = pass;
    add_failures(j, failures);
    for (std::size_t k = 0; k < failures.size(); ++k)
      j["failures"][k]["file"] = o.draws[static_cast<std::size_t>(failures[k].index)];
    nlohmann::json files = nlohmann::json::array();
    for (const FileCheck& fc : checks) files.push_back(file_json(fc));
    j["files"] = std::move(files);
    std::cout << j.dump(2) << "\n";
  } else {
    for (const FileCheck& fc : checks) {
      std::printf("glcheck: %s (%s), raster profile %s (%s) vs %s [%s, %s]\n", fc.file.c_str(),
                  fc.description.c_str(), o.profile.c_str(), o.executor.c_str(),
                  o.driver.c_str(), session.renderer().c_str(), session.platform().c_str());
      print_totals(fc.totals);
      if (!fc.gl_image.empty()) std::printf("  GL image           %s\n", fc.gl_image.c_str());
      std::printf("  %s", fc.identical() ? "IDENTICAL" : "DIFFERENT");
      print_first_diff(fc.comparison);
      std::printf("\n");
    }
    std::printf("glcheck: %zu files, %zu identical: %s\n", checks.size(),
                checks.size() - failures.size(), pass ? "PASS" : "FAIL");
  }
  return pass ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
}

// ---- --export-scene N DIR -------------------------------------------------------------------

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
    throw std::invalid_argument("--export-scene '" + n_text + "': expected a scene index >= 0");
  const std::string& dir = o.export_scene[1];
  create_folder(dir);
  char name[48];
  std::snprintf(name, sizeof name, "scene_%04d%s", index, lfm::raster::kDrawListExtension);
  const std::string path = (std::filesystem::path(dir) / name).string();
  const lfm::gl::RandomScene scene = lfm::gl::make_random_scene(o.seed, index);
  lfm::raster::write_draw_list(scene.list, path);
  if (o.json)
    std::cout << nlohmann::json{{"scene", index},
                                {"seed", o.seed},
                                {"description", scene.description},
                                {"file", path}}
                     .dump(2)
              << "\n";
  else
    std::printf("glcheck: scene %d (seed %llu, %s) -> %s\n", index,
                static_cast<unsigned long long>(o.seed), scene.description.c_str(), path.c_str());
  return lfm::cli::kExitOk;
}

const lfm::cli::Command reg{
    "", "glcheck",
    "compare raster/ with real OpenGL (OSMesa llvmpipe/softpipe, EGL) on random scenes or "
    "draw-list files",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Opts>();
      CLI::Option* scenes = app.add_option("--scenes", o->scenes, "scene set: random:N")->capture_default_str();
      CLI::Option* seed = app.add_option("--seed", o->seed, "random scene seed")->capture_default_str();
      CLI::Option* first = app.add_option("--first", o->first, "index of the first scene")->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      app.add_option("--driver", o->driver, "GL driver")
          ->check(CLI::IsMember({"llvmpipe", "softpipe", "egl"}))->capture_default_str();
      app.add_option("--profile", o->profile, "raster profile: exact, llvmpipe or softpipe, optionally NAME:field=value,... (see lfm profiles)")
          ->capture_default_str();
      app.add_option("--executor", o->executor, "raster executor")
          ->check(CLI::IsMember({"plain", "fused"}))->capture_default_str();
      app.add_option("--threads", o->threads, "raster threads (0: all cores)")
          ->capture_default_str()->check(CLI::NonNegativeNumber);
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
          ->delimiter(',')->check(CLI::ExistingFile);
      CLI::Option* save_gl = app.add_option("--save-gl", o->save_gl,
                     "with --draws: write each GL image as DIR/<file stem>.gl.png (RGB8, top row first)");
      CLI::Option* export_scene = app.add_option("--export-scene", o->export_scene,
                     "write random scene N (under --seed) as DIR/scene_NNNN.drawlist and exit")
          ->expected(2)->type_name("N DIR");
      draws->excludes(scenes)->excludes(seed)->excludes(first)->excludes(min_identical);
      save_gl->needs(draws);
      export_scene->excludes(draws)->excludes(scenes)->excludes(first)->excludes(min_identical);
      return [o] {
        if (!o->export_scene.empty()) return run_export(*o);
        const lfm::raster::Profile profile = lfm::raster::parse_profile(o->profile);
        lfm::raster::ExecuteOptions execute;
        execute.executor =
            o->executor == "plain" ? lfm::raster::Executor::plain : lfm::raster::Executor::fused;
        execute.threads = o->threads;
        if (!o->draws.empty()) return run_draws(*o, profile, execute);
        const int count = parse_scene_count(o->scenes);
        lfm::gl::GlSession session(lfm::gl::driver_by_name(o->driver));
        lfm::gl::CrossCheckOptions options;
        options.seed = o->seed;
        options.first = o->first;
        options.count = count;
        options.execute = execute;
        options.diff_dir = o->diff_dir;
        if (lfm::cli::progress_enabled())
          options.progress = [](int done, int total) {
            std::fprintf(stderr, "\rglcheck: scene %d/%d", done, total);
            if (done == total) std::fprintf(stderr, "\n");
          };
        const lfm::gl::CrossCheckReport report = lfm::gl::cross_check(session, profile, options);
        const bool pass = report.totals.identical_fraction() >= o->min_identical;
        if (o->json)
          std::cout << to_json(*o, session, report, pass).dump(2) << "\n";
        else
          print_summary(*o, session, report, pass);
        return pass ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
      };
    }};

}  // namespace

#endif  // LFM_WITH_GL
