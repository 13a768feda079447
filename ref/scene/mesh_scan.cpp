// The pre-scans of OFF and PLY files (mesh_scan.h): each reads the file once more than CGAL
// does, and allocates nothing the file does not hold.
#include "ref/scene/mesh_scan.h"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

namespace lfm {

bool parse_mesh_number(std::string_view tok, double& v) {
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e;
}

namespace {

// A count or an index as CGAL's integer read takes it whole: digits only. A token such as "0."
// or "1e2" would be a number to parse_mesh_number, but CGAL's read stops inside it and takes
// the rest for the next value (and it rejects a count written "+3": measured).
bool parse_mesh_count(std::string_view tok, double& v) {
  if (tok.empty() || !std::all_of(tok.begin(), tok.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  return parse_mesh_number(tok, v);
}

}  // namespace

std::vector<std::string_view> split_whitespace(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

namespace {

// The colour values CGAL converts to unsigned char (File_scanner_OFF.h scan_color): one is a
// colour-map index, three or four are integers in [0, 255] or fractions in [0, 1] (times 255);
// anything else overflows the conversion (undefined), and two values make it read a third
// that is not there. Empty when `values` are fine.
std::string colour_problem(const std::vector<std::string_view>& values) {
  if (values.empty()) return "";
  if (values.size() == 2) return "2 colour values (give 1, 3 or 4)";
  std::vector<double> v;
  for (std::size_t k = 0; k < std::min<std::size_t>(values.size(), 3); ++k) {
    double x;
    if (!parse_mesh_number(values[k], x) || !std::isfinite(x)) return "colour value '" + std::string(values[k]) + "' is not a number";
    v.push_back(x);
  }
  const bool integers = std::all_of(v.begin(), v.end(), [](double x) { return x == std::floor(x); });
  for (double x : v)
    if (x < 0 || x > (integers ? 255.0 : 1.0))
      return "colour values must be integers in [0, 255] or fractions in [0, 1]";
  return "";
}

}  // namespace

// It accepts what CGAL accepts for the common variants (OFF, COFF, NOFF, CNOFF, STOFF;
// trailing colour or normal values), reading line by line; when CGAL rejects a file it also
// names the line (CGAL says nothing).
std::optional<std::string> text_off_problem(const std::string& path) {
  std::ifstream in(path);
  if (!in) return "cannot open the file (does it exist and is it readable?)";
  std::string line;
  std::size_t line_no = 0;
  auto next_tokens = [&](std::vector<std::string_view>& toks, std::string& store) -> bool {
    while (std::getline(in, store)) {
      ++line_no;
      auto hash = store.find('#');
      if (hash != std::string::npos) store.resize(hash);
      toks = split_whitespace(store);
      if (!toks.empty()) return true;
    }
    return false;
  };
  std::vector<std::string_view> toks;
  if (!next_tokens(toks, line)) return "empty file";
  std::size_t t = 0;
  const std::string head(toks[0]);
  if (head.size() >= 3 && head.compare(head.size() - 3, 3, "OFF") == 0) {
    t = 1;
    if (head.find('4') != std::string::npos || head.find('n') != std::string::npos)
      return "line " + std::to_string(line_no) + ": OFF variant '" + head +
             "' (4D or n-dimensional) is not supported";
  }
  if (toks.size() <= t) {
    if (!next_tokens(toks, line)) return "missing the vertex/face counts line";
    t = 0;
  }
  // All three counts, alone, each written as an integer: CGAL reads the edge count as an int
  // and doubles it (2 * edges overflows above 2^30), without it would read the first coordinate
  // as the edge count, and it reads what follows the counts on their line as the first vertex,
  // including the rest of a count its integer read stops in ("0." leaves "."; found by fuzzing).
  double nvd = 0, nfd = 0, ned = 0;
  if (toks.size() != t + 3 || !parse_mesh_count(toks[t], nvd) || !parse_mesh_count(toks[t + 1], nfd) ||
      !parse_mesh_count(toks[t + 2], ned))
    return "line " + std::to_string(line_no) + ": expected the counts 'vertices faces edges'";
  if (nvd > static_cast<double>(kMaxMeshElements) || nfd > static_cast<double>(kMaxMeshElements) ||
      ned > static_cast<double>(kMaxMeshElements))
    return "line " + std::to_string(line_no) + ": more than " + std::to_string(kMaxMeshElements) +
           " vertices, faces or edges (kMaxMeshElements; a damaged header?)";
  const auto nv = static_cast<std::size_t>(nvd), nf = static_cast<std::size_t>(nfd);
  // Colours follow the coordinates (plain COFF only: normals and texture coordinates would come
  // first) and every variant with C follows the face's indices.
  const bool face_colours = head.find('C') != std::string::npos, vertex_colours = head == "COFF";
  if (face_colours && !vertex_colours)
    return "OFF variant '" + head + "' (colours with normals or texture coordinates) is not supported; COFF is";
  // CGAL decides that vertices (faces) have colours at the first one that has them and then
  // reads colour values from every later one: all must have as many (File_scanner_OFF.h).
  std::optional<std::size_t> vertex_colour_count, face_colour_count;
  const auto same_count = [](std::optional<std::size_t>& first, std::size_t n) {
    if (!first) first = n;
    return *first == n;
  };
  for (std::size_t i = 0; i < nv; ++i) {
    if (!next_tokens(toks, line))
      return "file ends after " + std::to_string(i) + " of " + std::to_string(nv) +
             " vertices (header line promises more)";
    if (toks.size() < 3)
      return "line " + std::to_string(line_no) + ": vertex " + std::to_string(i) +
             " has fewer than 3 coordinates";
    for (int k = 0; k < 3; ++k) {
      double v;
      if (!parse_mesh_number(toks[k], v) || !std::isfinite(v))
        return "line " + std::to_string(line_no) + ": vertex " + std::to_string(i) +
               " coordinate " + "xyz"[k] + " = '" + std::string(toks[k]) +
               "' is not a finite number";
    }
    if (vertex_colours) {
      if (const std::string c = colour_problem({toks.begin() + 3, toks.end()}); !c.empty())
        return "line " + std::to_string(line_no) + ": vertex " + std::to_string(i) + ": " + c;
      if (!same_count(vertex_colour_count, toks.size() - 3))
        return "line " + std::to_string(line_no) + ": vertex " + std::to_string(i) + " has " +
               std::to_string(toks.size() - 3) + " colour values, vertex 0 " + std::to_string(*vertex_colour_count) +
               " (every vertex needs as many)";
    }
  }
  for (std::size_t i = 0; i < nf; ++i) {
    if (!next_tokens(toks, line))
      return "file ends after " + std::to_string(i) + " of " + std::to_string(nf) +
             " faces (header line promises more)";
    double nd;
    if (!parse_mesh_count(toks[0], nd) || nd > static_cast<double>(kMaxFaceCorners) ||
        toks.size() < 1 + static_cast<std::size_t>(nd))
      return "line " + std::to_string(line_no) + ": face " + std::to_string(i) +
             " does not list as many corner indices as it declares";
    for (std::size_t k = 0; k < static_cast<std::size_t>(nd); ++k) {
      double idx;
      if (!parse_mesh_count(toks[1 + k], idx) || idx >= nvd)
        return "line " + std::to_string(line_no) + ": face " + std::to_string(i) + " corner " +
               std::to_string(k) + " index '" + std::string(toks[1 + k]) +
               "' is not a vertex index in [0, " + std::to_string(nv) + ")";
    }
    if (face_colours) {
      const std::size_t first = 1 + static_cast<std::size_t>(nd);
      if (const std::string c = colour_problem({toks.begin() + static_cast<std::ptrdiff_t>(first), toks.end()}); !c.empty())
        return "line " + std::to_string(line_no) + ": face " + std::to_string(i) + ": " + c;
      if (!same_count(face_colour_count, toks.size() - first))
        return "line " + std::to_string(line_no) + ": face " + std::to_string(i) + " has " +
               std::to_string(toks.size() - first) + " colour values, face 0 " + std::to_string(*face_colour_count) +
               " (every face needs as many)";
    }
  }
  return std::nullopt;
}

namespace {

// The OFF header as CGAL's File_header_OFF reads it: '#' comment lines, the keyword (a
// character and the letters and digits after it), then, after white space and comments,
// either the counts or the word BINARY, whose line ends the header.
struct OffHeader {
  std::string keyword;
  bool binary = false;
  std::size_t data = 0;  // where the binary data starts
};

OffHeader off_header(std::string_view b) {
  OffHeader h;
  std::size_t i = 0;
  auto skip_space = [&] {
    while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
  };
  auto skip_comments = [&] {
    for (skip_space(); i < b.size() && b[i] == '#'; skip_space())
      while (i < b.size() && b[i] != '\n') ++i;
  };
  skip_comments();
  if (i >= b.size()) return h;
  h.keyword.push_back(b[i++]);
  while (i < b.size() && std::isalnum(static_cast<unsigned char>(b[i]))) h.keyword.push_back(b[i++]);
  skip_comments();
  const std::size_t word = i;
  while (i < b.size() && std::isalnum(static_cast<unsigned char>(b[i]))) ++i;
  if (b.substr(word, i - word) != "BINARY") return h;
  h.binary = true;
  const std::size_t eol = b.find('\n', i);
  h.data = eol == std::string_view::npos ? b.size() : eol + 1;
  return h;
}

std::int64_t big_endian_int32(std::string_view b, std::size_t at) {
  const auto u = [&](std::size_t k) { return static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + k])); };
  return static_cast<std::int32_t>((u(0) << 24) | (u(1) << 16) | (u(2) << 8) | u(3));
}

}  // namespace

bool is_binary_off(std::string_view bytes) { return off_header(bytes).binary; }

std::optional<std::string> binary_off_problem(std::string_view b) {
  const OffHeader h = off_header(b);
  if (!h.binary) return "not a binary OFF file";
  if (h.keyword != "OFF")
    return "binary OFF variant '" + h.keyword + "' is not supported (lfm reads plain OFF BINARY; "
           "write the mesh as text OFF or PLY)";
  std::size_t at = h.data;
  const auto remaining = [&] { return static_cast<long long>(b.size() - at); };
  if (remaining() < 12) return "binary OFF: the file ends inside the counts (vertices, faces, edges)";
  const std::int64_t nv = big_endian_int32(b, at), nf = big_endian_int32(b, at + 4), ne = big_endian_int32(b, at + 8);
  at += 12;
  // The edge count too: CGAL doubles it as an int (File_header_OFF_impl.h: 2 * n_h).
  if (nv < 0 || nf < 0 || ne < 0 || nv > kMaxMeshElements || nf > kMaxMeshElements || ne > kMaxMeshElements)
    return "binary OFF: counts " + std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces and " +
           std::to_string(ne) + " edges: each must be in [0, " + std::to_string(kMaxMeshElements) +
           "] (kMaxMeshElements; a damaged header?)";
  if (nv * 12 > remaining())
    return "binary OFF: " + std::to_string(nv) + " vertices need " + std::to_string(nv * 12) + " bytes, the file has " +
           std::to_string(remaining()) + " after the counts (truncated or damaged?)";
  at += static_cast<std::size_t>(nv) * 12;
  for (std::int64_t f = 0; f < nf; ++f) {
    if (remaining() < 4)
      return "binary OFF: the file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces (truncated?)";
    const std::int64_t n = big_endian_int32(b, at);
    at += 4;
    if (n < 0 || n > kMaxFaceCorners || n * 4 > remaining())
      return "binary OFF: face " + std::to_string(f) + " claims " + std::to_string(n) + " corners; at most " +
             std::to_string(kMaxFaceCorners) + " (kMaxFaceCorners) and " + std::to_string(remaining() / 4) +
             " the file still holds (damaged?)";
    for (std::int64_t k = 0; k < n; ++k, at += 4) {
      const std::int64_t idx = big_endian_int32(b, at);
      if (idx < 0 || idx >= nv)
        return "binary OFF: face " + std::to_string(f) + " corner " + std::to_string(k) + " index " +
               std::to_string(idx) + " is not a vertex index in [0, " + std::to_string(nv) + ")";
    }
  }
  return std::nullopt;
}

namespace {

// A PLY property: a scalar of `size` bytes, or a list whose count is a `count_size`-byte
// integer (signed or not) followed by that many `size`-byte entries.
struct PlyProperty {
  bool list = false;
  int size = 0;
  bool is_signed = false;
  bool is_integer = false;
  int count_size = 0;
  bool count_signed = false;
  std::string name;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::size_t line = 0;
  std::vector<PlyProperty> properties;
};

// The types CGAL's PLY reader knows (PLY_reader.h TRY_TO_GENERATE_PROPERTY): size in bytes, 0
// when unknown; `is_signed` and `is_integer` as the type is.
int ply_type_size(std::string_view t, bool* is_signed = nullptr, bool* is_integer = nullptr) {
  struct Type {
    const char* a;
    const char* b;
    int size;
    bool is_signed, is_integer;
  };
  static const Type types[] = {{"char", "int8", 1, true, true},      {"uchar", "uint8", 1, false, true},
                               {"short", "int16", 2, true, true},    {"ushort", "uint16", 2, false, true},
                               {"int", "int32", 4, true, true},      {"uint", "uint32", 4, false, true},
                               {"float", "float32", 4, true, false}, {"double", "float64", 8, true, false}};
  for (const Type& ty : types)
    if (t == ty.a || t == ty.b) {
      if (is_signed) *is_signed = ty.is_signed;
      if (is_integer) *is_integer = ty.is_integer;
      return ty.size;
    }
  return 0;
}

// Whether CGAL's ASCII read of a value of this type takes `tok` whole. It reads with the
// stream's operator>> (PLY_reader.h PLY_read_number::read_ascii); on a token that is not such a
// value it sets badbit and goes on, every later read then fails and returns its variable
// uninitialized: a list count that sizes m_buffer (a 4.69 GB allocation, fuzz-found). So each
// token must be one value: an integer type's digits (a '-' for a signed type) within the
// type's range, a float type's finite number within its range. The type's range, for the
// 1-byte types too (CGAL reads them as a short and casts).
bool ply_ascii_value_fits(std::string_view tok, int size, bool is_signed, bool is_integer) {
  if (tok.empty()) return false;
  if (!is_integer) {
    const char* b = tok.data();
    const char* e = tok.data() + tok.size();
    if (*b == '+') ++b;
    if (b == e || !(std::isdigit(static_cast<unsigned char>(*b)) || *b == '-' || *b == '.')) return false;
    if (size == 4) {
      float f = 0;
      const auto [p, ec] = std::from_chars(b, e, f);
      return ec == std::errc() && p == e && std::isfinite(f);
    }
    double d = 0;
    const auto [p, ec] = std::from_chars(b, e, d);
    return ec == std::errc() && p == e && std::isfinite(d);
  }
  const std::size_t digits_from = (is_signed && tok[0] == '-') ? 1 : 0;
  if (digits_from == tok.size() ||
      !std::all_of(tok.begin() + static_cast<std::ptrdiff_t>(digits_from), tok.end(),
                   [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  long long v = 0;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (ec != std::errc() || p != tok.data() + tok.size()) return false;
  const int bits = 8 * size;
  const long long lo = is_signed ? -(1LL << (bits - 1)) : 0;
  const long long hi = is_signed ? (1LL << (bits - 1)) - 1 : (1LL << bits) - 1;
  return v >= lo && v <= hi;
}

// A token as a message quotes it: its first 40 bytes (a damaged file's token may be long).
std::string shown_token(std::string_view tok) {
  constexpr std::size_t kShown = 40;
  std::string shown = "'";
  shown.append(tok.substr(0, kShown));
  shown.append(tok.size() > kShown ? "...'" : "'");
  return shown;
}

// The type a problem message names for a token that does not fit it.
std::string ply_type_words(int size, bool is_signed, bool is_integer) {
  if (!is_integer) return size == 4 ? "a finite float" : "a finite double";
  return std::string("an integer of ") + (is_signed ? "the signed " : "the unsigned ") + std::to_string(8 * size) +
         "-bit range (digits" + (is_signed ? ", an optional '-')" : " only)");
}

std::int64_t read_count(std::string_view b, std::size_t at, int size, bool is_signed, bool big_endian) {
  std::uint64_t u = 0;
  for (int k = 0; k < size; ++k) {
    const std::uint64_t byte = static_cast<unsigned char>(b[at + (big_endian ? k : size - 1 - k)]);
    u = (u << 8) | byte;
  }
  if (is_signed && size < 8 && (u >> (8 * size - 1)) != 0) return static_cast<std::int64_t>(u) - (std::int64_t{1} << (8 * size));
  return static_cast<std::int64_t>(u);
}

}  // namespace

std::optional<std::string> ply_problem(std::string_view b) {
  // The header, line by line up to end_header.
  enum class Format { ascii, little, big } format = Format::ascii;
  std::vector<PlyElement> elements;
  std::size_t at = 0, line_no = 0;
  bool ended = false;
  while (at < b.size() && !ended) {
    const std::size_t eol = b.find('\n', at);
    const std::string_view line = b.substr(at, (eol == std::string_view::npos ? b.size() : eol) - at);
    at = eol == std::string_view::npos ? b.size() : eol + 1;
    ++line_no;
    const std::vector<std::string_view> t = split_whitespace(line);
    const std::string where = "line " + std::to_string(line_no) + ": ";
    if (line_no == 1) {
      if (t.empty() || t[0] != "ply") return where + "not a PLY file (the first line must be 'ply')";
      continue;
    }
    if (line_no == 2) {
      if (t.size() < 3) return where + "expected 'format ascii|binary_little_endian|binary_big_endian VERSION'";
      if (t[1] == "ascii") format = Format::ascii;
      else if (t[1] == "binary_little_endian") format = Format::little;
      else if (t[1] == "binary_big_endian") format = Format::big;
      else return where + "unknown format '" + std::string(t[1]) + "'";
      continue;
    }
    if (t.empty()) return where + "an empty header line";
    if (t[0] == "element") {
      double n = -1;
      if (t.size() < 3 || !parse_mesh_number(t[2], n) || n < 0 || n != std::floor(n))
        return where + "expected 'element NAME COUNT' with a count of 0 or more";
      if (n > static_cast<double>(kMaxMeshElements))
        return where + "element '" + std::string(t[1]) + "' claims " + std::string(t[2]) + " items, more than " +
               std::to_string(kMaxMeshElements) + " (kMaxMeshElements; a damaged header?)";
      elements.push_back({std::string(t[1]), static_cast<long long>(n), line_no, {}});
    } else if (t[0] == "property") {
      if (elements.empty()) return where + "a property before any element";
      PlyProperty p;
      if (t.size() >= 2 && t[1] == "list") {
        bool is_integer = false;
        if (t.size() < 5) return where + "expected 'property list COUNT_TYPE ENTRY_TYPE NAME'";
        p.list = true;
        p.count_size = ply_type_size(t[2], &p.count_signed, &is_integer);
        p.size = ply_type_size(t[3], &p.is_signed, &p.is_integer);
        if (p.count_size == 0 || !is_integer || p.size == 0)
          return where + "list types '" + std::string(t[2]) + " " + std::string(t[3]) +
                 "': the count must be an integer type and both types known (char, uchar, short, ushort, int, "
                 "uint, float, double)";
        p.name = std::string(t[4]);
      } else {
        if (t.size() < 3) return where + "expected 'property TYPE NAME'";
        p.size = ply_type_size(t[1], &p.is_signed, &p.is_integer);
        if (p.size == 0) return where + "unknown property type '" + std::string(t[1]) + "'";
        p.name = std::string(t[2]);
      }
      // CGAL reads a vertex's x, y and z as float or double and dereferences the cast without a
      // check (PLY_reader.h PLY_element::assign): any other type would be a null call.
      const std::string& el = elements.back().name;
      if ((el == "vertex" || el == "vertices") && (p.name == "x" || p.name == "y" || p.name == "z") &&
          (p.list || (t[1] != "float" && t[1] != "float32" && t[1] != "double" && t[1] != "float64")))
        return where + "vertex property '" + p.name + "' must be a float or double";
      elements.back().properties.push_back(p);
    } else if (t[0] == "end_header") {
      ended = true;
    }  // comment, obj_info and other lines: CGAL skips them too
  }
  if (!ended) return "no 'end_header' line (truncated header?)";
  for (const PlyElement& e : elements)
    if (e.count > 0 && e.properties.empty())
      return "line " + std::to_string(e.line) + ": element '" + e.name + "' claims " + std::to_string(e.count) +
             " items but has no property (nothing in the file backs them)";

  // The data: every item of every element, each property's bytes (or tokens) present.
  const auto item_name = [](const PlyElement& e, long long i, const PlyProperty& p) {
    return "element '" + e.name + "' item " + std::to_string(i) + " property '" + p.name + "'";
  };
  if (format == Format::ascii) {
    // The data begin on the line after end_header; `data_line` counts the line of each token.
    std::size_t data_line = line_no + 1;
    const auto next_token = [&](std::string_view& tok) {
      while (at < b.size() && std::isspace(static_cast<unsigned char>(b[at]))) {
        if (b[at] == '\n') ++data_line;
        ++at;
      }
      const std::size_t start = at;
      while (at < b.size() && !std::isspace(static_cast<unsigned char>(b[at]))) ++at;
      tok = b.substr(start, at - start);
      return !tok.empty();
    };
    const auto at_line = [&] { return "line " + std::to_string(data_line) + ": "; };
    std::string_view tok;
    for (const PlyElement& e : elements)
      for (long long i = 0; i < e.count; ++i)
        for (const PlyProperty& p : e.properties) {
          if (!next_token(tok)) return "the file ends inside " + item_name(e, i, p) + " (truncated?)";
          if (!p.list) {
            if (!ply_ascii_value_fits(tok, p.size, p.is_signed, p.is_integer))
              return at_line() + item_name(e, i, p) + ": " + shown_token(tok) + " is not " +
                     ply_type_words(p.size, p.is_signed, p.is_integer);
            continue;
          }
          if (!ply_ascii_value_fits(tok, p.count_size, p.count_signed, true))
            return at_line() + item_name(e, i, p) + ": the list count " + shown_token(tok) + " is not " +
                   ply_type_words(p.count_size, p.count_signed, true);
          long long n = -1;
          std::from_chars(tok.data(), tok.data() + tok.size(), n);
          if (n < 0 || n > kMaxFaceCorners)
            return at_line() + item_name(e, i, p) + ": the list count " + shown_token(tok) + " is not in [0, " +
                   std::to_string(kMaxFaceCorners) + "] (kMaxFaceCorners)";
          for (long long k = 0; k < n; ++k) {
            if (!next_token(tok))
              return item_name(e, i, p) + " claims " + std::to_string(n) + " entries, the file ends after " +
                     std::to_string(k) + " (truncated or damaged?)";
            if (!ply_ascii_value_fits(tok, p.size, p.is_signed, p.is_integer))
              return at_line() + item_name(e, i, p) + " entry " + std::to_string(k) + ": " + shown_token(tok) +
                     " is not " + ply_type_words(p.size, p.is_signed, p.is_integer);
          }
        }
    return std::nullopt;
  }
  const bool big = format == Format::big;
  for (const PlyElement& e : elements)
    for (long long i = 0; i < e.count; ++i)
      for (const PlyProperty& p : e.properties) {
        const std::size_t left = b.size() - at;
        if (!p.list) {
          if (left < static_cast<std::size_t>(p.size)) return "the file ends inside " + item_name(e, i, p) + " (truncated?)";
          at += static_cast<std::size_t>(p.size);
          continue;
        }
        if (left < static_cast<std::size_t>(p.count_size))
          return "the file ends inside " + item_name(e, i, p) + "'s count (truncated?)";
        const std::int64_t n = read_count(b, at, p.count_size, p.count_signed, big);
        at += static_cast<std::size_t>(p.count_size);
        const long long room = static_cast<long long>((left - static_cast<std::size_t>(p.count_size)) / p.size);
        if (n < 0 || n > kMaxFaceCorners || n > room)
          return item_name(e, i, p) + " claims " + std::to_string(n) + " entries; at most " +
                 std::to_string(kMaxFaceCorners) + " (kMaxFaceCorners) and " + std::to_string(room) +
                 " the file still holds (truncated or damaged?)";
        at += static_cast<std::size_t>(n) * static_cast<std::size_t>(p.size);
      }
  return std::nullopt;
}

}  // namespace lfm
