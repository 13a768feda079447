// Draw-list files (raster/draw_list_io.h): random lists read back bit for bit, the layout as
// documented (an independent reader written from the header comment), executing a read-back
// list gives the same framebuffer, and damaged files (every truncation, random byte changes,
// header mistakes) are refused with a message naming the file and the element, never a crash.
#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "raster/profile.h"

#include <doctest/doctest.h>

#include <unistd.h>

#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace lfm::raster;

namespace {

// ---- random lists -------------------------------------------------------------------------

// Our own conversions of raw 64-bit draws (std distributions are implementation-defined).
struct Random {
  explicit Random(std::uint64_t seed) : rng(seed) {}
  std::mt19937_64 rng;
  std::uint64_t below(std::uint64_t n) { return rng() % n; }
  int between(int lo, int hi) { return lo + static_cast<int>(below(static_cast<std::uint64_t>(hi - lo + 1))); }
  double unit() { return static_cast<double>(rng() >> 11) * 0x1p-53; }
  float range(double lo, double hi) { return static_cast<float>(lo + (hi - lo) * unit()); }
  bool chance(double p) { return unit() < p; }
};

// Values a writer must keep bit for bit.
float special_float(Random& r) {
  static const std::uint32_t kBits[] = {
      0x80000000u,  // -0
      0x00000001u,  // smallest denormal
      0x807fffffu,  // largest negative denormal
      0x7f7fffffu,  // FLT_MAX
      0x3f800001u,  // 1 + ulp
  };
  return std::bit_cast<float>(kBits[r.below(std::size(kBits))]);
}

// NaN payloads and infinities are allowed in positions (setup drops such triangles).
float special_position(Random& r) {
  static const std::uint32_t kBits[] = {0x7fc12345u, 0xffa00001u, 0x7f800000u, 0xff800000u};
  return r.chance(0.5) ? std::bit_cast<float>(kBits[r.below(std::size(kBits))]) : special_float(r);
}

// A valid list. `renderable`: clip positions near the view volume, pass 0 LESS with writes and
// later passes EQUAL with additive blending (LFM's scheme), so executing it covers pixels.
// Otherwise every field takes random values, unused fields included.
DrawList random_list(std::uint64_t seed, bool renderable) {
  Random r(seed);
  DrawList list;
  list.width = r.between(8, 72);
  list.height = r.between(8, 72);
  if (r.chance(renderable ? 0.7 : 0.5)) {
    list.viewport = {0, 0, list.width, list.height};
  } else if (renderable) {
    const int w = r.between(list.width / 2, list.width), h = r.between(list.height / 2, list.height);
    list.viewport = {r.between(0, list.width - w), r.between(0, list.height - h), w, h};
  } else {
    list.viewport = {r.between(-20, 20), r.between(-20, 20), r.between(1, 90), r.between(1, 90)};
  }
  for (auto& c : list.clear_color) c = static_cast<std::uint8_t>(r.below(256));
  // Renderable: far enough that LESS passes; otherwise also denormals and -0.
  list.clear_depth = renderable      ? r.range(0.75, 1.0)
                     : r.chance(0.2) ? std::bit_cast<float>(0x00000001u)
                     : r.chance(0.2) ? -0.0f
                                     : static_cast<float>(r.unit());
  const int npos = r.between(3, 40);
  for (int i = 0; i < npos; ++i) {
    ClipPosition p;
    p.w = r.range(0.5, 3.0);
    p.x = r.range(-1.3, 1.3) * p.w;
    p.y = r.range(-1.3, 1.3) * p.w;
    p.z = r.range(-1.0, 1.0) * p.w;
    if (!renderable && r.chance(0.1)) p.x = special_position(r);
    if (!renderable && r.chance(0.1)) p.w = special_position(r);
    list.positions.push_back(p);
  }
  const int ntri = r.between(1, 30);
  for (int i = 0; i < ntri; ++i) {
    // Renderable: three distinct corners; otherwise repeated corners too (zero area).
    const auto v0 = static_cast<std::uint32_t>(r.below(npos));
    const auto v1 = renderable ? (v0 + 1 + r.below(npos - 1)) % npos : r.below(npos);
    auto v2 = static_cast<std::uint32_t>(r.below(npos));
    while (renderable && (v2 == v0 || v2 == v1)) v2 = static_cast<std::uint32_t>(r.below(npos));
    list.triangles.push_back({v0, static_cast<std::uint32_t>(v1), v2});
  }
  const int ntex = r.between(1, 4);
  for (int i = 0; i < ntex; ++i) {
    Texture t;
    t.width = r.between(1, 9);
    t.height = r.between(1, 9);
    t.format = r.chance(0.5) ? TextureFormat::rgb8 : TextureFormat::rgba8;
    if (r.chance(0.25)) t.format = TextureFormat::bc1;
    t.filter = r.chance(0.5) ? Filter::nearest : Filter::bilinear;
    t.texels.resize(t.texel_bytes());
    for (auto& b : t.texels) b = static_cast<std::uint8_t>(r.below(renderable ? 96 : 256));
    list.textures.push_back(std::move(t));
  }
  const int npass = r.between(1, 6);
  static const int kScales[] = {1, 2, 4};
  auto coords = [&](std::size_t n) {
    std::vector<TexCoord> tc(n);
    for (auto& c : tc) {
      c.s = r.chance(0.05) ? special_float(r) : r.range(-0.5, 1.5);
      c.t = r.range(-0.5, 1.5);
    }
    return tc;
  };
  for (int k = 0; k < npass; ++k) {
    Pass p;
    if (renderable && k > 0) {
      p.triangles = list.passes[0].triangles;  // EQUAL passes redraw pass 0's triangles
    } else {
      const int n = r.between(renderable ? 1 : 0, 2 * ntri);
      for (int i = 0; i < n; ++i) p.triangles.push_back(static_cast<std::uint32_t>(r.below(ntri)));
    }
    p.texture0 = static_cast<int>(r.below(ntex));
    p.combine = r.chance(0.5) ? Combine::texture0 : Combine::modulate;
    p.texcoord0 = coords(3 * p.triangles.size());
    if (p.combine == Combine::modulate) {
      p.texture1 = static_cast<int>(r.below(ntex));
      p.texcoord1 = coords(3 * p.triangles.size());
    } else if (!renderable) {
      // Unused by rendering but part of the list: kept by the file too.
      p.texture1 = r.between(-5, 1000);
      p.texcoord1 = coords(r.below(7));
    }
    p.rgb_scale = kScales[r.below(3)];
    if (renderable) {
      p.blend = k == 0 ? Blend::none : r.chance(0.8) ? Blend::add : Blend::reverse_subtract;
      p.depth = k == 0 ? DepthMode::less_write : DepthMode::equal;
    } else {
      p.blend = static_cast<Blend>(r.below(3));
      p.depth = static_cast<DepthMode>(r.below(3));
    }
    list.passes.push_back(std::move(p));
  }
  REQUIRE(validate(list) == "");
  return list;
}

// ---- comparison ---------------------------------------------------------------------------

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

// Empty when equal in every field (floats bit for bit), else the first difference.
std::string first_difference(const DrawList& a, const DrawList& b) {
  if (a.width != b.width || a.height != b.height) return "framebuffer size";
  if (a.viewport.x != b.viewport.x || a.viewport.y != b.viewport.y ||
      a.viewport.width != b.viewport.width || a.viewport.height != b.viewport.height)
    return "viewport";
  if (a.clear_color != b.clear_color) return "clear_color";
  if (!same_bits(a.clear_depth, b.clear_depth)) return "clear_depth";
  if (a.positions.size() != b.positions.size()) return "positions count";
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    const ClipPosition &p = a.positions[i], &q = b.positions[i];
    if (!same_bits(p.x, q.x) || !same_bits(p.y, q.y) || !same_bits(p.z, q.z) || !same_bits(p.w, q.w))
      return "position " + std::to_string(i);
  }
  if (a.triangles != b.triangles) return "triangles";
  if (a.textures.size() != b.textures.size()) return "textures count";
  for (std::size_t i = 0; i < a.textures.size(); ++i) {
    const Texture &s = a.textures[i], &t = b.textures[i];
    if (s.width != t.width || s.height != t.height || s.format != t.format ||
        s.filter != t.filter || s.texels != t.texels)
      return "texture " + std::to_string(i);
  }
  if (a.passes.size() != b.passes.size()) return "passes count";
  for (std::size_t i = 0; i < a.passes.size(); ++i) {
    const Pass &p = a.passes[i], &q = b.passes[i];
    const std::string at = "pass " + std::to_string(i) + " ";
    if (p.triangles != q.triangles) return at + "triangles";
    if (p.texture0 != q.texture0 || p.texture1 != q.texture1) return at + "textures";
    if (p.combine != q.combine || p.rgb_scale != q.rgb_scale || p.blend != q.blend ||
        p.depth != q.depth)
      return at + "state";
    for (int unit = 0; unit < 2; ++unit) {
      const auto &s = unit ? p.texcoord1 : p.texcoord0, &t = unit ? q.texcoord1 : q.texcoord0;
      if (s.size() != t.size()) return at + "texcoord" + std::to_string(unit) + " count";
      for (std::size_t k = 0; k < s.size(); ++k)
        if (!same_bits(s[k].s, t[k].s) || !same_bits(s[k].t, t[k].t))
          return at + "texcoord" + std::to_string(unit) + " entry " + std::to_string(k);
    }
  }
  return {};
}

std::string error_of(const std::vector<std::uint8_t>& bytes, const std::string& name) {
  try {
    decode_draw_list(bytes.data(), bytes.size(), name);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return {};
}

// ---- an independent reader, written from the format description in draw_list_io.h --------

struct SpecReader {
  const std::vector<std::uint8_t>& b;
  std::size_t at = 0;
  std::uint32_t u32() {
    REQUIRE(at + 4 <= b.size());
    std::uint32_t v = 0;
    for (int k = 3; k >= 0; --k) v = v << 8 | b[at + k];
    at += 4;
    return v;
  }
  float f32() { return std::bit_cast<float>(u32()); }
  std::uint8_t u8() {
    REQUIRE(at < b.size());
    return b[at++];
  }
  std::string line() {
    const std::size_t end = std::string(b.begin() + at, b.end()).find('\n');
    REQUIRE(end != std::string::npos);
    std::string s(b.begin() + at, b.begin() + at + end);
    at += end + 1;
    return s;
  }
};

// Parses the file as the documentation describes it; records where each pass begins.
DrawList spec_decode(const std::vector<std::uint8_t>& bytes, std::size_t* header_size = nullptr,
                     std::vector<std::size_t>* pass_offsets = nullptr,
                     std::vector<std::size_t>* texture_offsets = nullptr) {
  SpecReader r{bytes};
  DrawList l;
  REQUIRE(r.line() == "lfm-drawlist 1");
  REQUIRE(std::sscanf(r.line().c_str(), "framebuffer %d %d", &l.width, &l.height) == 2);
  REQUIRE(std::sscanf(r.line().c_str(), "viewport %d %d %d %d", &l.viewport.x, &l.viewport.y,
                      &l.viewport.width, &l.viewport.height) == 4);
  int c[4];
  REQUIRE(std::sscanf(r.line().c_str(), "clear_color %d %d %d %d", &c[0], &c[1], &c[2], &c[3]) == 4);
  for (int k = 0; k < 4; ++k) l.clear_color[k] = static_cast<std::uint8_t>(c[k]);
  // The documentation's claim: reading a double and rounding it to binary32 is exact.
  double depth = 0;
  REQUIRE(std::sscanf(r.line().c_str(), "clear_depth %lf", &depth) == 1);
  l.clear_depth = static_cast<float>(depth);
  unsigned long np, nt, nx, ns;
  REQUIRE(std::sscanf(r.line().c_str(), "positions %lu", &np) == 1);
  REQUIRE(std::sscanf(r.line().c_str(), "triangles %lu", &nt) == 1);
  REQUIRE(std::sscanf(r.line().c_str(), "textures %lu", &nx) == 1);
  REQUIRE(std::sscanf(r.line().c_str(), "passes %lu", &ns) == 1);
  REQUIRE(r.line() == "end");
  if (header_size) *header_size = r.at;
  for (unsigned long i = 0; i < np; ++i) {
    ClipPosition p;
    p.x = r.f32(), p.y = r.f32(), p.z = r.f32(), p.w = r.f32();
    l.positions.push_back(p);
  }
  for (unsigned long i = 0; i < nt; ++i) {
    std::array<std::uint32_t, 3> t;
    for (auto& v : t) v = r.u32();
    l.triangles.push_back(t);
  }
  for (unsigned long i = 0; i < nx; ++i) {
    if (texture_offsets) texture_offsets->push_back(r.at);
    Texture t;
    t.width = static_cast<int>(r.u32());
    t.height = static_cast<int>(r.u32());
    const std::uint8_t format = r.u8();
    t.format = static_cast<TextureFormat>(format);
    t.filter = static_cast<Filter>(r.u8());
    // 0 rgb8, 1 rgba8: width height C bytes; 2 bc1: 8 bytes per 4x4 block, partial ones too.
    const std::size_t blocks = static_cast<std::size_t>((t.width + 3) / 4) * ((t.height + 3) / 4);
    t.texels.resize(format == 2 ? blocks * 8 : static_cast<std::size_t>(t.width) * t.height * (format == 1 ? 4 : 3));
    for (auto& v : t.texels) v = r.u8();
    l.textures.push_back(std::move(t));
  }
  for (unsigned long i = 0; i < ns; ++i) {
    if (pass_offsets) pass_offsets->push_back(r.at);
    Pass p;
    const std::uint32_t n = r.u32();
    p.texture0 = static_cast<std::int32_t>(r.u32());
    p.texture1 = static_cast<std::int32_t>(r.u32());
    p.combine = static_cast<Combine>(r.u8());
    p.rgb_scale = r.u8();
    p.blend = static_cast<Blend>(r.u8());
    p.depth = static_cast<DepthMode>(r.u8());
    const std::uint32_t m0 = r.u32(), m1 = r.u32();
    for (std::uint32_t k = 0; k < n; ++k) p.triangles.push_back(r.u32());
    for (std::uint32_t k = 0; k < m0; ++k) p.texcoord0.push_back({r.f32(), r.f32()});
    for (std::uint32_t k = 0; k < m1; ++k) p.texcoord1.push_back({r.f32(), r.f32()});
    l.passes.push_back(std::move(p));
  }
  REQUIRE(r.at == bytes.size());
  return l;
}

// Evaluation order of braced initializers is left to right, so {r.f32(), r.f32()} reads s, t.

// A small renderable list for the truncation and fuzz tests: at least 2 textures and 3
// passes; a clear depth whose text the header tests can extend.
DrawList small_list() {
  for (std::uint64_t seed = 7;; ++seed) {
    DrawList l = random_list(seed, true);
    if (l.passes.size() >= 3 && l.textures.size() >= 2) {
      l.clear_depth = 0.75f;
      return l;
    }
  }
}

std::filesystem::path scratch_dir() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("lfm_draw_list_io_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("draw-list files: random lists read back bit for bit, through memory and files") {
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    CAPTURE(seed);
    const DrawList list = random_list(seed, seed % 2 == 0);
    const std::vector<std::uint8_t> bytes = encode_draw_list(list);
    CHECK(first_difference(list, decode_draw_list(bytes.data(), bytes.size(), "mem")) == "");
    // The independent reader agrees with the documentation, field by field.
    CHECK(first_difference(list, spec_decode(bytes)) == "");
    // Deterministic: the same list gives the same bytes.
    CHECK(encode_draw_list(list) == bytes);
  }
  const auto dir = scratch_dir();
  for (std::uint64_t seed = 100; seed < 105; ++seed) {
    const DrawList list = random_list(seed, false);
    const std::string path = (dir / ("list" + std::to_string(seed) + ".drawlist")).string();
    write_draw_list(list, path);
    CHECK(first_difference(list, read_draw_list(path)) == "");
  }
  // Only the files themselves remain: the temporaries were renamed.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    CHECK(e.path().extension() == ".drawlist");
    ++files;
  }
  CHECK(files == 5);
  std::filesystem::remove_all(dir);
}

TEST_CASE("draw-list files: the documented bytes, little-endian, header text") {
  DrawList l;
  l.width = 4, l.height = 2;
  l.viewport = {-1, 0, 4, 2};
  l.clear_color = {1, 2, 3, 255};
  l.clear_depth = 0.5f;
  l.positions = {{1.0f, -0.0f, 0.0f, 1.0f}, {0, 1, 0, 1}, {1, 1, 0, 1}};
  l.triangles = {{0, 1, 2}};
  Texture t;
  t.width = 1, t.height = 1, t.format = TextureFormat::rgba8, t.filter = Filter::bilinear;
  t.texels = {10, 20, 30, 40};
  l.textures = {t};
  Pass p;
  p.triangles = {0};
  p.texture0 = 0;
  p.texcoord0 = {{0, 0}, {1, 0}, {0, 1}};
  p.rgb_scale = 2;
  p.blend = Blend::add;
  p.depth = DepthMode::equal;
  l.passes = {p};
  const std::vector<std::uint8_t> b = encode_draw_list(l);
  const std::string header =
      "lfm-drawlist 1\nframebuffer 4 2\nviewport -1 0 4 2\nclear_color 1 2 3 255\n"
      "clear_depth 0.5\npositions 3\ntriangles 1\ntextures 1\npasses 1\nend\n";
  REQUIRE(b.size() == header.size() + 3 * 16 + 12 + (10 + 4) + (24 + 4 + 3 * 8));
  CHECK(std::string(b.begin(), b.begin() + header.size()) == header);
  const std::uint8_t* q = b.data() + header.size();
  // x = 1.0f = 0x3f800000, y = -0 = 0x80000000, least significant byte first.
  const std::uint8_t position0[] = {0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x80};
  CHECK(std::memcmp(q, position0, sizeof position0) == 0);
  q += 3 * 16 + 12;
  const std::uint8_t texture0[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 10, 20, 30, 40};
  CHECK(std::memcmp(q, texture0, sizeof texture0) == 0);
  q += sizeof texture0;
  // n = 1, texture0 = 0, texture1 = -1, combine 0, scale 2, blend 1, depth 2, m0 = 3, m1 = 0.
  const std::uint8_t pass0[] = {1, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff,
                                0, 2, 1, 2, 3, 0, 0, 0, 0, 0, 0, 0};
  CHECK(std::memcmp(q, pass0, sizeof pass0) == 0);
}

TEST_CASE("draw-list files: clear_depth text is exact for every kind of binary32 in [0, 1]") {
  const std::uint32_t bits[] = {0x00000000u, 0x80000000u, 0x00000001u, 0x007fffffu,
                                0x00800000u, 0x3dcccccdu, 0x3effffffu, 0x3f7fffffu,
                                0x3f800000u, 0x33800001u};
  Random r(99);
  std::vector<float> values;
  for (std::uint32_t v : bits) values.push_back(std::bit_cast<float>(v));
  for (int k = 0; k < 2000; ++k)
    values.push_back(std::bit_cast<float>(static_cast<std::uint32_t>(r.below(0x3f800001u))));
  DrawList l = random_list(3, true);
  for (float v : values) {
    l.clear_depth = v;
    const std::vector<std::uint8_t> b = encode_draw_list(l);
    CHECK(same_bits(decode_draw_list(b.data(), b.size(), "mem").clear_depth, v));
    CHECK(same_bits(spec_decode(b).clear_depth, v));  // through a double, as documented
  }
}

TEST_CASE("draw-list files: executing the read-back list gives identical framebuffers") {
  int covered_frames = 0;
  for (std::uint64_t seed = 200; seed < 212; ++seed) {
    CAPTURE(seed);
    const DrawList list = random_list(seed, true);
    const std::vector<std::uint8_t> bytes = encode_draw_list(list);
    const DrawList back = decode_draw_list(bytes.data(), bytes.size(), "mem");
    for (const Profile* profile : all_profiles())
      for (Executor ex : {Executor::plain, Executor::fused}) {
        CAPTURE(profile->name);
        const Framebuffer a = execute(list, *profile, {ex, 1});
        const Framebuffer b = execute(back, *profile, {ex, 2});
        CHECK(a.color == b.color);
        CHECK(a.depth == b.depth);
        CHECK(a.writes == b.writes);
        if (profile == &profile_exact() && ex == Executor::plain) {
          std::size_t written = 0;
          for (std::uint8_t w : a.writes) written += w != 0;
          covered_frames += written > 0;
        }
      }
  }
  // The comparison must be over real frames, not empty ones.
  CHECK(covered_frames >= 8);
}

TEST_CASE("draw-list files: every truncation is refused with a message") {
  const std::vector<std::uint8_t> bytes = encode_draw_list(small_list());
  std::size_t header_size = 0;
  spec_decode(bytes, &header_size);
  int header_errors = 0, payload_errors = 0;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    CAPTURE(n);
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + n);
    const std::string e = error_of(cut, "cut.drawlist");
    REQUIRE(e.rfind("cut.drawlist: ", 0) == 0);
    if (n < header_size) {
      CHECK(e.find("header line") != std::string::npos);
      ++header_errors;
    } else {
      CHECK(e.find("truncated: ") != std::string::npos);
      ++payload_errors;
    }
  }
  CHECK(header_errors == static_cast<int>(header_size));
  CHECK(payload_errors > 100);
  // Longer than the header says.
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  CHECK(error_of(longer, "x") == "x: 1 bytes after the last pass (the file is longer than its header says)");
}

TEST_CASE("draw-list files: random byte changes are refused or read consistently, never a crash") {
  const std::vector<DrawList> lists = {small_list(), random_list(8, false)};
  std::vector<std::vector<std::uint8_t>> encoded;
  std::vector<std::size_t> header_sizes;
  for (const DrawList& l : lists) {
    encoded.push_back(encode_draw_list(l));
    header_sizes.push_back(0);
    spec_decode(encoded.back(), &header_sizes.back());
  }
  Random r(20240607);
  int refused = 0, accepted = 0, executed = 0;
  for (int m = 0; m < 3000; ++m) {
    const std::size_t which = static_cast<std::size_t>(m) % lists.size();
    const std::size_t header_size = header_sizes[which];
    std::vector<std::uint8_t> bytes = encoded[which];
    const int changes = r.between(1, 4);
    bool header_touched = false;
    for (int k = 0; k < changes; ++k) {
      const std::size_t at = r.below(bytes.size());
      header_touched |= at < header_size;
      if (r.chance(0.5))
        bytes[at] ^= static_cast<std::uint8_t>(1u << r.below(8));
      else
        bytes[at] = static_cast<std::uint8_t>(r.below(256));
    }
    DrawList back;
    try {
      back = decode_draw_list(bytes.data(), bytes.size(), "flip.drawlist");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).rfind("flip.drawlist: ", 0) == 0);
      ++refused;
      continue;
    }
    // Accepted: a valid list, and the same bytes again when written (the payload has one
    // encoding per list; the header's decimal may be spelled differently).
    ++accepted;
    CHECK(validate(back) == "");
    const std::vector<std::uint8_t> again = encode_draw_list(back);
    if (!header_touched) CHECK(again == bytes);
    CHECK(first_difference(back, decode_draw_list(again.data(), again.size(), "again")) == "");
    if (static_cast<long>(back.width) * back.height <= 128 * 128 && executed < 300) {
      execute(back, profile_exact(), {Executor::plain, 1});
      ++executed;
    }
  }
  MESSAGE("refused ", refused, ", accepted ", accepted, ", executed ", executed);
  CHECK(refused > 1000);
  CHECK(accepted > 100);
}

TEST_CASE("draw-list files: header and payload errors name the line or element") {
  const DrawList list = small_list();
  const std::vector<std::uint8_t> bytes = encode_draw_list(list);
  std::size_t header_size = 0;
  std::vector<std::size_t> pass_at, texture_at;
  spec_decode(bytes, &header_size, &pass_at, &texture_at);
  const std::string header(bytes.begin(), bytes.begin() + header_size);
  const std::vector<std::uint8_t> payload(bytes.begin() + header_size, bytes.end());

  auto with_header = [&](const std::string& from, const std::string& to) {
    std::string h = header;
    const std::size_t at = h.find(from);
    REQUIRE(at != std::string::npos);
    h.replace(at, from.size(), to);
    std::vector<std::uint8_t> b(h.begin(), h.end());
    b.insert(b.end(), payload.begin(), payload.end());
    return error_of(b, "h.drawlist");
  };
  auto contains = [](const std::string& e, const std::string& part) {
    INFO(e);
    CHECK(e.find(part) != std::string::npos);
  };
  contains(with_header("lfm-drawlist 1", "lfm-drawlist 2"),
           "h.drawlist: header line 1: format version 2 is not supported");
  contains(with_header("lfm-drawlist 1", "P6"), "header line 1: expected 'lfm-drawlist 1'");
  contains(with_header("lfm-drawlist 1\n", "lfm-drawlist 1\r\n"), "header line 1: carriage return");
  contains(with_header("framebuffer ", "framebuffer  "), "header line 2: empty token");
  contains(with_header("\nviewport ", "\nviewport 01 "), "header line 3: expected 'viewport X Y W H' (4 values)");
  {
    const std::size_t a = header.find("\nclear_color "), b = header.find('\n', a + 1);
    contains(with_header(header.substr(a, b - a), "\nclear_color 0 256 0 0"),
             "header line 4: clear_color green 256 is outside 0..255");
  }
  contains(with_header("\nclear_depth ", "\nclear_depth x"), "header line 5: clear_depth 'x");
  contains(with_header("\npositions ", "\npositions -"), "header line 6: positions count -");
  contains(with_header("\npositions ", "\npositions 0"), "header line 6: positions count '0");
  contains(with_header("\ntriangles ", "\ntextures "), "header line 7: expected 'triangles N'");
  contains(with_header("\npasses ", "\npasses 9999999999"), "header line 9: passes count 9999999999");
  contains(with_header("\nend\n", "\nend \n"), "header line 10: empty token");
  contains(with_header("\nend\n", "\nEND\n"), "header line 10: expected 'end'");
  contains(with_header("\nclear_depth ", "\nclear_depth 2"), "h.drawlist: invalid draw list: clear_depth");
  // Counts larger than the file: refused before anything is allocated for them.
  contains(with_header("\npositions ", "\npositions 4294967"),
           "truncated: positions (4294967");
  contains(with_header("\ntextures ", "\ntextures 4294967"), "truncated: textures (4294967");

  auto with_byte = [&](std::size_t at, std::uint8_t v) {
    std::vector<std::uint8_t> b = bytes;
    b[at] = v;
    return error_of(b, "p.drawlist");
  };
  REQUIRE(pass_at.size() >= 2);
  contains(with_byte(pass_at[1] + 12, 7), "p.drawlist: pass 1: combine 7 is not 0 (texture0) or 1 (modulate)");
  contains(with_byte(pass_at[1] + 13, 3), "p.drawlist: pass 1: rgb_scale 3 is not 1, 2 or 4");
  contains(with_byte(pass_at[0] + 14, 3), "pass 0: blend 3 is not");
  contains(with_byte(pass_at[0] + 15, 9), "pass 0: depth 9 is not");
  contains(with_byte(pass_at[1] + 16, bytes[pass_at[1] + 16] ^ 1), "pass 1: texcoord0 has ");
  contains(with_byte(pass_at[0] + 4, 99), "invalid draw list: pass 0: texture0 index 99 is out of range");
  contains(with_byte(texture_at[0] + 8, 3), "p.drawlist: texture 0: format 3 is not 0 (rgb8), 1 (rgba8) or 2 (bc1)");
  contains(with_byte(texture_at[0] + 9, 5), "texture 0: filter 5 is not");
  contains(with_byte(texture_at[0] + 3, 1), "texture 0: size 16777");
  REQUIRE(list.textures[0].width < 256);  // its width is the low byte alone
  contains(with_byte(texture_at[0], 0), "texture 0: size 0x");  // the lower bound: 1 texel
  contains(with_byte(pass_at[0] + 24, 0xee), "invalid draw list: pass 0: triangle ");
  contains(with_byte(header_size + list.positions.size() * 16 + 2, 0x7f),
           "invalid draw list: triangle 0 corner 0: vertex index");
}

TEST_CASE("draw-list files: I/O errors name the path, invalid lists are not written") {
  const DrawList list = small_list();
  const std::string missing = "/nonexistent-folder-lfm/x.drawlist";
  CHECK_THROWS_WITH_AS(write_draw_list(list, missing), doctest::Contains(missing.c_str()), std::runtime_error);
  CHECK_THROWS_WITH_AS(read_draw_list(missing), doctest::Contains(missing.c_str()), std::runtime_error);
  DrawList bad = list;
  bad.passes[0].rgb_scale = 3;
  CHECK_THROWS_WITH_AS(encode_draw_list(bad), doctest::Contains("rgb_scale 3"), std::invalid_argument);
  CHECK_THROWS_AS(decode_draw_list(nullptr, 0, "empty"), std::runtime_error);
}
