#include "ref/base/report_escape.h"

namespace lfm {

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
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace lfm
