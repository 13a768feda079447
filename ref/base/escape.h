// Escaping at the writer: every page and report lfm writes puts a name it did not choose (a
// folder, a case, a camera, a mesh file) into HTML, XML or JavaScript only through these, so no
// name can end an element, an attribute, a string or a comment, or run as script.
#pragma once

#include <string>
#include <string_view>

namespace lfm {

// Text for HTML or XML element content and double- or single-quoted attribute values: & < > "
// as entities, ' as &#39;, control characters other than tab and newline (XML 1.0 forbids
// them) as spaces. Other bytes, UTF-8 included, are kept.
std::string html_escape(std::string_view s);

// A double-quoted JavaScript (and JSON) string literal of `s`, safe in a .js file, inside a
// <script> element and after a // comment: " and \ escaped, every control character, < > &,
// and the line terminators U+2028 and U+2029 as \uXXXX; a byte that is not UTF-8 as U+FFFD.
std::string js_string(std::string_view s);

}  // namespace lfm
