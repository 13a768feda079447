#include "ref/conform/conform_check.h"

#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/compare/plan_tolerance.h"
#include "ref/render/render.h"

#include "raster/bc1.h"
#include "raster/profile.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

const char* to_string(KitTestStatus s) {
  switch (s) {
    case KitTestStatus::pass: return "pass";
    case KitTestStatus::warn: return "warn";
    case KitTestStatus::fail: return "fail";
    case KitTestStatus::missing: return "missing";
    case KitTestStatus::crash: return "crash";
    case KitTestStatus::timeout: return "timeout";
  }
  return "?";
}

KitResult raw_result(KitTestStatus s) {
  switch (s) {
    case KitTestStatus::pass: return KitResult::pass;
    case KitTestStatus::warn: return KitResult::warn;
    case KitTestStatus::fail: return KitResult::fail;
    case KitTestStatus::missing: return KitResult::missing;
    case KitTestStatus::crash: return KitResult::crash;
    case KitTestStatus::timeout: return KitResult::timeout;
  }
  return KitResult::fail;
}

namespace {

// Whether any atlas of the bundle is stored as BC1 blocks (bc1, vq+bc1).
bool has_bc1_atlases(const Bundle& b) {
  return b.compression.mode == kCompressBc1 || b.compression.mode == kCompressVqBc1;
}

VerifyOptions options_for(const std::string& profile, const ToleranceMap& map) {
  VerifyOptions o;
  if (kit_rule_is_auto(profile)) {
    o.auto_tolerance = true;
    o.position_deviation = kDefaultAmbiguousDeviation;
  } else {
    o.exact = true;
  }
  o.background = *map.background;
  return o;
}

// The largest channel difference at a counted pixel that is not ambiguous: where only
// rounding, never coverage, can make two correct implementations differ.
int max_diff_away_from_edges(const ImageU8& e, const ImageU8& a, const ToleranceMap& m,
                             const std::array<std::uint8_t, 3>& bg) {
  int best = 0;
  const std::size_t n = static_cast<std::size_t>(e.width) * e.height;
  for (std::size_t i = 0; i < n; ++i) {
    if (!m.ambiguous.empty() && m.ambiguous[i]) continue;
    bool painted = false;
    int d = 0;
    for (int c = 0; c < 3; ++c) {
      const int x = e.pixels[i * 3 + c], y = a.pixels[i * 3 + c];
      painted |= x != bg[c] || y != bg[c];
      d = std::max(d, std::abs(x - y));
    }
    if ((!m.covered.empty() && m.covered[i]) || painted) best = std::max(best, d);
  }
  return best;
}

// The end of a test's stderr log, at most kStderrTailBytes, starting at a line.
std::string stderr_tail(const fs::path& actual, const KitTest& t) {
  const fs::path f = actual / kKitLogsDir / t.case_name / (t.camera + ".stderr");
  std::ifstream in(f, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - static_cast<std::streamoff>(kStderrTailBytes));
  std::string s(static_cast<std::size_t>(size - from), '\0');
  in.seekg(from);
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  if (from > 0) {
    const std::size_t nl = s.find('\n');
    s = nl == std::string::npos ? s : s.substr(nl + 1);
  }
  return s;
}

}  // namespace

void count_results(KitCheckReport& rep) {
  rep.counts.clear();
  bool unexpected = false;
  for (const KitTestResult& r : rep.results) {
    ++rep.counts[r.result];
    unexpected |= result_unexpected(r.result);
  }
  auto n = [&](KitResult k) { return rep.counts.count(k) ? rep.counts[k] : 0; };
  rep.passed = n(KitResult::pass);
  rep.warned = n(KitResult::warn);
  rep.failed = n(KitResult::fail);
  rep.missing = n(KitResult::missing);
  rep.exit_code = unexpected ? kExitFailure : kExitOk;
}

const OutputFolderRule& kit_report_folder_rule() {
  // The marker; and a report lfm conform check wrote before markers: only its files, the JUnit
  // file naming lfm conform.
  static const OutputFolderRule rule{"an lfm conform check report", [](const fs::path& dir) -> std::string {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n != "junit.xml" && n != "results.json" && n != "report.html" && n != "diff" && n != "actual")
        return "it holds " + n;
    }
    std::ifstream in(dir / "junit.xml");
    std::string head(300, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    return head.find("<testsuites name=\"lfm conform\"") != std::string::npos ? "" : "no junit.xml of lfm conform";
  }, true};
  return rule;
}

KitCheckReport check_kit(const Kit& kit, const KitCheckOptions& o) {
  const auto& profiles = kit_profiles();
  if (std::find(profiles.begin(), profiles.end(), o.profile) == profiles.end())
    throw std::invalid_argument("--profile must be " + kit_profiles_text() + ", got '" + o.profile + "'");
  KitCheckReport rep;
  rep.profile = o.profile;
  rep.kit = kit.dir;
  rep.actual = o.actual.empty() ? kit.dir / kKitActualDir : o.actual;
  rep.out = o.out.empty() ? kit.dir / kKitResultsDir : o.out;
  rep.cases = o.cases;
  rep.shard = o.shard;
  // The reports' folder is refused (and locked) before any work (raster/atomic_file.h).
  if (o.reports) check_output_folder(rep.out, kit_report_folder_rule());
  check_actual_version(rep.actual);
  rep.subpixel_bits = kDefaultSubpixelBits;
  rep.subpixel_source = "default";
  if (o.subpixel_bits > 0) {
    check_subpixel_bits(o.subpixel_bits, "--subpixel-bits");
    rep.subpixel_bits = o.subpixel_bits;
    rep.subpixel_source = "--subpixel-bits";
  } else if (const std::optional<int> declared = declared_subpixel_bits(rep.actual)) {
    rep.subpixel_bits = *declared;
    rep.subpixel_source = (rep.actual / kKitImplementationFile).string();
  }
  rep.subpixel_bits = std::min(rep.subpixel_bits, kDefaultSubpixelBits);
  // Only the auto rule (exact, wide) models another rasterizer; the Mesa profiles are compared
  // identically.
  const bool automatic = kit_rule_is_auto(o.profile);
  const int bits = automatic ? rep.subpixel_bits : kDefaultSubpixelBits;
  // Geometry and plan only, unless the frame is rendered at a coarser precision (atlases too).
  std::map<std::string, std::shared_ptr<const Bundle>> bundles;
  // What --driver command recorded: a test that crashed or timed out has no image to compare.
  const std::map<std::string, KitRunRecord> run = read_run_records(rep.actual);
  const std::vector<const KitTest*> selected = select_tests(kit, o.cases);
  for (std::size_t k = 0; k < selected.size(); ++k) {
    if (!o.shard.holds(k)) continue;
    const KitTest* t = selected[k];
    KitTestResult r;
    r.test = t;
    r.mode = automatic ? "auto" : "exact";
    r.threshold = automatic ? auto_threshold(t->term_passes) : 0;
    const auto exp_it = t->expected.find(o.profile);
    if (exp_it == t->expected.end())
      throw std::runtime_error(t->name + ": the kit has no expected image for profile " + o.profile);
    if (const auto rec = run.find(t->name);
        rec != run.end() && (rec->second.result == KitResult::crash || rec->second.result == KitResult::timeout)) {
      r.status = rec->second.result == KitResult::crash ? KitTestStatus::crash : KitTestStatus::timeout;
      r.error = rec->second.detail;
      rep.results.push_back(std::move(r));
      continue;
    }
    fs::path actual_path;
    try {
      actual_path = find_actual_image(rep.actual, *t);
    } catch (const std::exception& e) {
      r.status = KitTestStatus::fail;
      r.error = e.what();
      rep.results.push_back(std::move(r));
      continue;
    }
    if (actual_path.empty()) {
      r.status = KitTestStatus::missing;
      r.error = "no " + (rep.actual / t->case_name / (t->camera + ".png")).string();
      rep.results.push_back(std::move(r));
      continue;
    }
    r.actual_file = actual_path.string();
    const ImageU8 expected = load_image8((kit.dir / exp_it->second).string());  // the kit's: throws
    try {
      r.actual = load_image8(actual_path.string());
    } catch (const UnreadableImageError& e) {
      r.status = KitTestStatus::fail;
      r.error = e.what();
      rep.results.push_back(std::move(r));
      continue;
    }
    if (!bundles.count(t->bundle)) {
      bundles.clear();  // one bundle in memory at a time (the kit lists a case's tests together)
      Bundle read = read_bundle(kit.dir / t->bundle, false, bits < kDefaultSubpixelBits);
      // A BC1 bundle under a tolerance rule: its frames are rendered under every decode (below).
      if (automatic && bits >= kDefaultSubpixelBits && has_bc1_atlases(read)) read = read_bundle(kit.dir / t->bundle);
      bundles[t->bundle] = std::make_shared<const Bundle>(std::move(read));
    }
    const std::shared_ptr<const Bundle>& b = bundles[t->bundle];
    const CameraView& cam = bundle_camera(*b, t->camera);
    if (cam.width != expected.width || cam.height != expected.height)
      throw std::runtime_error(t->name + ": the kit's expected image is not the camera's size");
    const ToleranceMap map = plan_tolerance_map(*b, cam, o.threads, bits);
    for (std::uint8_t a : map.ambiguous) r.ambiguous_pixels += a;
    VerifyResult v = verify_images(expected, r.actual, options_for(o.profile, map), &map, &r.diff);
    if (automatic && has_bc1_atlases(*b) && v.status != VerifyStatus::size_mismatch) {
      // BC1: the spec allows each named decode of the blocks (SPEC.md "The BC1 decode"); the
      // frame under the decode nearest the actual image (the lowest mean difference among
      // those it passes; ties: the earlier in all_bc1_decodes()) is its expected image.
      r.bc1_decode = raster::bc1_decode_name(raster::Bc1Decode::ext_spec);
      for (raster::Bc1Decode d : raster::all_bc1_decodes()) {
        if (d == raster::Bc1Decode::ext_spec) continue;
        raster::Profile p = raster::profile_exact();
        p.bc1_decode = d;
        const ImageU8 other = render_frame(*b, cam, p, RenderFault::none, o.threads);
        ImageU8 diff;
        const VerifyResult w = verify_images(other, r.actual, options_for(o.profile, map), &map, &diff);
        const bool better = w.status == VerifyStatus::pass &&
                            (v.status != VerifyStatus::pass || w.interior_mean_abs_diff < v.interior_mean_abs_diff);
        if (!better) continue;
        v = w;
        r.diff = std::move(diff);
        r.bc1_decode = raster::bc1_decode_name(d);
      }
    }
    switch (v.status) {
      case VerifyStatus::pass: r.status = KitTestStatus::pass; break;
      case VerifyStatus::warn: r.status = KitTestStatus::warn; break;
      case VerifyStatus::fail: r.status = KitTestStatus::fail; break;
      case VerifyStatus::size_mismatch:
        r.status = KitTestStatus::fail;
        r.error = "size " + std::to_string(v.actual_width) + "x" + std::to_string(v.actual_height) +
                  ", expected " + std::to_string(v.width) + "x" + std::to_string(v.height);
        r.actual = {};
        break;
    }
    if (v.status != VerifyStatus::size_mismatch)
      r.max_diff_unambiguous = max_diff_away_from_edges(expected, r.actual, map, *map.background);
    r.verify = v;
    r.verify_json = verify_result_json(v);
    if (!r.bc1_decode.empty()) r.verify_json["bc1_decode"] = r.bc1_decode;  // which decode it matched
    rep.results.push_back(std::move(r));
  }
  // The expectations (conform_expect.h), then the reruns of what is still unexpected.
  for (KitTestResult& r : rep.results) {
    r.raw = raw_result(r.status);
    const std::string& name = r.test->name;
    const bool in_baseline = o.baseline.count(name) > 0, flaky = matches_flake(o.flakes, name);
    if (result_fails(r.raw)) {
      r.stderr_tail = stderr_tail(rep.actual, *r.test);
      if (!in_baseline && !flaky && o.rerun) {
        r.rerun = true;
        r.passed_on_rerun = o.rerun(*r.test);
      }
    }
    r.result = apply_expectations(r.raw, in_baseline, flaky, r.passed_on_rerun);
  }
  count_results(rep);
  return rep;
}

std::string kit_summary(const KitCheckReport& rep) {
  std::string s;
  char line[512];
  std::snprintf(line, sizeof line, "lfm conform check %s --profile %s (actual images: %s)\n",
                rep.kit.string().c_str(), rep.profile.c_str(), rep.actual.string().c_str());
  s += line;
  if (kit_rule_is_auto(rep.profile)) {
    std::snprintf(line, sizeof line, "  subpixel precision %d bits (%s)\n", rep.subpixel_bits, rep.subpixel_source.c_str());
    s += line;
  }
  std::size_t width = 4;
  for (const KitTestResult& r : rep.results) width = std::max(width, r.test->name.size());
  std::snprintf(line, sizeof line, "  %-*s  %-7s %-5s %4s %4s %5s %8s %8s %6s %6s\n", static_cast<int>(width),
                "test", "result", "mode", "thr", "max", "edge-", "differ", "over", "dev", "mean");
  s += line;
  for (const KitTestResult& r : rep.results) {
    const char* status = result_name(r.result);
    if (!r.verify || r.verify->status == VerifyStatus::size_mismatch) {
      std::snprintf(line, sizeof line, "  %-*s  %-7s %-5s %4d  (%s)\n", static_cast<int>(width),
                    r.test->name.c_str(), status, r.mode.c_str(), r.threshold, r.error.c_str());
    } else {
      const VerifyResult& v = *r.verify;
      std::snprintf(line, sizeof line, "  %-*s  %-7s %-5s %4d %4d %5d %8lld %8lld %6lld %6.3f%s\n",
                    static_cast<int>(width), r.test->name.c_str(), status, r.mode.c_str(), r.threshold,
                    v.max_diff, r.max_diff_unambiguous,
                    static_cast<long long>(v.counted_pixels - v.identical_pixels),
                    static_cast<long long>(v.over_threshold),
                    static_cast<long long>(v.deviation_passes), v.mean_abs_diff,
                    v.mean_over_limit ? " (mean over limit)" : "");
    }
    s += line;
  }
  const std::size_t n = rep.results.size();
  auto pct = [&](int k) { return n ? 100.0 * k / static_cast<double>(n) : 0.0; };
  s += "\nTest run totals:\n";
  for (const auto& [name, k] : {std::pair<const char*, int>{"Passed", rep.passed},
                                {"Warnings", rep.warned},
                                {"Failed", rep.failed},
                                {"Missing", rep.missing}}) {
    std::snprintf(line, sizeof line, "  %-9s %3d/%zu (%.1f%%)\n", (std::string(name) + ":").c_str(), k, n, pct(k));
    s += line;
  }
  // The results of a CI run's expectations and of a command's crashes, when there are any.
  for (KitResult k : {KitResult::crash, KitResult::timeout, KitResult::expected_fail, KitResult::unexpected_pass,
                      KitResult::flake}) {
    const auto it = rep.counts.find(k);
    if (it == rep.counts.end() || it->second == 0) continue;
    std::snprintf(line, sizeof line, "  %-9s %3d/%zu (%.1f%%)\n", (std::string(result_name(k)) + ":").c_str(),
                  it->second, n, pct(it->second));
    s += line;
  }
  if (rep.passed != static_cast<int>(n)) {
    std::string names;
    for (const KitTestResult& r : rep.results)
      if (r.result != KitResult::pass)
        names += std::string(" ") + r.test->name + "(" +
                 (r.result == r.raw ? to_string(r.status) : result_name(r.result)) + ")";
    s += "  not passed:" + names + "\n";
  }
  std::snprintf(line, sizeof line, "(thr: per-channel threshold; max: largest difference; edge-: largest away "
                "from ambiguous edge pixels; differ: pixels not identical; over: pixels over threshold; dev: passed by position "
                "deviation; exit status %d)\n", rep.exit_code);
  s += line;
  return s;
}

json kit_report_json(const KitCheckReport& rep) {
  json tests = json::array();
  for (const KitTestResult& r : rep.results) {
    json t = {{"name", r.test->name},
              {"case", r.test->case_name},
              {"camera", r.test->camera},
              {"status", to_string(r.status)},
              {"mode", r.mode},
              {"threshold", r.threshold},
              {"actual", r.actual_file},
              {"error", r.error},
              {"max_diff_unambiguous", r.max_diff_unambiguous},
              {"ambiguous_pixels", r.ambiguous_pixels},
              {"result", result_name(r.result)},
              {"rerun", r.rerun},
              {"passed_on_rerun", r.passed_on_rerun},
              {"stderr_tail", r.stderr_tail}};
    t["verify"] = r.verify_json.is_null() ? json(nullptr) : r.verify_json;
    tests.push_back(std::move(t));
  }
  json counts = json::object();
  for (KitResult k : {KitResult::pass, KitResult::warn, KitResult::fail, KitResult::crash, KitResult::timeout,
                      KitResult::missing, KitResult::expected_fail, KitResult::unexpected_pass, KitResult::flake}) {
    const auto it = rep.counts.find(k);
    counts[result_name(k)] = it == rep.counts.end() ? 0 : it->second;
  }
  json j = {{"profile", rep.profile},
          {"kit", rep.kit.string()},
          {"actual", rep.actual.string()},
          {"passed", rep.passed},
          {"warnings", rep.warned},
          {"failed", rep.failed},
          {"missing", rep.missing},
          {"total", rep.results.size()},
          {"exit_code", rep.exit_code},
          {"subpixel_bits", rep.subpixel_bits},
          {"subpixel_bits_source", rep.subpixel_source},
          {"results", counts},
          {"cases", rep.cases},
          {"tests", tests}};
  // A shard's report says which; the merge of all shards is a whole run's, without it.
  if (!rep.shard.all()) j["shard"] = rep.shard.text();
  return j;
}

}  // namespace lfm
