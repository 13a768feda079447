#include "ref/conform/conform_report.h"

#include "ref/base/base64.h"
#include "ref/base/escape.h"

#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"

#include <cstdio>
#include <fstream>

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
  auto counts = [&] {
    return " tests=\"" + std::to_string(n) + "\" failures=\"" + std::to_string(rep.failed) +
           "\" errors=\"" + std::to_string(rep.missing) + "\" skipped=\"0\"";
  };
  x += "<testsuites name=\"lfm conform\"" + counts() + ">\n";
  x += "  <testsuite name=\"" + suite + "\"" + counts() + ">\n";
  for (const KitTestResult& r : rep.results) {
    x += "    <testcase classname=\"" + html_escape(suite + "." + r.test->case_name) + "\" name=\"" +
         html_escape(r.test->camera) + "\"";
    const std::string what = figures(r);
    switch (r.status) {
      case KitTestStatus::pass:
        x += "/>\n";
        continue;
      case KitTestStatus::warn:
        x += ">\n      <system-out>warn: " + html_escape(what) + "</system-out>\n";
        break;
      case KitTestStatus::fail:
        x += ">\n      <failure message=\"" + html_escape(what) + "\" type=\"" +
             (r.verify ? "image-mismatch" : "unreadable") + "\">" + html_escape(r.test->name + ": " + what) +
             "</failure>\n";
        break;
      case KitTestStatus::missing:
        x += ">\n      <error message=\"missing actual image\" type=\"missing\">" + html_escape(r.error) + "</error>\n";
        break;
    }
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
      ".pass{color:#060}.warn{color:#a60}.fail{color:#b00}.missing{color:#b00}\n"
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
    h += "<div class=\"test\"><h2>" + html_escape(t.name) + " <span class=\"" + st + "\">" + st + "</span></h2>\n";
    h += "<div>" + html_escape(figures(r)) + "</div>\n<div class=\"row\">\n";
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
      if (image->pixels.empty()) continue;
      fs::create_directories(root / dir / r.test->case_name);
      write_image((root / dir / file).string(), *image);
    }
  }
  write_file_atomic(root / "junit.xml", kit_junit_xml(rep));
  write_file_atomic(root / "results.json", lfm::json_text(kit_report_json(rep), 1) + "\n");
  write_file_atomic(root / "report.html", kit_html_report(kit, rep, root));
  staging.commit();
}

}  // namespace lfm
