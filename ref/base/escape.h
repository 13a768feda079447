// Escaping at the writer, one function per format: every page and report lfm writes puts a
// name it did not choose (a folder, a case, a camera, a mesh file) into HTML, XML,
// JavaScript, CSV or a Markdown table only through these, so no name can end an element, an
// attribute, a string, a comment, a cell or a row, or run as script or as a spreadsheet
// formula. (JSON goes through ref/base/json_text.h.)
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// Text for HTML or XML element content and double- or single-quoted attribute values: & < > "
// as entities, ' as &#39;, control characters other than tab and newline (XML 1.0 forbids
// them) as spaces. Other bytes, UTF-8 included, are kept.
std::string html_escape(std::string_view s);

// A double-quoted JavaScript (and JSON) string literal of `s`, safe in a .js file, inside a
// <script> element and after a // comment: " and \ escaped, every control character, < > &,
// and the line terminators U+2028 and U+2029 as \uXXXX; a byte that is not UTF-8 as U+FFFD.
std::string js_string(std::string_view s);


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
std::string csv_field(std::string_view s);
std::string markdown_cell(std::string_view s);

// The fields of one CSV line as csv_field wrote them (quoted fields may hold commas and
// doubled quotes; a quoted field's leading ' is the formula guard and is dropped). A line
// break inside a quoted field is not joined: every reader here reads line by line.
std::vector<std::string> split_csv_fields(std::string_view line);

}  // namespace lfm
