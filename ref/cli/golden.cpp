// lfm golden: regenerate golden/ from cases/, or check it (--check). See ref/golden/golden.h.
#include "raster/profile.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/golden/golden.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Exit statuses of lfm golden (every command's, command.h): 0 generated / identical, 1 --check
// found differences, 3 when a case cannot be processed or a folder cannot be read or written
// (1 would read as "differences"), 2 a usage error.

struct GoldenArgs {
  std::string out = "golden", cases, cases_dir = "cases";
  int threads = lfm::cli::default_threads();
  bool check = false, json = false;
};

int run_golden(const GoldenArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<lfm::GoldenCase> cases =
      lfm::select_cases(lfm::list_cases(a.cases_dir), a.cases);
  lfm::GoldenOptions o;
  o.threads = a.threads;
  o.progress = lfm::stderr_is_terminal();
  json j = {{"mode", a.check ? "check" : "generate"},
            {"out", a.out},
            {"threads", a.threads},
            {"method", lfm::kGoldenMethod},
            {"rank", lfm::kGoldenRank},
            {"profile", lfm::raster::profile_exact().name}};
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };

  if (!a.check) {
    const lfm::GoldenResult r = lfm::generate_golden(cases, a.out, o);
    if (a.json) {
      j["cases"] = lfm::golden_cases_json(r);
      j["kept"] = r.kept;
      j["files"] = r.files;
      j["bytes"] = r.bytes;
      j["seconds"] = seconds();
      std::cout << lfm::json_text(j) << "\n";
    } else {
      for (const auto& c : r.cases)
        std::printf("%s: %zu images (process %.1f s, render %.1f s)\n", c.name.c_str(),
                    c.images.size(), c.process_s, c.render_s);
      for (const auto& k : r.kept) std::printf("%s: kept as it was (not in --cases)\n", k.c_str());
      std::printf("wrote %s: %zu images, %.1f KiB, in %.1f s\n", a.out.c_str(), r.files,
                  r.bytes / 1024.0, seconds());
    }
    return lfm::cli::kExitOk;
  }

  const lfm::GoldenCheck check = lfm::check_golden(cases, a.out, !a.cases.empty(), o);
  const lfm::GoldenResult& r = check.regenerated;
  const std::vector<lfm::GoldenDifference>& diffs = check.differences;
  std::size_t images = 0;
  for (const auto& c : r.cases) images += c.images.size();
  if (a.json) {
    j["identical"] = diffs.empty();
    j["differences"] = lfm::golden_differences_json(diffs);
    j["cases"] = lfm::golden_cases_json(r);
    j["images"] = images;
    j["seconds"] = seconds();
    std::cout << lfm::json_text(j) << "\n";
  } else if (diffs.empty()) {
    std::printf("%s is identical to a fresh regeneration (%zu images of %zu cases) in %.1f s\n",
                a.out.c_str(), images, cases.size(), seconds());
  } else {
    for (const auto& x : diffs)
      std::printf("%-8s %s: %s\n", std::string(lfm::to_string(x.kind)).c_str(), x.path.c_str(),
                  x.detail.c_str());
    std::printf("%s differs from a fresh regeneration: %zu differences (regenerate with lfm golden "
                "--out %s if the change is intended)\n",
                a.out.c_str(), diffs.size(), a.out.c_str());
  }
  return diffs.empty() ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
}

const lfm::cli::Command golden_cmd{
    "", "golden",
    "regenerate golden/ from cases/ (svd K=3, exact profile), or --check it byte for byte "
    "(exit 0 identical, 1 differences, 3 error)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<GoldenArgs>();
      app.add_option("--out", a->out, "golden folder (written, or compared with --check)")->capture_default_str();
      app.add_flag("--check", a->check,
                   "regenerate into a temporary folder and compare with --out byte for byte");
      app.add_option("--cases", a->cases,
                     "comma-separated case names (default: every cases/*.json); generating keeps "
                     "the other case folders, checking compares only these");
      app.add_option("--cases-dir", a->cases_dir, "folder of case files")->capture_default_str();
      app.add_option("--threads", a->threads, "worker threads (the images do not depend on it)")
          ->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        try {
          return run_golden(*a);
        } catch (const lfm::cli::UsageError&) {
          throw;  // exit 2, as every command
        } catch (const std::exception& e) {
          std::fprintf(stderr, "lfm golden: error: %s\n", e.what());
          if (a->json) std::cout << lfm::json_text(json{{"error", e.what()}, {"exit_code", lfm::cli::kExitError}}) << "\n";
          return lfm::cli::kExitError;
        }
      };
    }};

}  // namespace
