// The CI side of `lfm conform check`, in deqp-runner's conventions (gitlab.freedesktop.org
// anholt/deqp-runner, its README and src/runner_results.rs), which GPU teams already run
// next to dEQP and piglit:
//   results   Pass, Warn, Fail, Crash, Timeout, Missing (what a test did), and, once the
//             expectations are applied, ExpectedFail, UnexpectedPass, Flake;
//   baseline  a CSV file of `test,result` lines (deqp-runner's --baseline, its failures.csv):
//             the tests known to fail, with how; a third field (deqp-runner's results.csv
//             duration) is allowed and ignored; blank lines and lines starting with '#' skipped;
//   flakes    a file of regular expressions, one a line (ECMAScript, matched anywhere in the
//             test name, as deqp-runner's --flakes with Rust's Regex::is_match);
//   shards    `--shard i/n` (1 <= i <= n): the tests at 0-based kit positions k with
//             k mod n == i - 1, deqp-runner's `--fraction n --fraction-start i`;
//   exit      1 when any result is unexpected (Fail, Crash, Timeout, Missing, UnexpectedPass),
//             else 0 (ref/cli/README.md "Exit statuses": a verdict of 1 is "the answer is no").
// Readers are limits-first and name the file and line of anything they refuse.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

enum class KitResult : std::uint8_t {
  pass, warn, fail, crash, timeout, missing,  // what the test did
  expected_fail, unexpected_pass, flake,      // after the baseline, the flakes and the reruns
};
// deqp-runner's spelling: "Pass", "Warn", "Fail", "Crash", "Timeout", "Missing",
// "ExpectedFail", "UnexpectedPass", "Flake".
const char* result_name(KitResult r);
// The result of that spelling; nullopt for any other text.
std::optional<KitResult> parse_result_name(std::string_view s);
// Whether a raw result (what the test did) is a failure: fail, crash, timeout, missing.
bool result_fails(KitResult r);
// Whether a final result makes the check fail: fail, crash, timeout, missing, unexpected_pass.
bool result_unexpected(KitResult r);

// Limits of the files a CI hands in (read before anything is allocated for their content).
inline constexpr std::uintmax_t kMaxExpectationFileBytes = 16u << 20;
inline constexpr std::size_t kMaxExpectationLine = 4096;

// A baseline: test name -> the failing result it is known to give.
using KitBaseline = std::map<std::string, KitResult>;

// Reads a baseline file. Throws std::runtime_error "FILE:LINE: ..." for a line that is not
// `test,result[,anything]`, a result that is not a failing one (Fail, Crash, Timeout,
// Missing), a test listed twice, or a file over the limits.
KitBaseline read_baseline(const std::filesystem::path& file);
// The baseline text of a run: one `test,result` line per test whose raw result fails, in the
// order given (Flake tests are left out: they belong in a flakes file).
std::string baseline_text(const std::vector<std::pair<std::string, KitResult>>& raw_results);

struct KitFlake {
  std::string pattern;
  std::regex regex;
};
// Reads a flakes file. Throws "FILE:LINE: ..." for a pattern that is not a valid regular
// expression or a file over the limits.
std::vector<KitFlake> read_flakes(const std::filesystem::path& file);
bool matches_flake(const std::vector<KitFlake>& flakes, const std::string& test);

// What the expectations make of a raw result: in the baseline and failing -> ExpectedFail, in
// the baseline and passing -> UnexpectedPass unless the test matches a flake (a flaky test
// that passes is not news); not in the baseline, failing and matching a flake -> Flake; else
// the raw result. `passed_on_rerun`: a rerun of the failing test passed -> Flake.
KitResult apply_expectations(KitResult raw, bool in_baseline, bool is_flake, bool passed_on_rerun);

struct KitShard {
  int index = 1, count = 1;  // 1-based; 1/1 is every test
  bool all() const { return count == 1; }
  bool holds(std::size_t position) const {
    return static_cast<int>(position % static_cast<std::size_t>(count)) == index - 1;
  }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
};
inline constexpr int kMaxShards = 10000;
// "i/n" with 1 <= i <= n <= kMaxShards; throws std::invalid_argument saying what is wrong.
KitShard parse_shard(std::string_view s);

// What `lfm conform run --driver command` recorded per test (conform_command.h), in
// ACTUAL/run.json {"format": kKitRunFormat, "version": 1, "tests": {NAME: {"result", "detail",
// "seconds"}}}; conform check reads it for the tests that crashed or timed out.
inline constexpr const char* kKitRunFile = "run.json";
inline constexpr const char* kKitRunFormat = "lfm-conformance-run";
inline constexpr int kKitRunVersion = 1;
inline constexpr const char* kKitLogsDir = "logs";  // ACTUAL/logs/CASE/CAMERA.{stdout,stderr,camera.json}
struct KitRunRecord {
  KitResult result = KitResult::pass;  // pass (an image to judge), fail (wrong size), crash, timeout
  std::string detail;                  // "exit status 3", "signal 11 (Segmentation fault)", ...
  double seconds = 0;
};
// ACTUAL/run.json's records (empty when there is none). Throws std::runtime_error naming the
// file and field when it is not one conform run wrote, or one of another version.
std::map<std::string, KitRunRecord> read_run_records(const std::filesystem::path& actual);
// ACTUAL/run.json's text with `records` put in (replacing those tests' entries, keeping the
// others: shards may share a folder).
std::string run_records_text(const std::filesystem::path& actual, const std::map<std::string, KitRunRecord>& records);

}  // namespace lfm
