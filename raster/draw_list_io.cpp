#include "raster/draw_list_io.h"

#include "raster/atomic_file.h"

#include <bit>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <system_error>

namespace lfm::raster {

namespace {

// Significant digits of clear_depth in the header: 9 decimal digits identify every binary32
// value (FLT_DECIMAL_DIG), see the format description in the header file.
constexpr int kFloatDecimalDigits = 9;
// A header line longer than this is garbage (the longest valid line, "viewport" with four
// 6-character integers, has 36 characters); it keeps error messages short.
constexpr std::size_t kMaxHeaderLine = 200;
// Fixed sizes of the payload records (the format description in the header file).
constexpr std::uint64_t kPositionBytes = 16;
constexpr std::uint64_t kTriangleBytes = 12;
constexpr std::uint64_t kTextureFixedBytes = 10;
constexpr std::uint64_t kPassFixedBytes = 24;
constexpr std::uint64_t kTexCoordBytes = 8;
constexpr std::uint64_t kMaxCount = std::numeric_limits<std::uint32_t>::max();

// ---------------------------------------------------------------------------------------------
// Writing.

class PayloadWriter {
 public:
  explicit PayloadWriter(std::uint8_t* out) : p_(out) {}
  void u8(std::uint8_t v) { *p_++ = v; }
  void u32(std::uint32_t v) {
    p_[0] = static_cast<std::uint8_t>(v);
    p_[1] = static_cast<std::uint8_t>(v >> 8);
    p_[2] = static_cast<std::uint8_t>(v >> 16);
    p_[3] = static_cast<std::uint8_t>(v >> 24);
    p_ += 4;
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void bytes(const std::uint8_t* src, std::size_t n) {
    if (n) std::memcpy(p_, src, n);
    p_ += n;
  }
  std::uint8_t* position() const { return p_; }

 private:
  std::uint8_t* p_;
};

std::string format_float(float v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general,
                               kFloatDecimalDigits);
  return std::string(buf, r.ptr);
}

std::string header_text(const DrawList& list) {
  std::string h;
  auto line = [&h](std::string_view key, std::initializer_list<std::string> values) {
    h += key;
    for (const std::string& v : values) h += ' ' + v;
    h += '\n';
  };
  using std::to_string;
  line(kDrawListMagic, {to_string(kDrawListFormatVersion)});
  line("framebuffer", {to_string(list.width), to_string(list.height)});
  line("viewport", {to_string(list.viewport.x), to_string(list.viewport.y),
                    to_string(list.viewport.width), to_string(list.viewport.height)});
  line("clear_color", {to_string(list.clear_color[0]), to_string(list.clear_color[1]),
                       to_string(list.clear_color[2]), to_string(list.clear_color[3])});
  line("clear_depth", {format_float(list.clear_depth)});
  line("positions", {to_string(list.positions.size())});
  line("triangles", {to_string(list.triangles.size())});
  line("textures", {to_string(list.textures.size())});
  line("passes", {to_string(list.passes.size())});
  h += "end\n";
  return h;
}

std::uint64_t payload_size(const DrawList& list) {
  std::uint64_t n = kPositionBytes * list.positions.size() + kTriangleBytes * list.triangles.size();
  for (const Texture& t : list.textures) n += kTextureFixedBytes + t.texels.size();
  for (const Pass& p : list.passes)
    n += kPassFixedBytes + 4 * p.triangles.size() +
         kTexCoordBytes * (p.texcoord0.size() + p.texcoord1.size());
  return n;
}

// ---------------------------------------------------------------------------------------------
// Reading.

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw std::runtime_error(name + ": " + what);
}

// Splits the header line by line; every line must end with LF.
class HeaderReader {
 public:
  HeaderReader(const std::uint8_t* data, std::size_t size, const std::string& name)
      : data_(data), size_(size), name_(name) {}

  // The tokens of the next line, after checking its key and token count. `form` is how the
  // line should look, for the message.
  std::vector<std::string_view> line(std::string_view key, std::size_t values,
                                     std::string_view form) {
    ++line_number_;
    const std::size_t start = pos_;
    std::size_t end = start;
    while (end < size_ && data_[end] != '\n' && end - start <= kMaxHeaderLine) ++end;
    if (end - start > kMaxHeaderLine)
      fail_line("line is longer than " + std::to_string(kMaxHeaderLine) +
                " characters; expected '" + std::string(form) + "'" + not_a_drawlist());
    if (end == size_)
      fail_line("the file ends before this line ends (truncated?); expected '" +
                std::string(form) + "'");
    const std::string_view text(reinterpret_cast<const char*>(data_ + start), end - start);
    pos_ = end + 1;
    for (char c : text)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
        fail_line(std::string(c == '\r' ? "carriage return (CRLF line ends?)" : "non-ASCII or control byte") +
                  " in the line; expected '" + std::string(form) + "'" + not_a_drawlist());
    std::vector<std::string_view> tokens;
    std::size_t i = 0;
    while (true) {
      const std::size_t sp = text.find(' ', i);
      tokens.push_back(text.substr(i, sp == std::string_view::npos ? std::string_view::npos : sp - i));
      if (sp == std::string_view::npos) break;
      i = sp + 1;
    }
    for (std::string_view t : tokens)
      if (t.empty())
        fail_line("empty token (tokens are separated by exactly one space): '" +
                  std::string(text) + "'");
    if (tokens[0] != key)
      fail_line("expected '" + std::string(form) + "', found '" + std::string(text) + "'" +
                (line_number_ == 1 ? " (not an lfm draw-list file?)" : ""));
    if (tokens.size() != values + 1)
      fail_line("expected '" + std::string(form) + "' (" + std::to_string(values) +
                " values), found '" + std::string(text) + "'");
    return tokens;
  }

  // A decimal integer without '+' or leading zeros, in [lo, hi].
  std::int64_t integer(std::string_view token, std::string_view what, std::int64_t lo,
                       std::int64_t hi) {
    const std::string_view digits = token.substr(token[0] == '-' ? 1 : 0);
    bool ok = !digits.empty() && (digits.size() == 1 || digits[0] != '0') &&
              !(token[0] == '-' && digits == "0");
    std::int64_t v = 0;
    if (ok) {
      const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
      ok = r.ec == std::errc() && r.ptr == token.data() + token.size();
    }
    if (!ok)
      fail_line(std::string(what) + " '" + std::string(token) +
                "' is not a decimal integer (no '+', no leading zeros)");
    if (v < lo || v > hi)
      fail_line(std::string(what) + " " + std::string(token) + " is outside " +
                std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  }

  float real(std::string_view token, std::string_view what) {
    float v = 0;
    const auto r = std::from_chars(token.data(), token.data() + token.size(), v,
                                   std::chars_format::general);
    if (r.ec != std::errc() || r.ptr != token.data() + token.size())
      fail_line(std::string(what) + " '" + std::string(token) + "' is not a decimal number");
    return v;
  }

  std::size_t position() const { return pos_; }

  [[noreturn]] void fail_line(const std::string& what) {
    fail(name_, "header line " + std::to_string(line_number_) + ": " + what);
  }

 private:
  std::string not_a_drawlist() const {
    return line_number_ == 1 ? " (not an lfm draw-list file?)" : "";
  }
  const std::uint8_t* data_;
  std::size_t size_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_number_ = 0;
};

// Reads the payload; need() checks that enough bytes remain before the unchecked reads.
class PayloadReader {
 public:
  PayloadReader(const std::uint8_t* data, std::size_t size, std::size_t start,
                const std::string& name)
      : data_(data), size_(size), pos_(start), start_(start), name_(name) {}

  std::uint64_t remaining() const { return size_ - pos_; }

  // `what` is called only to build the message.
  template <class What>
  void need(std::uint64_t bytes, What&& what) {
    if (bytes > remaining())
      fail(name_, "truncated: " + what() + " needs " + std::to_string(bytes) +
                      " bytes at payload offset " + std::to_string(pos_ - start_) + ", " +
                      std::to_string(remaining()) + " remain");
  }

  std::uint8_t u8() { return data_[pos_++]; }
  std::uint32_t u32() {
    const std::uint8_t* p = data_ + pos_;
    pos_ += 4;
    return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
           std::uint32_t{p[3]} << 24;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  float f32() { return std::bit_cast<float>(u32()); }
  void bytes(std::uint8_t* dst, std::size_t n) {
    if (n) std::memcpy(dst, data_ + pos_, n);
    pos_ += n;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_, start_;
  const std::string& name_;
};

struct Counts {
  std::uint64_t positions = 0, triangles = 0, textures = 0, passes = 0;
};

DrawList read_header(HeaderReader& h, Counts& counts) {
  DrawList list;
  constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();
  constexpr std::int64_t kMinInt = std::numeric_limits<int>::min();
  {
    const auto t = h.line(kDrawListMagic, 1, "lfm-drawlist 1");
    const std::int64_t version =
        h.integer(t[1], "format version", 0, std::numeric_limits<std::int64_t>::max());
    if (version != kDrawListFormatVersion)
      h.fail_line("format version " + std::string(t[1]) + " is not supported (this reader reads "
                  "version " + std::to_string(kDrawListFormatVersion) + ")");
  }
  {
    const auto t = h.line("framebuffer", 2, "framebuffer W H");
    list.width = static_cast<int>(h.integer(t[1], "framebuffer width", 0, kMaxInt));
    list.height = static_cast<int>(h.integer(t[2], "framebuffer height", 0, kMaxInt));
  }
  {
    const auto t = h.line("viewport", 4, "viewport X Y W H");
    list.viewport.x = static_cast<int>(h.integer(t[1], "viewport x", kMinInt, kMaxInt));
    list.viewport.y = static_cast<int>(h.integer(t[2], "viewport y", kMinInt, kMaxInt));
    list.viewport.width = static_cast<int>(h.integer(t[3], "viewport width", 0, kMaxInt));
    list.viewport.height = static_cast<int>(h.integer(t[4], "viewport height", 0, kMaxInt));
  }
  {
    const auto t = h.line("clear_color", 4, "clear_color R G B A");
    static const char* const kChannel[] = {"clear_color red", "clear_color green",
                                           "clear_color blue", "clear_color alpha"};
    for (int c = 0; c < 4; ++c)
      list.clear_color[c] = static_cast<std::uint8_t>(h.integer(t[1 + c], kChannel[c], 0, 255));
  }
  {
    const auto t = h.line("clear_depth", 1, "clear_depth D");
    list.clear_depth = h.real(t[1], "clear_depth");
  }
  counts.positions = static_cast<std::uint64_t>(
      h.integer(h.line("positions", 1, "positions N")[1], "positions count", 0, kMaxCount));
  counts.triangles = static_cast<std::uint64_t>(
      h.integer(h.line("triangles", 1, "triangles N")[1], "triangles count", 0, kMaxCount));
  counts.textures = static_cast<std::uint64_t>(
      h.integer(h.line("textures", 1, "textures N")[1], "textures count", 0, kMaxCount));
  counts.passes = static_cast<std::uint64_t>(
      h.integer(h.line("passes", 1, "passes N")[1], "passes count", 0, kMaxCount));
  h.line("end", 0, "end");
  return list;
}

std::string at_texture(std::uint64_t i) { return "texture " + std::to_string(i); }
std::string at_pass(std::uint64_t i) { return "pass " + std::to_string(i); }

void read_payload(PayloadReader& r, const Counts& counts, DrawList& list,
                  const std::string& name) {
  // Sections with fixed-size records: all bytes checked before the allocation.
  r.need(counts.positions * kPositionBytes,
         [&] { return "positions (" + std::to_string(counts.positions) + " records of 16 bytes)"; });
  list.positions.resize(counts.positions);
  for (ClipPosition& p : list.positions) {
    p.x = r.f32();
    p.y = r.f32();
    p.z = r.f32();
    p.w = r.f32();
  }
  r.need(counts.triangles * kTriangleBytes,
         [&] { return "triangles (" + std::to_string(counts.triangles) + " records of 12 bytes)"; });
  list.triangles.resize(counts.triangles);
  for (auto& t : list.triangles)
    for (std::uint32_t& v : t) v = r.u32();

  // Variable-size records: the smallest possible size of all of them first, so that a huge
  // count cannot reserve memory the file does not back.
  r.need(counts.textures * kTextureFixedBytes, [&] {
    return "textures (" + std::to_string(counts.textures) + ", at least 10 bytes each)";
  });
  list.textures.resize(counts.textures);
  for (std::uint64_t i = 0; i < counts.textures; ++i) {
    Texture& tex = list.textures[i];
    r.need(kTextureFixedBytes, [&] { return at_texture(i) + " header"; });
    const std::uint32_t w = r.u32(), h = r.u32();
    const std::uint8_t format = r.u8(), filter = r.u8();
    if (w < 1 || h < 1 || w > static_cast<std::uint32_t>(kMaxTextureSize) ||
        h > static_cast<std::uint32_t>(kMaxTextureSize))
      fail(name, at_texture(i) + ": size " + std::to_string(w) + "x" + std::to_string(h) +
                     " is outside 1.." + std::to_string(kMaxTextureSize) + " per side");
    if (format > static_cast<std::uint8_t>(TextureFormat::bc1))
      fail(name, at_texture(i) + ": format " + std::to_string(format) +
                     " is not 0 (rgb8), 1 (rgba8) or 2 (bc1)");
    if (filter > static_cast<std::uint8_t>(Filter::bilinear))
      fail(name, at_texture(i) + ": filter " + std::to_string(filter) +
                     " is not 0 (nearest) or 1 (bilinear)");
    tex.width = static_cast<int>(w);
    tex.height = static_cast<int>(h);
    tex.format = static_cast<TextureFormat>(format);
    tex.filter = static_cast<Filter>(filter);
    const std::uint64_t n = tex.texel_bytes();
    r.need(n, [&] {
      if (tex.format == TextureFormat::bc1)
        return at_texture(i) + " bc1 blocks (" + std::to_string((w + 3) / 4) + "x" +
               std::to_string((h + 3) / 4) + " blocks of 8 bytes)";
      return at_texture(i) + " texels (" + std::to_string(w) + "x" + std::to_string(h) + "x" +
             std::to_string(tex.channels()) + ")";
    });
    tex.texels.resize(n);
    r.bytes(tex.texels.data(), n);
  }

  r.need(counts.passes * kPassFixedBytes, [&] {
    return "passes (" + std::to_string(counts.passes) + ", at least 24 bytes each)";
  });
  list.passes.resize(counts.passes);
  for (std::uint64_t i = 0; i < counts.passes; ++i) {
    Pass& pass = list.passes[i];
    r.need(kPassFixedBytes, [&] { return at_pass(i) + " header"; });
    const std::uint64_t n = r.u32();
    pass.texture0 = r.i32();
    pass.texture1 = r.i32();
    const std::uint8_t combine = r.u8(), scale = r.u8(), blend = r.u8(), depth = r.u8();
    const std::uint64_t m0 = r.u32(), m1 = r.u32();
    if (combine > static_cast<std::uint8_t>(Combine::modulate))
      fail(name, at_pass(i) + ": combine " + std::to_string(combine) +
                     " is not 0 (texture0) or 1 (modulate)");
    if (scale != 1 && scale != 2 && scale != 4)
      fail(name, at_pass(i) + ": rgb_scale " + std::to_string(scale) + " is not 1, 2 or 4");
    if (blend > static_cast<std::uint8_t>(Blend::reverse_subtract))
      fail(name, at_pass(i) + ": blend " + std::to_string(blend) +
                     " is not 0 (none), 1 (add) or 2 (reverse_subtract)");
    if (depth > static_cast<std::uint8_t>(DepthMode::equal))
      fail(name, at_pass(i) + ": depth " + std::to_string(depth) +
                     " is not 0 (off), 1 (less_write) or 2 (equal)");
    pass.combine = static_cast<Combine>(combine);
    pass.rgb_scale = scale;
    pass.blend = static_cast<Blend>(blend);
    pass.depth = static_cast<DepthMode>(depth);
    if (m0 != 3 * n)
      fail(name, at_pass(i) + ": texcoord0 has " + std::to_string(m0) + " entries, expected " +
                     std::to_string(3 * n) + " (3 per triangle, " + std::to_string(n) +
                     " triangles)");
    if (pass.combine == Combine::modulate && m1 != 3 * n)
      fail(name, at_pass(i) + ": texcoord1 has " + std::to_string(m1) + " entries, expected " +
                     std::to_string(3 * n) + " (3 per triangle, " + std::to_string(n) +
                     " triangles; combine is modulate)");
    r.need(4 * n, [&] { return at_pass(i) + " triangles (" + std::to_string(n) + ")"; });
    pass.triangles.resize(n);
    for (std::uint32_t& t : pass.triangles) t = r.u32();
    auto coords = [&](std::vector<TexCoord>& tc, std::uint64_t m, int unit) {
      r.need(kTexCoordBytes * m, [&] {
        return at_pass(i) + " texcoord" + std::to_string(unit) + " (" + std::to_string(m) + ")";
      });
      tc.resize(m);
      for (TexCoord& c : tc) {
        c.s = r.f32();
        c.t = r.f32();
      }
    };
    coords(pass.texcoord0, m0, 0);
    coords(pass.texcoord1, m1, 1);
  }
  if (r.remaining() != 0)
    fail(name, std::to_string(r.remaining()) +
                   " bytes after the last pass (the file is longer than its header says)");
}

}  // namespace

std::vector<std::uint8_t> encode_draw_list(const DrawList& list) {
  if (std::string e = validate(list); !e.empty())
    throw std::invalid_argument("cannot encode an invalid draw list: " + e);
  for (std::size_t i = 0; i < list.passes.size(); ++i)
    if (list.passes[i].texcoord1.size() > kMaxCount)
      throw std::invalid_argument("cannot encode pass " + std::to_string(i) +
                                  ": texcoord1 has more than 2^32 - 1 entries");
  if (list.positions.size() > kMaxCount || list.triangles.size() > kMaxCount ||
      list.textures.size() > kMaxCount || list.passes.size() > kMaxCount)
    throw std::invalid_argument("cannot encode a draw list with more than 2^32 - 1 elements "
                                "in one section");
  const std::string header = header_text(list);
  std::vector<std::uint8_t> out(header.size() + payload_size(list));
  std::memcpy(out.data(), header.data(), header.size());
  PayloadWriter w(out.data() + header.size());
  for (const ClipPosition& p : list.positions) {
    w.f32(p.x);
    w.f32(p.y);
    w.f32(p.z);
    w.f32(p.w);
  }
  for (const auto& t : list.triangles)
    for (std::uint32_t v : t) w.u32(v);
  for (const Texture& tex : list.textures) {
    w.u32(static_cast<std::uint32_t>(tex.width));
    w.u32(static_cast<std::uint32_t>(tex.height));
    w.u8(static_cast<std::uint8_t>(tex.format));
    w.u8(static_cast<std::uint8_t>(tex.filter));
    w.bytes(tex.texels.data(), tex.texels.size());
  }
  for (const Pass& pass : list.passes) {
    w.u32(static_cast<std::uint32_t>(pass.triangles.size()));
    w.i32(pass.texture0);
    w.i32(pass.texture1);
    w.u8(static_cast<std::uint8_t>(pass.combine));
    w.u8(static_cast<std::uint8_t>(pass.rgb_scale));
    w.u8(static_cast<std::uint8_t>(pass.blend));
    w.u8(static_cast<std::uint8_t>(pass.depth));
    w.u32(static_cast<std::uint32_t>(pass.texcoord0.size()));
    w.u32(static_cast<std::uint32_t>(pass.texcoord1.size()));
    for (std::uint32_t t : pass.triangles) w.u32(t);
    for (const TexCoord& c : pass.texcoord0) {
      w.f32(c.s);
      w.f32(c.t);
    }
    for (const TexCoord& c : pass.texcoord1) {
      w.f32(c.s);
      w.f32(c.t);
    }
  }
  if (w.position() != out.data() + out.size())
    throw std::logic_error("encode_draw_list: payload size mismatch");
  return out;
}

DrawList decode_draw_list(const std::uint8_t* data, std::size_t size,
                          const std::string& name_for_errors) {
  if (data == nullptr && size != 0) fail(name_for_errors, "no data");
  const std::string& name = name_for_errors;
  HeaderReader h(data, size, name);
  Counts counts;
  DrawList list = read_header(h, counts);
  PayloadReader r(data, size, h.position(), name);
  read_payload(r, counts, list, name);
  if (std::string e = validate(list); !e.empty()) fail(name, "invalid draw list: " + e);
  return list;
}

void write_draw_list(const DrawList& list, const std::string& path) {
  const std::vector<std::uint8_t> bytes = encode_draw_list(list);
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

DrawList read_draw_list(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0 || !in) throw std::runtime_error("cannot read " + path + ": cannot size the file");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (in.gcount() != size) throw std::runtime_error("cannot read " + path + ": read failed");
  return decode_draw_list(bytes.data(), bytes.size(), path);
}

}  // namespace lfm::raster
