#include "ref/conform/conform_expect.h"

#include "ref/base/files.h"
#include "ref/base/json_text.h"

#include <nlohmann/json.hpp>

#include <array>
#include <charconv>
#include <set>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

constexpr std::array<std::pair<KitResult, const char*>, 9> kResultNames = {{
    {KitResult::pass, "Pass"},
    {KitResult::warn, "Warn"},
    {KitResult::fail, "Fail"},
    {KitResult::crash, "Crash"},
    {KitResult::timeout, "Timeout"},
    {KitResult::missing, "Missing"},
    {KitResult::expected_fail, "ExpectedFail"},
    {KitResult::unexpected_pass, "UnexpectedPass"},
    {KitResult::flake, "Flake"},
}};

// The lines of a CI's file, limits first: the size before the read, each line's length.
// Calls `line(number, text)` for every line that is not blank and not a '#' comment, the
// text without surrounding spaces and without a '\r' (files edited on Windows).
template <typename F>
void for_each_line(const fs::path& file, const char* what, F&& line) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot read the " + what + " file (" + ec.message() + ")");
  if (size > kMaxExpectationFileBytes)
    throw std::runtime_error(file.string() + ": " + std::to_string(size) + " bytes, over the " +
                             std::to_string(kMaxExpectationFileBytes) + "-byte limit of a " + what + " file");
  const std::string text = read_file(file);
  std::size_t at = 0;
  for (int number = 1; at < text.size(); ++number) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string_view s(text.data() + at, end - at);
    at = end + 1;
    if (s.size() > kMaxExpectationLine)
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": a line over " +
                               std::to_string(kMaxExpectationLine) + " characters");
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    if (s.empty() || s.front() == '#') continue;
    line(number, s);
  }
}

}  // namespace

const char* result_name(KitResult r) {
  for (const auto& [k, n] : kResultNames)
    if (k == r) return n;
  return "Fail";
}

std::optional<KitResult> parse_result_name(std::string_view s) {
  for (const auto& [k, n] : kResultNames)
    if (s == n) return k;
  return std::nullopt;
}

bool result_fails(KitResult r) {
  return r == KitResult::fail || r == KitResult::crash || r == KitResult::timeout || r == KitResult::missing;
}

bool result_unexpected(KitResult r) { return result_fails(r) || r == KitResult::unexpected_pass; }

KitBaseline read_baseline(const fs::path& file) {
  KitBaseline b;
  for_each_line(file, "baseline", [&](int number, std::string_view s) {
    const std::string where = file.string() + ":" + std::to_string(number) + ": ";
    const std::size_t comma = s.find(',');
    if (comma == std::string_view::npos || comma == 0)
      throw std::runtime_error(where + "expected 'CASE/CAMERA,RESULT' (deqp-runner's baseline line), got '" +
                               std::string(s) + "'");
    const std::string test(s.substr(0, comma));
    std::string_view rest = s.substr(comma + 1);
    rest = rest.substr(0, rest.find(','));  // deqp-runner's results.csv: a duration follows
    const std::optional<KitResult> r = parse_result_name(rest);
    if (!r || !result_fails(*r))
      throw std::runtime_error(where + "result '" + std::string(rest) + "' of " + test +
                               ": a baseline lists failing results: Fail, Crash, Timeout or Missing");
    if (!b.emplace(test, *r).second) throw std::runtime_error(where + test + " is listed twice");
  });
  return b;
}

std::string baseline_text(const std::vector<std::pair<std::string, KitResult>>& raw) {
  std::string s;
  for (const auto& [test, r] : raw)
    if (result_fails(r)) s += test + "," + result_name(r) + "\n";
  return s;
}

std::vector<KitFlake> read_flakes(const fs::path& file) {
  std::vector<KitFlake> out;
  for_each_line(file, "flakes", [&](int number, std::string_view s) {
    try {
      out.push_back({std::string(s), std::regex(std::string(s), std::regex::ECMAScript)});
    } catch (const std::regex_error& e) {
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": '" + std::string(s) +
                               "' is not a regular expression (" + e.what() + ")");
    }
  });
  return out;
}

bool matches_flake(const std::vector<KitFlake>& flakes, const std::string& test) {
  for (const KitFlake& f : flakes)
    if (std::regex_search(test, f.regex)) return true;
  return false;
}

KitResult apply_expectations(KitResult raw, bool in_baseline, bool is_flake, bool passed_on_rerun) {
  if (result_fails(raw)) {
    if (in_baseline) return KitResult::expected_fail;
    if (is_flake || passed_on_rerun) return KitResult::flake;
    return raw;
  }
  if (in_baseline && !is_flake) return KitResult::unexpected_pass;
  return raw;
}

KitShard parse_shard(std::string_view s) {
  const std::size_t slash = s.find('/');
  auto number = [&](std::string_view t, int& v) {
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return ec == std::errc() && p == t.data() + t.size() && !t.empty();
  };
  KitShard sh;
  if (slash == std::string_view::npos || !number(s.substr(0, slash), sh.index) ||
      !number(s.substr(slash + 1), sh.count) || sh.count < 1 || sh.count > kMaxShards || sh.index < 1 ||
      sh.index > sh.count)
    throw std::invalid_argument("--shard: expected i/n with 1 <= i <= n <= " + std::to_string(kMaxShards) +
                                " (e.g. 2/4, or $CI_NODE_INDEX/$CI_NODE_TOTAL), got '" + std::string(s) + "'");
  return sh;
}

std::map<std::string, KitRunRecord> read_run_records(const fs::path& actual) {
  const fs::path f = actual / kKitRunFile;
  std::map<std::string, KitRunRecord> out;
  if (!fs::exists(f)) return out;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(f));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(f.string() + ": not JSON (" + e.what() + "): remove it, or run lfm conform run again");
  }
  if (!j.is_object() || j.value("format", "") != kKitRunFormat)
    throw std::runtime_error(f.string() + ": format: expected \"" + kKitRunFormat + "\" (written by lfm conform run)");
  if (j.value("version", 0) != kKitRunVersion)
    throw std::runtime_error(f.string() + ": version " + lfm::json_text(j.value("version", nlohmann::json())) +
                             ", this lfm reads " + std::to_string(kKitRunVersion) +
                             ": run the kit again with this lfm (lfm conform run KIT --driver command ...)");
  if (!j.contains("tests") || !j["tests"].is_object()) throw std::runtime_error(f.string() + ": tests: expected an object");
  for (const auto& [name, t] : j["tests"].items()) {
    KitRunRecord r;
    const std::optional<KitResult> res =
        t.is_object() && t.contains("result") && t["result"].is_string() ? parse_result_name(t["result"].get<std::string>())
                                                                         : std::nullopt;
    if (!res || (*res != KitResult::pass && *res != KitResult::fail && *res != KitResult::crash &&
                 *res != KitResult::timeout))
      throw std::runtime_error(f.string() + ": tests." + name + ".result: expected Pass, Fail, Crash or Timeout");
    r.result = *res;
    if (t.contains("detail") && t["detail"].is_string()) r.detail = t["detail"].get<std::string>();
    if (t.contains("seconds") && t["seconds"].is_number()) r.seconds = t["seconds"].get<double>();
    out.emplace(name, r);
  }
  return out;
}

std::string run_records_text(const fs::path& actual, const std::map<std::string, KitRunRecord>& records) {
  std::map<std::string, KitRunRecord> all;
  try {
    all = read_run_records(actual);
  } catch (const std::runtime_error&) {
    all.clear();  // a file this lfm cannot read is replaced
  }
  for (const auto& [name, r] : records) all[name] = r;
  nlohmann::json tests = nlohmann::json::object();
  for (const auto& [name, r] : all)
    tests[name] = {{"result", result_name(r.result)}, {"detail", r.detail}, {"seconds", r.seconds}};
  return lfm::json_text(nlohmann::json{{"format", kKitRunFormat}, {"version", kKitRunVersion}, {"tests", tests}}, 1) + "\n";
}

}  // namespace lfm
