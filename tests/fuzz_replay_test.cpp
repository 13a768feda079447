// The fuzz targets' replay (ref/fuzz/README.md): every target's program, built in this build
// with the replay main, runs its LLVMFuzzerTestOneInput over the committed corpus and over the
// regression inputs of its fixed findings; none may abort. The corpus stays small, and every
// target of the table has a program, a corpus and a row in the README's table.
#include "ref/conform/conform_kit.h"
#include "ref/fuzz/fuzz_targets.h"
#include "temp_dir.h"

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <new>
#include <stdexcept>
#include <regex>
#include <set>
#include <string>

namespace fs = std::filesystem;

namespace {

const fs::path kFuzzDir = fs::path(LFM_SOURCE_DIR) / "ref" / "fuzz";
// "Well under 2 MB" for the whole committed corpus and regressions (ref/fuzz/README.md).
constexpr std::uintmax_t kMaxCorpusBytes = std::uintmax_t{1} << 20;

std::size_t count_files(const fs::path& dir, std::uintmax_t* bytes = nullptr) {
  std::size_t n = 0;
  if (!fs::is_directory(dir)) return 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      ++n;
      if (bytes) *bytes += e.file_size();
    }
  return n;
}

struct Run {
  int status = -1;  // exit status, or 128 + signal
  std::string output;
};

Run run(const std::string& command) {
  TempDir dir("fuzz_replay");
  const fs::path log = dir.path / "log";
  const int rc = std::system((command + " > '" + log.string() + "' 2>&1").c_str());
  Run r;
  r.output = slurp(log);
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
  return r;
}

// `p` in single quotes for the shell (the test's own paths hold no quote).
std::string quoted(const fs::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

fs::path program(const lfm::fuzz::Target& t) { return fs::path(LFM_BINARY_DIR) / ("lfm_fuzz_" + std::string(t.name)); }

}  // namespace

TEST_CASE("every fuzz target replays its corpus and its regressions without a finding") {
  for (const lfm::fuzz::Target& t : lfm::fuzz::targets()) {
    const fs::path corpus = kFuzzDir / "corpus" / t.name, regressions = kFuzzDir / "regressions" / t.name;
    const std::size_t files = count_files(corpus) + count_files(regressions);
    INFO("target " << std::string(t.name));
    REQUIRE(fs::is_regular_file(program(t)));
    CHECK(count_files(corpus) >= 1);
    std::string command = quoted(program(t));
    for (const fs::path& dir : {corpus, regressions})
      if (count_files(dir) > 0) (command += ' ') += quoted(dir);
    const Run r = run(command);
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.find("replayed " + std::to_string(files) + " inputs") != std::string::npos);
  }
}

TEST_CASE("the committed corpus and regressions stay well under 2 MB, and every folder is a target's") {
  std::set<std::string> names;
  for (const lfm::fuzz::Target& t : lfm::fuzz::targets()) names.insert(t.name);
  std::uintmax_t bytes = 0;
  for (const char* part : {"corpus", "regressions"}) {
    count_files(kFuzzDir / part, &bytes);
    if (!fs::is_directory(kFuzzDir / part)) continue;  // regressions/: none while no finding was fixed
    for (const auto& e : fs::directory_iterator(kFuzzDir / part)) {
      INFO(e.path());
      CHECK(names.count(e.path().filename().string()) == 1);
    }
  }
  INFO(bytes << " bytes");
  CHECK(bytes < kMaxCorpusBytes);
}

TEST_CASE("the README's table has a row for every target, and its figures for each") {
  const std::string readme = slurp(kFuzzDir / "README.md");
  for (const lfm::fuzz::Target& t : lfm::fuzz::targets()) {
    INFO("target " << std::string(t.name));
    // | `name` | runs | corpus files | bytes | findings fixed |
    CHECK(std::regex_search(readme, std::regex("\\n\\| `" + std::string(t.name) + "` \\| [0-9,]+ \\|")));
  }
}

TEST_CASE("the replay program: usage error 2, a missing path or an empty folder 3") {
  const lfm::fuzz::Target& t = lfm::fuzz::targets().front();
  CHECK(run(quoted(program(t))).status == 2);
  CHECK(run(quoted(program(t)) + " /nonexistent/lfm-fuzz-input").status == 3);
  TempDir empty("fuzz_empty");
  CHECK(run(quoted(program(t)) + " " + quoted(empty.path)).status == 3);
}

TEST_CASE("the targets' check: a refusal names the file, anything else thrown is a finding") {
  using lfm::fuzz::read_or_refuse;
  CHECK(read_or_refuse("in.off", [] {}));
  CHECK_FALSE(read_or_refuse("in.off", [] { throw std::runtime_error("/tmp/x/in.off: line 2: bad"); }));
  CHECK_THROWS_AS(read_or_refuse("in.off", [] { throw std::runtime_error("line 2: bad"); }), std::logic_error);
  CHECK_THROWS_AS(read_or_refuse("in.off", [] { throw std::bad_alloc(); }), std::bad_alloc);
  CHECK_THROWS_AS(read_or_refuse("in.off", [] { throw std::out_of_range("at()"); }), std::out_of_range);
  CHECK(lfm::fuzz::find_target("calibration") != nullptr);
  CHECK(lfm::fuzz::find_target("no-such-target") == nullptr);
}

TEST_CASE("the parser targets refuse damaged inputs without a finding, and read valid ones") {
  const auto feed = [](const char* name, const std::string& bytes) {
    const lfm::fuzz::Target* t = lfm::fuzz::find_target(name);
    REQUIRE(t != nullptr);
    t->run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  };
  CHECK_NOTHROW(feed("mesh_off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  CHECK_NOTHROW(feed("mesh_off", "OFF\n-1 1 0\n"));
  CHECK_NOTHROW(feed("mesh_ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list int int vertex_indices\nend_header\n-1\n"));
  CHECK_NOTHROW(feed("calibration", "lfm-calibration 1\ncamera a.png\nsize 0 1\n"));
  CHECK_NOTHROW(feed("bundle_manifest", "{\"format\": \"lfm-bundle\", \"version\": 1}"));
  CHECK_NOTHROW(feed("kit_manifest", "[]"));
}

TEST_CASE("a kit manifest whose format is not a string is refused by field (a fuzz finding: nlohmann's type_error escaped)") {
  const std::string bytes = slurp(kFuzzDir / "regressions" / "kit_manifest" / "format-not-a-string.json");
  const lfm::fuzz::Target* t = lfm::fuzz::find_target("kit_manifest");
  REQUIRE(t != nullptr);
  CHECK_NOTHROW(t->run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  TempDir d("kit_format");
  spit(d.path / lfm::kKitManifestFile, bytes);
  const std::string expected = (d.path / lfm::kKitManifestFile).string() + ": format: expected \"lfm-conformance-kit\"";
  CHECK_THROWS_WITH_AS(lfm::read_kit(d.path), doctest::Contains(expected.c_str()), std::runtime_error);
}
