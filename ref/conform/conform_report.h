// The reports of `lfm conform check` (conform/conform_check.h): diff images, PNG copies of the
// actual images, a JUnit XML file for CI systems and a self-contained HTML page (every image
// inlined as a data: URI, no script, no network) with expected / actual / diff side by side.
#pragma once

#include "ref/conform/conform_check.h"
#include "raster/atomic_file.h"

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// JUnit XML (the Ant schema CI systems read): one <testsuite> named after the profile, one
// <testcase classname="CASE" name="CAMERA"> per test; fail is a <failure>, missing an <error>,
// warn a pass with its figures in <system-out>.
std::string kit_junit_xml(const KitCheckReport& report);

// The HTML report; images are read from `out` (diff/, actual/) and from the kit (expected).
std::string kit_html_report(const Kit& kit, const KitCheckReport& report, const std::filesystem::path& out);

// Writes report.out: diff/CASE/CAMERA.png, actual/CASE/CAMERA.png, junit.xml, report.html and
// results.json, built beside it and swapped in whole (a previous check's files go) under
// kit_report_folder_rule() (conform_check.h): a folder that is not empty and not a report is left alone (throws).
void write_kit_reports(const Kit& kit, const KitCheckReport& report);

// A report folder's results.json read back as the report it was written from (what the
// reports need: statuses, results, figures, errors; `verify` kept as written; images stay in
// the folder, r.from). Throws std::runtime_error naming the file and field when it is not a
// report of `kit` (a test it does not have, a field missing or of the wrong type).
KitCheckReport read_kit_report(const Kit& kit, const std::filesystem::path& report_dir);

// `lfm conform merge`: the reports of the shards 1/n ... n/n of one check (each folder a
// conform check --shard report) made into the report of the whole run, in kit order, the
// totals and exit status recomputed, out = `out`; equal byte for byte to what a single check
// writes (no timings are in a report). Throws std::runtime_error when the shards are not one
// run's: a shard missing or given twice, different profiles, kits, actual folders, --cases or
// precision, or a test in two shards.
KitCheckReport merge_kit_reports(const Kit& kit, const std::vector<std::filesystem::path>& shard_dirs,
                                 const std::filesystem::path& out);

}  // namespace lfm
