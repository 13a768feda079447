// lfm glcheck: raster/ against real OpenGL on deterministic random scenes (README "OpenGL
// cross-check"). The work is tests/gl/cross_check.h; this file parses and prints.
#ifdef LFM_WITH_GL

#include "ref/cli/command.h"
#include "tests/gl/cross_check.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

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

nlohmann::json to_json(const Opts& o, const lfm::gl::GlSession& s,
                       const lfm::gl::CrossCheckReport& r, bool pass) {
  const auto& t = r.totals;
  nlohmann::json j;
  j["scenes"] = t.scenes;
  j["seed"] = o.seed;
  j["first"] = o.first;
  j["driver"] = o.driver;
  j["renderer"] = s.renderer();
  j["gl_version"] = s.version();
  j["platform"] = s.platform();
  j["profile"] = o.profile;
  j["executor"] = o.executor;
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
  j["min_identical"] = o.min_identical;
  j["pass"] = pass;
  j["failing_scenes"] = r.failures.size();
  nlohmann::json failures = nlohmann::json::array();
  for (const auto& f : r.failures) {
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
    failures.push_back(std::move(e));
  }
  j["failures"] = std::move(failures);
  return j;
}

void print_summary(const Opts& o, const lfm::gl::GlSession& s, const lfm::gl::CrossCheckReport& r,
                   bool pass) {
  const auto& t = r.totals;
  std::printf("glcheck: %lld scenes (seed %llu), raster profile %s (%s) vs %s [%s, %s]\n",
              static_cast<long long>(t.scenes), static_cast<unsigned long long>(o.seed),
              o.profile.c_str(), o.executor.c_str(), o.driver.c_str(), s.renderer().c_str(),
              s.platform().c_str());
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
  std::printf("\n  failing scenes     %zu\n", r.failures.size());
  constexpr std::size_t kListed = 20;
  for (std::size_t i = 0; i < r.failures.size() && i < kListed; ++i) {
    const auto& f = r.failures[i];
    const auto& c = f.comparison;
    std::printf("    scene %d: %lld of %lld differ, max %d, coverage %lld (%s)", f.index,
                static_cast<long long>(c.differing()), static_cast<long long>(c.pixels), c.max_diff,
                static_cast<long long>(c.coverage_mismatch), f.description.c_str());
    if (c.has_first_diff)
      std::printf("; first at %d,%d ours %d,%d,%d,%d gl %d,%d,%d,%d", c.first_diff.x,
                  c.first_diff.y, c.first_diff.a[0], c.first_diff.a[1], c.first_diff.a[2],
                  c.first_diff.a[3], c.first_diff.b[0], c.first_diff.b[1], c.first_diff.b[2],
                  c.first_diff.b[3]);
    std::printf("\n");
  }
  if (r.failures.size() > kListed) std::printf("    ... (--json lists all)\n");
  std::printf("  %s: identical fraction %s %.6f\n", pass ? "PASS" : "FAIL", pass ? ">=" : "<",
              o.min_identical);
}

const lfm::cli::Command reg{
    "", "glcheck", "compare raster/ with real OpenGL (OSMesa llvmpipe/softpipe, EGL) on random scenes",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Opts>();
      app.add_option("--scenes", o->scenes, "scene set: random:N")->capture_default_str();
      app.add_option("--seed", o->seed, "random scene seed")->capture_default_str();
      app.add_option("--first", o->first, "index of the first scene")->capture_default_str()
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
                     "write DIR/scene_NNNN/{ours,gl,diff}.png for each failing scene");
      app.add_option("--min-identical", o->min_identical,
                     "exit 0 only if identical_fraction reaches this")
          ->capture_default_str()->check(CLI::Range(0.0, 1.0));
      return [o] {
        const int count = parse_scene_count(o->scenes);
        const lfm::raster::Profile profile = lfm::raster::parse_profile(o->profile);
        lfm::gl::GlSession session(lfm::gl::driver_by_name(o->driver));
        lfm::gl::CrossCheckOptions options;
        options.seed = o->seed;
        options.first = o->first;
        options.count = count;
        options.execute.executor =
            o->executor == "plain" ? lfm::raster::Executor::plain : lfm::raster::Executor::fused;
        options.execute.threads = o->threads;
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
