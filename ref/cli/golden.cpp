// lfm golden: regenerate golden/ from cases/, or check it (--check). See ref/tools/golden.h.
#include "raster/profile.h"
#include "ref/cli/command.h"
#include "ref/tools/golden.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Exit statuses of lfm golden: 0 generated / identical, 1 --check found differences, and
// kExitGoldenError when a case cannot be processed or a folder cannot be read or written
// (1 would read as "differences").
constexpr int kExitGoldenError = 3;

struct GoldenArgs {
  std::string out = "golden", cases, cases_dir = "cases";
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool check = false, json = false;
};

json cases_json(const lfm::GoldenResult& r) {
  json cases = json::array();
  for (const auto& c : r.cases) {
    json images = json::array();
    for (const auto& im : c.images)
      images.push_back({{"file", im.file},
                        {"camera", im.camera.name},
                        {"kind", lfm::to_string(im.camera.kind)},
                        {"width", im.width},
                        {"height", im.height},
                        {"bytes", im.bytes},
                        {"sha256", im.sha256}});
    cases.push_back({{"name", c.name}, {"process_s", c.process_s}, {"render_s", c.render_s},
                     {"images", images}});
  }
  return cases;
}

int run_golden(const GoldenArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<lfm::GoldenCase> cases =
      lfm::select_cases(lfm::list_cases(a.cases_dir), a.cases);
  lfm::GoldenOptions o;
  o.threads = a.threads;
  o.progress = lfm::cli::progress_enabled();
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
      j["cases"] = cases_json(r);
      j["kept"] = r.kept;
      j["files"] = r.files;
      j["bytes"] = r.bytes;
      j["seconds"] = seconds();
      std::cout << j.dump() << "\n";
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

  if (!fs::is_directory(a.out))
    throw std::runtime_error(a.out + ": no such golden folder (generate it with lfm golden --out " +
                             a.out + ")");
  const fs::path tmp = fs::temp_directory_path() / ("lfm-golden-check-" + std::to_string(::getpid()));
  std::vector<lfm::GoldenDifference> diffs;
  lfm::GoldenResult r;
  try {
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    r = lfm::generate_golden(cases, tmp / "golden", o);
    std::vector<std::string> only;
    if (!a.cases.empty())
      for (const auto& c : cases) only.push_back(c.name);
    diffs = lfm::compare_golden(tmp / "golden", a.out, only);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  std::size_t images = 0;
  for (const auto& c : r.cases) images += c.images.size();
  if (a.json) {
    json d = json::array();
    for (const auto& x : diffs)
      d.push_back({{"path", x.path}, {"kind", lfm::to_string(x.kind)}, {"detail", x.detail}});
    j["identical"] = diffs.empty();
    j["differences"] = d;
    j["cases"] = cases_json(r);
    j["images"] = images;
    j["seconds"] = seconds();
    std::cout << j.dump() << "\n";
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
          ->check(CLI::PositiveNumber);
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        try {
          return run_golden(*a);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "lfm golden: error: %s\n", e.what());
          if (a->json) std::cout << json{{"error", e.what()}, {"exit_code", kExitGoldenError}}.dump() << "\n";
          return kExitGoldenError;
        }
      };
    }};

}  // namespace
