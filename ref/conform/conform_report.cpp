#include "ref/conform/conform_report.h"

#include "ref/base/base64.h"
#include "ref/base/escape.h"

#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace lfm {

namespace fs = std::filesystem;

namespace {

std::string figures(const KitTestResult& r) {
  if (!r.verify || r.verify->status == VerifyStatus::size_mismatch) return r.error;
  const VerifyResult& v = *r.verify;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "mode %s, threshold %d: max diff %d (away from edges %d), %lld of %lld counted pixels "
                "over threshold, %lld passed by position deviation, mean %.3f%s",
                r.mode.c_str(), r.threshold, v.max_diff, r.max_diff_unambiguous,
                static_cast<long long>(v.over_threshold), static_cast<long long>(v.counted_pixels),
                static_cast<long long>(v.deviation_passes), v.mean_abs_diff,
                v.mean_over_limit ? " (over the mean limit)" : "");
  return buf;
}

std::string rel_image(const KitTest& t) { return t.case_name + "/" + t.camera + ".png"; }

}  // namespace

std::string kit_junit_xml(const KitCheckReport& rep) {
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  const std::size_t n = rep.results.size();
  const std::string suite = "lfm-conform-" + rep.profile;
  // deqp-runner's JUnit: only the unexpected results fail; a known failure (ExpectedFail) and
  // a flaky one (Flake) pass with what happened in <system-out>.
  int failures = 0;
  for (const KitTestResult& r : rep.results) failures += result_unexpected(r.result) && r.result != KitResult::missing;
  auto counts = [&] {
    return " tests=\"" + std::to_string(n) + "\" failures=\"" + std::to_string(failures) +
           "\" errors=\"" + std::to_string(rep.missing) + "\" skipped=\"0\"";
  };
  x += "<testsuites name=\"lfm conform\"" + counts() + ">\n";
  x += "  <testsuite name=\"" + suite + "\"" + counts() + ">\n";
  for (const KitTestResult& r : rep.results) {
    x += "    <testcase classname=\"" + html_escape(suite + "." + r.test->case_name) + "\" name=\"" +
         html_escape(r.test->camera) + "\"";
    std::string what = figures(r);
    const std::string raw = result_name(r.raw);
    switch (r.result) {
      case KitResult::pass:
        x += "/>\n";
        continue;
      case KitResult::warn:
        x += ">\n      <system-out>warn: " + html_escape(what) + "</system-out>\n";
        break;
      case KitResult::expected_fail:
      case KitResult::flake:
        x += ">\n      <system-out>" + std::string(result_name(r.result)) + " (" + raw + "): " + html_escape(what) +
             "</system-out>\n";
        break;
      case KitResult::missing:
        x += ">\n      <error message=\"missing actual image\" type=\"missing\">" + html_escape(r.error) + "</error>\n";
        break;
      default: {
        const std::string type = r.result == KitResult::crash             ? "crash"
                                 : r.result == KitResult::timeout         ? "timeout"
                                 : r.result == KitResult::unexpected_pass ? "unexpected-pass"
                                 : r.verify                               ? "image-mismatch"
                                                                          : "unreadable";
        if (r.result == KitResult::unexpected_pass)
          what = raw + " but the baseline lists it as failing (remove its line): " + what;
        x += ">\n      <failure message=\"" + html_escape(what) + "\" type=\"" + type + "\">" +
             html_escape(r.test->name + ": " + what) + "</failure>\n";
        break;
      }
    }
    if (!r.stderr_tail.empty()) x += "      <system-err>" + html_escape(r.stderr_tail) + "</system-err>\n";
    x += "    </testcase>\n";
  }
  x += "  </testsuite>\n</testsuites>\n";
  return x;
}

std::string kit_html_report(const Kit& kit, const KitCheckReport& rep, const fs::path& out) {
  auto img = [](const fs::path& p, int w, const std::string& alt) -> std::string {
    if (p.empty() || !fs::is_regular_file(p)) return "<div class=\"none\">" + html_escape(alt) + ": none</div>";
    return "<img alt=\"" + html_escape(alt) + "\" width=\"" + std::to_string(w) + "\" src=\"" + png_data_url(read_file(p)) + "\">";
  };
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>lfm conform check: " +
      html_escape(rep.profile) +
      "</title>\n<style>\n"
      "body{font:14px/1.4 sans-serif;margin:1em;background:#fafafa;color:#222}\n"
      "table.sum td,table.sum th{padding:2px 10px;text-align:left}\n"
      ".test{border:1px solid #ccc;background:#fff;margin:10px 0;padding:8px}\n"
      ".test h2{font-size:15px;margin:0 0 4px}\n"
      ".pass{color:#060}.warn{color:#a60}.fail{color:#b00}.missing{color:#b00}.crash{color:#b00}"
      ".timeout{color:#b00}.expect{color:#555}\n"
      "pre{font-size:12px;background:#f4f4f4;padding:4px;white-space:pre-wrap}\n"
      ".row{display:flex;gap:12px;align-items:flex-start}.row figure{margin:0}\n"
      "figcaption{font-size:12px;color:#555}\n"
      "img{image-rendering:pixelated;border:1px solid #888;background:#000}\n"
      ".none{width:256px;height:64px;border:1px dashed #aaa;color:#777;padding:4px}\n"
      "</style></head><body>\n<h1>lfm conform check, profile " +
      html_escape(rep.profile) + "</h1>\n<p>Kit <code>" + html_escape(rep.kit.string()) + "</code>, actual images <code>" +
      html_escape(rep.actual.string()) + "</code>. Exit status " + std::to_string(rep.exit_code) + ".</p>\n";
  h += "<table class=\"sum\"><tr><th>passed</th><th>warnings</th><th>failed</th><th>missing</th><th>total</th></tr><tr>";
  for (int k : {rep.passed, rep.warned, rep.failed, rep.missing, static_cast<int>(rep.results.size())})
    h += "<td>" + std::to_string(k) + "</td>";
  h += "</tr></table>\n<p>Diff key: dark grey not counted, black identical, blue within threshold, "
       "yellow passed by position deviation, red over threshold, magenta outside the coverage.</p>\n";
  for (const KitTestResult& r : rep.results) {
    const KitTest& t = *r.test;
    // Small frames are shown enlarged (nearest neighbour), large ones at 256 pixels wide.
    const int w = t.width >= 256 ? 256 : t.width * (256 / t.width);
    const std::string st = to_string(r.status);
    h += "<div class=\"test\"><h2>" + html_escape(t.name) + " <span class=\"" + st + "\">" + st + "</span>";
    if (r.result != r.raw) h += " <span class=\"expect\">" + std::string(result_name(r.result)) + "</span>";
    h += "</h2>\n<div>" + html_escape(figures(r)) + "</div>\n";
    if (!r.stderr_tail.empty()) h += "<pre>" + html_escape(r.stderr_tail) + "</pre>\n";
    h += "<div class=\"row\">\n";
    const auto exp = t.expected.find(rep.profile);
    h += "<figure>" + img(exp == t.expected.end() ? fs::path() : kit.dir / exp->second, w, "expected") +
         "<figcaption>expected (" + html_escape(rep.profile) + ")</figcaption></figure>\n";
    h += "<figure>" + img(out / "actual" / rel_image(t), w, "actual") + "<figcaption>actual</figcaption></figure>\n";
    h += "<figure>" + img(out / "diff" / rel_image(t), w, "diff") + "<figcaption>diff</figcaption></figure>\n";
    h += "</div></div>\n";
  }
  h += "</body></html>\n";
  return h;
}

void write_kit_reports(const Kit& kit, const KitCheckReport& rep) {
  Temporary staging(fs::absolute(rep.out).lexically_normal(), kit_report_folder_rule());
  const fs::path root = staging.path();
  for (const KitTestResult& r : rep.results) {
    const std::string file = rel_image(*r.test);
    for (const auto& [dir, image] : {std::pair<const char*, const ImageU8*>{"diff", &r.diff}, {"actual", &r.actual}}) {
      if (image->pixels.empty() && (r.from.empty() || !fs::is_regular_file(r.from / dir / file))) continue;
      fs::create_directories(root / dir / r.test->case_name);
      if (!image->pixels.empty())
        write_image((root / dir / file).string(), *image);
      else  // a merged shard's image, its bytes as the shard's check wrote them
        write_file_atomic(root / dir / file, read_file(r.from / dir / file));
    }
  }
  write_file_atomic(root / "junit.xml", kit_junit_xml(rep));
  write_file_atomic(root / "results.json", lfm::json_text(kit_report_json(rep), 1) + "\n");
  write_file_atomic(root / "report.html", kit_html_report(kit, rep, root));
  staging.commit();
}

namespace {

// The limit of a results.json a merge reads (a report of every kit test is a few MB at most).
constexpr std::uintmax_t kMaxReportBytes = 256u << 20;

std::optional<KitTestStatus> status_by_name(const std::string& s) {
  for (KitTestStatus k : {KitTestStatus::pass, KitTestStatus::warn, KitTestStatus::fail, KitTestStatus::missing,
                          KitTestStatus::crash, KitTestStatus::timeout})
    if (s == to_string(k)) return k;
  return std::nullopt;
}

std::optional<VerifyStatus> verify_status_by_name(const std::string& s) {
  for (VerifyStatus k : {VerifyStatus::pass, VerifyStatus::warn, VerifyStatus::fail, VerifyStatus::size_mismatch})
    if (s == verify_status_name(k)) return k;
  return std::nullopt;
}

}  // namespace

KitCheckReport read_kit_report(const Kit& kit, const fs::path& dir) {
  const fs::path f = dir / "results.json";
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(f, ec);
  if (ec) throw std::runtime_error(f.string() + ": no report here (" + ec.message() + "): give the folders conform check --shard wrote");
  if (size > kMaxReportBytes) throw std::runtime_error(f.string() + ": over the " + std::to_string(kMaxReportBytes) + "-byte limit");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(f));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(f.string() + ": not JSON (" + e.what() + ")");
  }
  std::string field;
  try {
    std::map<std::string, const KitTest*> by_name;
    for (const KitTest& t : kit.tests) by_name[t.name] = &t;
    KitCheckReport rep;
    field = "profile";
    rep.profile = j.at("profile").get<std::string>();
    field = "kit";
    rep.kit = j.at("kit").get<std::string>();
    field = "actual";
    rep.actual = j.at("actual").get<std::string>();
    rep.out = dir;
    field = "subpixel_bits";
    rep.subpixel_bits = j.at("subpixel_bits").get<int>();
    field = "subpixel_bits_source";
    rep.subpixel_source = j.at("subpixel_bits_source").get<std::string>();
    field = "cases";
    rep.cases = j.at("cases").get<std::string>();
    field = "shard";
    if (j.contains("shard")) rep.shard = parse_shard(j["shard"].get<std::string>());
    const nlohmann::json& tests = j.at("tests");
    for (std::size_t i = 0; i < tests.size(); ++i) {
      const nlohmann::json& t = tests.at(i);
      field = "tests[" + std::to_string(i) + "]";
      KitTestResult r;
      const std::string name = t.at("name").get<std::string>();
      const auto it = by_name.find(name);
      if (it == by_name.end()) throw std::runtime_error(field + ".name: " + name + " is not a test of the kit " + kit.dir.string());
      r.test = it->second;
      const auto st = status_by_name(t.at("status").get<std::string>());
      const auto res = parse_result_name(t.at("result").get<std::string>());
      if (!st || !res) throw std::runtime_error(field + ": unknown status or result");
      r.status = *st;
      r.raw = raw_result(*st);
      r.result = *res;
      r.mode = t.at("mode").get<std::string>();
      r.threshold = t.at("threshold").get<int>();
      r.actual_file = t.at("actual").get<std::string>();
      r.error = t.at("error").get<std::string>();
      r.max_diff_unambiguous = t.at("max_diff_unambiguous").get<int>();
      r.ambiguous_pixels = t.at("ambiguous_pixels").get<std::int64_t>();
      r.rerun = t.at("rerun").get<bool>();
      r.passed_on_rerun = t.at("passed_on_rerun").get<bool>();
      r.stderr_tail = t.at("stderr_tail").get<std::string>();
      r.verify_json = t.at("verify");
      if (!r.verify_json.is_null()) {
        // What the summary and the reports print of the comparison.
        const nlohmann::json& v = r.verify_json;
        VerifyResult vr;
        const auto vs = verify_status_by_name(v.at("status").get<std::string>());
        if (!vs) throw std::runtime_error(field + ".verify.status: unknown");
        vr.status = *vs;
        vr.width = v.at("width").get<int>();
        vr.height = v.at("height").get<int>();
        if (vr.status == VerifyStatus::size_mismatch) {
          vr.actual_width = v.at("actual_width").get<int>();
          vr.actual_height = v.at("actual_height").get<int>();
        } else {
          vr.counted_pixels = v.at("counted_pixels").get<std::int64_t>();
          vr.identical_pixels = v.at("identical_pixels").get<std::int64_t>();
          vr.max_diff = v.at("max_diff").get<int>();
          vr.over_threshold = v.at("over_threshold").get<std::int64_t>();
          vr.deviation_passes = v.at("deviation_passes").get<std::int64_t>();
          vr.mean_abs_diff = v.at("mean_abs_diff").get<double>();
          vr.mean_over_limit = v.at("mean_over_limit").get<bool>();
        }
        r.verify = vr;
      }
      r.from = dir;
      rep.results.push_back(std::move(r));
    }
    count_results(rep);
    return rep;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(f.string() + ": " + field + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(f.string() + ": " + field + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(f.string() + ": " + e.what());
  }
}

KitCheckReport merge_kit_reports(const Kit& kit, const std::vector<fs::path>& dirs, const fs::path& out) {
  if (dirs.empty()) throw std::runtime_error("conform merge: no shard reports given");
  std::vector<KitCheckReport> shards;
  for (const fs::path& d : dirs) shards.push_back(read_kit_report(kit, d));
  const KitCheckReport& first = shards.front();
  const int n = first.shard.count;
  std::set<int> seen;
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const KitCheckReport& s = shards[i];
    const std::string where = (dirs[i] / "results.json").string() + ": ";
    if (s.profile != first.profile || s.kit != first.kit || s.actual != first.actual || s.cases != first.cases ||
        s.subpixel_bits != first.subpixel_bits || s.subpixel_source != first.subpixel_source)
      throw std::runtime_error(where + "not a shard of the same check as " + (dirs[0] / "results.json").string() +
                               " (profile, kit, actual folder, --cases and precision must agree)");
    if (s.shard.count != n) throw std::runtime_error(where + "shard " + s.shard.text() + " of another split than " + first.shard.text());
    if (!seen.insert(s.shard.index).second) throw std::runtime_error(where + "shard " + s.shard.text() + " is given twice");
  }
  if (static_cast<int>(seen.size()) != n) {
    std::string missing;
    for (int i = 1; i <= n; ++i)
      if (!seen.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(n);
    throw std::runtime_error("conform merge: shard " + missing + " missing: give the report of every shard");
  }
  std::map<std::string, std::size_t> order;
  for (std::size_t i = 0; i < kit.tests.size(); ++i) order[kit.tests[i].name] = i;
  KitCheckReport m;
  m.profile = first.profile;
  m.kit = first.kit;
  m.actual = first.actual;
  m.out = out;
  m.subpixel_bits = first.subpixel_bits;
  m.subpixel_source = first.subpixel_source;
  m.cases = first.cases;
  std::set<std::string> names;
  for (KitCheckReport& s : shards)
    for (KitTestResult& r : s.results) {
      if (!names.insert(r.test->name).second)
        throw std::runtime_error("conform merge: " + r.test->name + " is in two shards' reports");
      m.results.push_back(std::move(r));
    }
  std::stable_sort(m.results.begin(), m.results.end(), [&](const KitTestResult& a, const KitTestResult& b) {
    return order[a.test->name] < order[b.test->name];
  });
  count_results(m);
  return m;
}

}  // namespace lfm
