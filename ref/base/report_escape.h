// Escaping at the writer for the text reports lfm writes (library.md, library.csv, times.*,
// sweep.csv): names come from files (a mesh's file name, a reason quoting it) and must not
// change a report's structure or run as markup or as a spreadsheet formula (issue 30).
//
// csv_field (RFC 4180, and OWASP's "CSV Injection" advice for the formula prefixes):
//   - a field starting with = + - @ TAB or CR (a spreadsheet runs it as a formula) or with '
//     gets a ' in front and is quoted: =HYPERLINK(...) is written "'=HYPERLINK(...)";
//   - a field holding , " CR or LF is quoted, each " doubled;
//   - any other field is written as it is (so ordinary names keep their bytes).
//   Only text fields go through it: numbers (-1, 0.5) are written as numbers.
//   csv_unfield is its inverse for a field split off by a reader (quotes and the ' removed).
// markdown_cell (a GitHub-flavoured Markdown table cell):
//   - | and \ are backslash-escaped (a | would end the cell);
//   - CR and LF become a space (a line break would end the row);
//   - & < > become &amp; &lt; &gt; (no HTML tag survives: <img onerror=...> is text).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace lfm {

std::string csv_field(std::string_view s);
std::string markdown_cell(std::string_view s);

// The fields of one CSV line as csv_field wrote them (quoted fields may hold commas and
// doubled quotes; a quoted field's leading ' is the formula guard and is dropped). A line
// break inside a quoted field is not joined: every reader here reads line by line.
std::vector<std::string> split_csv_fields(std::string_view line);

}  // namespace lfm
