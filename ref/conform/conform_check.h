// `lfm conform check`: every test of a kit (conform/conform_kit.h) compared with `lfm verify`'s
// comparator (compare/verify.h verify_images, with compare/plan_tolerance.h's map from the
// test's bundle and camera) under one profile's rule:
//   exact     expected/exact/ (= golden/), --tolerance auto: what any correct implementation
//             of the spec must meet (a GPU, a WebGL page, another rasterizer);
//   llvmpipe, softpipe   expected/PROFILE/, identical bytes: our model of that Mesa driver.
// Per test: pass, warn or fail as verify says (a size mismatch or an unreadable image fails),
// or missing (no ACTUAL/CASE/CAMERA.*). The summary (kit_summary) is dEQP's: per test the
// mode, the largest difference (and the largest away from ambiguous edge pixels), the pixels
// over threshold and those passed by position deviation; then the totals. Reports
// (conform/conform_report.h) go to OUT (default KIT/results), replaced whole by each check:
//   OUT/diff/CASE/CAMERA.png    verify's colour-coded diff image
//   OUT/actual/CASE/CAMERA.png  the actual image as 8-bit RGB PNG (what was compared)
//   OUT/junit.xml, OUT/report.html, OUT/results.json
#pragma once

#include "raster/atomic_file.h"
#include "ref/base/exit_status.h"
#include "ref/compare/verify.h"
#include "ref/conform/conform_expect.h"
#include "ref/conform/conform_kit.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace lfm {

// What the comparison (or the run) found; crash and timeout come from ACTUAL/run.json
// (conform_command.h), written by --driver command.
enum class KitTestStatus : std::uint8_t { pass, warn, fail, missing, crash, timeout };
const char* to_string(KitTestStatus s);  // "pass", "warn", "fail", "missing", "crash", "timeout"
KitResult raw_result(KitTestStatus s);   // the same as a result (conform_expect.h)

struct KitCheckOptions {
  std::string profile = "exact";   // one of kit_profiles()
  std::filesystem::path actual;    // empty: KIT/actual
  std::filesystem::path out;       // empty: KIT/results
  std::string cases;               // select_tests filter; empty: all
  bool reports = true;             // write OUT (diffs, actual copies, junit, html, json)
  int threads = 0;                 // tolerance maps (0: all cores)
  // The implementation's subpixel precision for the exact rule (plan_tolerance.h): 0 = what
  // ACTUAL/implementation.json declares (conform_kit.h declared_subpixel_bits), else 8.
  int subpixel_bits = 0;
  // Expectations (conform_expect.h): the known failures, the flaky tests' patterns, and a rerun
  // of an unexpected failure that says whether it passed (empty: no reruns).
  KitBaseline baseline;
  std::vector<KitFlake> flakes;
  std::function<bool(const KitTest&)> rerun;
  KitShard shard;                  // the tests of this shard of the selection only
};

struct KitTestResult {
  const KitTest* test = nullptr;
  KitTestStatus status = KitTestStatus::missing;
  std::string actual_file;   // what was read (path as found), empty when missing
  std::string error;         // why it failed without a comparison (unreadable, size), or empty
  std::optional<VerifyResult> verify;  // when compared
  int max_diff_unambiguous = 0;        // largest channel difference away from ambiguous pixels
  std::int64_t ambiguous_pixels = 0;   // pixels of the map marked ambiguous
  std::string mode;                    // "auto" or "exact"
  int threshold = 0;                   // auto: the per-channel threshold of the covered pixels
  // A test whose atlases are BC1 blocks, under a tolerance rule: the decode (raster/bc1.h) of
  // the frame the actual image was compared with; every decode SPEC.md names is allowed, and
  // the first in all_bc1_decodes() order under which the image passes is taken (ext_spec, the
  // kit's own expected image, when none does). Empty for every other test.
  std::string bc1_decode;
  ImageU8 diff, actual;                // for the reports (empty when not compared)
  KitResult raw = KitResult::missing;  // raw_result(status)
  KitResult result = KitResult::missing;  // after the baseline, the flakes and the reruns
  bool rerun = false, passed_on_rerun = false;
  std::string stderr_tail;             // the end of ACTUAL/logs/CASE/CAMERA.stderr when it failed
  nlohmann::json verify_json;          // verify_result_json(*verify), or what a merged shard said
  std::filesystem::path from;          // merge: the shard report folder holding its images
};

struct KitCheckReport {
  std::string profile;
  std::filesystem::path kit, actual, out;
  int subpixel_bits = 8;       // what the exact rule was built for
  std::string subpixel_source; // "default", "--subpixel-bits", or the declaration's file
  std::vector<KitTestResult> results;
  std::string cases;           // the --cases filter ("" = all)
  KitShard shard;
  std::map<KitResult, int> counts;  // final results
  int passed = 0, warned = 0, failed = 0, missing = 0;  // final Pass, Warn, Fail, Missing
  // lfm conform check's exit status (ref/base/exit_status.h), also in the reports: kExitFailure
  // when a test failed or is missing, else kExitOk (warnings are reported, not failed on).
  int exit_code = kExitOk;
};

// Checks the selected tests. Throws std::runtime_error when the kit cannot be read (a bundle,
// an expected image) and VerifyUsageError-like std::invalid_argument for an unknown profile;
// an actual image that is missing or unreadable is a result, not an exception.
KitCheckReport check_kit(const Kit& kit, const KitCheckOptions& options);

// The output rule of a report folder (raster/atomic_file.h): it carries the marker, since
// nothing in it is recognisable as lfm's (a user's folder may hold a report.html too).
const OutputFolderRule& kit_report_folder_rule();


// The totals, results and exit status from the results (after the expectations).
void count_results(KitCheckReport& report);

// How many bytes of a failed test's stderr the reports keep (the end of it).
inline constexpr std::size_t kStderrTailBytes = 2048;

std::string kit_summary(const KitCheckReport& report);       // dEQP-style text
nlohmann::json kit_report_json(const KitCheckReport& report);  // OUT/results.json

}  // namespace lfm
