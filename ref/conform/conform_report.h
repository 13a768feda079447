// The reports of `lfm conform check` (conform/conform_check.h): diff images, PNG copies of the
// actual images, a JUnit XML file for CI systems and a self-contained HTML page (every image
// inlined as a data: URI, no script, no network) with expected / actual / diff side by side.
#pragma once

#include "ref/conform/conform_check.h"
#include "raster/atomic_file.h"

#include <filesystem>
#include <string>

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

}  // namespace lfm
