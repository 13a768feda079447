#include "ref/base/escape.h"

#include <cstdio>

namespace lfm {

std::string html_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += (static_cast<unsigned char>(ch) < 0x20 && ch != '\n' && ch != '\t') ? ' ' : ch;
    }
  }
  return out;
}

namespace {

// The length of the UTF-8 sequence at s[i], or 0 when it is not one.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return 0;
  return n;
}

}  // namespace

std::string js_string(std::string_view s) {
  std::string out = "\"";
  char buf[8];
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
      ++i;
    } else if (c < 0x20 || c == '<' || c == '>' || c == '&' || c == 0x7f) {
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      ++i;
    } else if (c < 0x80) {
      out += static_cast<char>(c);
      ++i;
    } else {
      const std::size_t n = utf8_length(s, i);
      if (n == 0) {
        out += "\\ufffd";
        ++i;
      } else if (n == 3 && c == 0xe2 && static_cast<unsigned char>(s[i + 1]) == 0x80 &&
                 (static_cast<unsigned char>(s[i + 2]) == 0xa8 || static_cast<unsigned char>(s[i + 2]) == 0xa9)) {
        out += static_cast<unsigned char>(s[i + 2]) == 0xa8 ? "\\u2028" : "\\u2029";
        i += 3;
      } else {
        out.append(s.substr(i, n));
        i += n;
      }
    }
  }
  return out + "\"";
}

namespace {

// OWASP "CSV Injection": the characters a spreadsheet treats as the start of a formula. A
// leading ' is guarded too, so that a reader can drop the guard of a quoted field without
// asking whether the ' was part of the name.
bool formula_start(char c) {
  return c == '=' || c == '+' || c == '-' || c == '@' || c == '\t' || c == '\r' || c == '\'';
}

// csv_field quotes every field it guards and guards every field that starts with ', so a
// quoted field's leading ' is always its guard.
void drop_guard(std::string& field, bool was_quoted) {
  if (was_quoted && !field.empty() && field.front() == '\'') field.erase(0, 1);
}

}  // namespace

std::string csv_field(std::string_view s) {
  const bool guard = !s.empty() && formula_start(s.front());
  if (!guard && s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
  std::string q = guard ? "\"'" : "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::vector<std::string> split_csv_fields(std::string_view line) {
  std::vector<std::string> out(1);
  bool quoted = false, field_start = true, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"' && field_start) {
      quoted = was_quoted = true;
    } else if (c == ',') {
      drop_guard(out.back(), was_quoted);
      out.emplace_back();
      was_quoted = false;
      field_start = true;
      continue;
    } else if (c != '\r') {
      out.back() += c;
    }
    field_start = false;
  }
  drop_guard(out.back(), was_quoted);
  return out;
}

std::string markdown_cell(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '|': out += "\\|"; break;
      case '\\': out += "\\\\"; break;
      case '\r':
      case '\n': out += ' '; break;
      case '&':
      case '<':
      case '>': out += c == '&' ? "&amp;" : c == '<' ? "&lt;" : "&gt;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace lfm
