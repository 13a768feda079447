// BC1 decoding (raster/bc1.h): every decode variant against an independent statement of its
// documented rule, over every channel pair in both modes and every one of the 65,536 colours
// as an endpoint; the block and texel layout; the executors sampling a bc1 texture exactly as
// the rgb8 texture of its decode; profiles, validation and draw-list files. The seeded faults
// (the 2/3 colour rounded the wrong way, the 3-colour mode ignored, blocks addressed
// transposed) are tests/mutants/mutants.txt lines that these checks catch.
#include "raster/bc1.h"
#include "raster/decoded_textures.h"
#include "raster/draw_list_io.h"
#include "raster/execute.h"
#include "raster/profile.h"
#ifdef LFM_WITH_GL
#include "ref/gl/random_scenes.h"
#endif

#include <doctest/doctest.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace lfm::raster;

namespace {

// floor(n / d) for d > 0 and n of either sign.
int floor_div(int n, int d) { return n >= 0 ? n / d : -((-n + d - 1) / d); }

// The integer nearest to n / d (n >= 0, d > 0), the larger on a tie, found by search over
// 0..255 rather than by a rounding formula.
int nearest(int n, int d) {
  int best = 0;
  for (int k = 1; k <= 255; ++k)
    if (std::abs(k * d - n) <= std::abs(best * d - n)) best = k;
  return best;
}

// The documented rule of each variant (raster/bc1.h gives the sources), for one channel:
// palette entry `index` from endpoint values a (color0) and b (color1) of `bits` bits, in the
// 4-colour mode (`four`: color0 > color1) or the 3-colour mode.
int expected_channel(Bc1Decode decode, int a, int b, int bits, bool four, int index) {
  const int m = (1 << bits) - 1;
  // Bit replication: the n bits, then their top 8 - n bits once more.
  const int A = (a << (8 - bits)) | (a >> (2 * bits - 8));
  const int B = (b << (8 - bits)) | (b >> (2 * bits - 8));
  if (index == 3 && !four) return 0;  // black, in every variant
  switch (decode) {
    case Bc1Decode::ext_spec:
      // 255 times the real value a / m, b / m, (2a + b) / 3m, (a + 2b) / 3m or (a + b) / 2m.
      if (index == 0) return nearest(255 * a, m);
      if (index == 1) return nearest(255 * b, m);
      if (!four) return nearest(255 * (a + b), 2 * m);
      return index == 2 ? nearest(255 * (2 * a + b), 3 * m) : nearest(255 * (a + 2 * b), 3 * m);
    case Bc1Decode::mesa_softpipe:
    case Bc1Decode::swiftshader:
      if (index < 2) return index == 0 ? A : B;
      if (!four) return (A + B) / 2;
      return index == 2 ? (2 * A + B) / 3 : (A + 2 * B) / 3;
    case Bc1Decode::mesa_llvmpipe:
      // 85/256 and 170/256 of the way from A to B, floored; the midpoint rounded up.
      if (index < 2) return index == 0 ? A : B;
      if (!four) return (A + B + 1) / 2;
      return A + floor_div((index == 2 ? 85 : 170) * (B - A), 256);
    case Bc1Decode::nvidia: {
      if (bits == 5) {
        if (index < 2) return 66 * (index == 0 ? a : b) / 8;  // rgbcx's 8.25 v, truncated
        if (!four) return (a + b) * 33 / 8;
        return index == 2 ? (2 * a + b) * 22 / 8 : (a + 2 * b) * 22 / 8;
      }
      if (index < 2) return index == 0 ? A : B;
      const int g0 = index == 3 ? B : A, g1 = index == 3 ? A : B, d = g1 - g0;
      return (256 * g0 + d / 4 + 128 + (four ? 80 : 128) * d) / 256;
    }
    case Bc1Decode::amd:
      if (index < 2) return index == 0 ? A : B;
      if (!four) return (A + B + 1) / 2;
      return index == 2 ? (43 * A + 21 * B + 32) / 64 : (21 * A + 43 * B + 32) / 64;
  }
  return -1;
}

// A block with colours c0, c1 and texel k at index k % 4.
std::array<std::uint8_t, 8> block_of(int c0, int c1) {
  return {static_cast<std::uint8_t>(c0 & 255), static_cast<std::uint8_t>(c0 >> 8),
          static_cast<std::uint8_t>(c1 & 255), static_cast<std::uint8_t>(c1 >> 8),
          0xe4, 0xe4, 0xe4, 0xe4};  // 0b11100100: indices 0, 1, 2, 3 in each byte
}

// Palette entries (4 indices x 3 channels) of the block (c0, c1) where decode_bc1_block differs
// from the documented rule.
int block_mismatches(Bc1Decode decode, int c0, int c1) {
  std::uint8_t rgb[16][3];
  decode_bc1_block(block_of(c0, c1).data(), decode, rgb);
  const bool four = c0 > c1;
  const int shift[3] = {11, 5, 0}, bits[3] = {5, 6, 5};
  int bad = 0;
  for (int c = 0; c < 3; ++c) {
    const int mask = (1 << bits[c]) - 1;
    const int a = (c0 >> shift[c]) & mask, b = (c1 >> shift[c]) & mask;
    for (int index = 0; index < 4; ++index)
      bad += rgb[index][c] != expected_channel(decode, a, b, bits[c], four, index);
  }
  return bad;
}

// The endpoint pairs that reach every case: each channel's palette depends only on its two
// values and the mode, so for each channel, each pair of its values and each mode the pair
// can have, one block (other channels set to decide the mode); and every 16-bit colour v as
// color0 with color1 = v (equal endpoints), v - 1 and v + 1 (the mode boundary) and 65535 - v.
std::vector<std::array<int, 2>> endpoint_pairs() {
  std::vector<std::array<int, 2>> pairs;
  const int shift[3] = {11, 5, 0}, bits[3] = {5, 6, 5};
  for (int c = 0; c < 3; ++c) {
    const int m = (1 << bits[c]) - 1;
    for (int a = 0; a <= m; ++a)
      for (int b = 0; b <= m; ++b) {
        const int c0 = a << shift[c], c1 = b << shift[c];
        if (c == 0) {  // red decides the mode unless the red values are equal
          pairs.push_back({c0 | (a == b), c1});  // a == b: blue 1 > 0 makes it 4-colour
          if (a == b) pairs.push_back({c0, c1});
        } else {  // red 1 > 0 or 0 < 1 sets the mode
          pairs.push_back({c0 | 1 << 11, c1});
          pairs.push_back({c0, c1 | 1 << 11});
        }
      }
  }
  for (int v = 0; v < 65536; ++v)
    for (int w : {v, v - 1, v + 1, 65535 - v})
      if (w >= 0 && w < 65536) pairs.push_back({v, w});
  return pairs;
}

std::vector<std::uint8_t> random_blocks(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> out(n * 8);
  for (auto& b : out) b = static_cast<std::uint8_t>(rng() >> 56);
  return out;
}

// A quad exactly covering a w x h framebuffer, texture 0 with coordinates 0..1 (texel centres
// at pixel centres), one REPLACE pass without blending.
DrawList aligned_quad(const Texture& tex) {
  DrawList list;
  list.width = tex.width;
  list.height = tex.height;
  list.viewport = {0, 0, tex.width, tex.height};
  list.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  list.triangles = {{0, 1, 2}, {0, 2, 3}};
  list.textures.push_back(tex);
  Pass p;
  p.triangles = {0, 1};
  p.texture0 = 0;
  p.texcoord0 = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
  p.blend = Blend::none;
  p.depth = DepthMode::off;
  list.passes.push_back(p);
  return list;
}

Texture bc1_texture(int w, int h, Filter filter, std::uint64_t seed) {
  Texture t;
  t.width = w;
  t.height = h;
  t.format = TextureFormat::bc1;
  t.filter = filter;
  t.texels = random_blocks(bc1_bytes(w, h) / 8, seed);
  return t;
}

bool same(const Framebuffer& a, const Framebuffer& b) {
  return a.width == b.width && a.height == b.height && a.color == b.color && a.depth == b.depth &&
         a.writes == b.writes;
}

}  // namespace

TEST_CASE("every bc1 decode equals its documented rule over every endpoint case") {
  const std::vector<std::array<int, 2>> pairs = endpoint_pairs();
  CHECK(pairs.size() > 4 * 65536 - 4);
  for (Bc1Decode decode : all_bc1_decodes()) {
    long long bad = 0;
    for (const auto& [c0, c1] : pairs) bad += block_mismatches(decode, c0, c1);
    CHECK_MESSAGE(bad == 0, bc1_decode_name(decode));
  }
}

TEST_CASE("the bc1 decodes differ from one another as their rules do, on 65,536 endpoint pairs") {
  // Measured differences between variants (a fact about the rules, printed for the README):
  // over 65,536 endpoint pairs (c0 = v, c1 = a fixed permutation of v), palette entries that
  // differ from mesa_softpipe's.
  std::vector<long long> differ(all_bc1_decodes().size(), 0);
  std::uint8_t ref[16][3], rgb[16][3];
  for (int v = 0; v < 65536; ++v) {
    // An odd multiplier modulo 2^16: a permutation of 0..65535.
    const int w = static_cast<int>((static_cast<std::uint32_t>(v) * 40503u + 12345u) & 65535u);
    const auto block = block_of(v, w);
    decode_bc1_block(block.data(), Bc1Decode::mesa_softpipe, ref);
    for (std::size_t d = 0; d < all_bc1_decodes().size(); ++d) {
      decode_bc1_block(block.data(), all_bc1_decodes()[d], rgb);
      for (int k = 0; k < 4; ++k)
        for (int c = 0; c < 3; ++c) differ[d] += rgb[k][c] != ref[k][c];
    }
  }
  for (std::size_t d = 0; d < differ.size(); ++d) {
    MESSAGE(std::string(bc1_decode_name(all_bc1_decodes()[d])) << ": " << differ[d]
                                                  << " of 786432 palette entries differ from mesa_softpipe");
    const Bc1Decode decode = all_bc1_decodes()[d];
    if (decode == Bc1Decode::mesa_softpipe || decode == Bc1Decode::swiftshader)
      CHECK(differ[d] == 0);  // SwiftShader's integer rule is Mesa's C rule
    else
      CHECK(differ[d] > 0);   // every other variant is a different decode
  }
}

TEST_CASE("ext_spec rounds the endpoints, bit replication differs on 14 of the 96 values") {
  int differ5 = 0, differ6 = 0;
  for (int v = 0; v < 32; ++v) differ5 += nearest(255 * v, 31) != ((v << 3) | (v >> 2));
  for (int v = 0; v < 64; ++v) differ6 += nearest(255 * v, 63) != ((v << 2) | (v >> 4));
  CHECK(differ5 == 4);
  CHECK(differ6 == 10);
  std::uint8_t rgb[16][3];
  decode_bc1_block(block_of(3 << 11, 0).data(), Bc1Decode::ext_spec, rgb);
  CHECK(rgb[0][0] == 25);  // 255 * 3 / 31 = 24.68
  decode_bc1_block(block_of(3 << 11, 0).data(), Bc1Decode::mesa_softpipe, rgb);
  CHECK(rgb[0][0] == 24);  // 00011 -> 00011000 | 000
}

TEST_CASE("bc1 texel (i, j) of a block is at bits 2 (4 j + i), blocks in rows from t = 0") {
  // One texel at index 3 (the 2/3 colour, black in the 3-colour mode), the others at 0.
  for (int k = 0; k < 16; ++k) {
    std::array<std::uint8_t, 8> block = block_of(0xffff, 0x0000);  // white > black: 4-colour
    const std::uint32_t bits = 3u << (2 * k);
    for (int b = 0; b < 4; ++b) block[4 + b] = static_cast<std::uint8_t>(bits >> (8 * b));
    std::uint8_t rgb[16][3];
    decode_bc1_block(block.data(), Bc1Decode::ext_spec, rgb);
    for (int t = 0; t < 16; ++t) CHECK(rgb[t][0] == (t == k ? 85 : 255));
  }
  // A texture whose size is no multiple of 4: texel (x, y) from block (x / 4, y / 4), row-major
  // from the first block row, at texel (x % 4, y % 4) of it.
  for (const auto& [w, h] : std::vector<std::array<int, 2>>{{10, 7}, {1, 1}, {4, 4}, {5, 13}, {3, 2}}) {
    const std::vector<std::uint8_t> blocks = random_blocks(bc1_bytes(w, h) / 8, 17 * w + h);
    CHECK(blocks.size() == static_cast<std::size_t>((w + 3) / 4) * ((h + 3) / 4) * 8);
    for (Bc1Decode decode : all_bc1_decodes()) {
      const std::vector<std::uint8_t> texels = decode_bc1(blocks.data(), w, h, decode);
      REQUIRE(texels.size() == static_cast<std::size_t>(w) * h * 3);
      int bad = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          std::uint8_t rgb[16][3];
          decode_bc1_block(&blocks[(static_cast<std::size_t>(y / 4) * ((w + 3) / 4) + x / 4) * 8], decode, rgb);
          for (int c = 0; c < 3; ++c)
            bad += texels[(static_cast<std::size_t>(y) * w + x) * 3 + c] != rgb[4 * (y % 4) + x % 4][c];
        }
      CHECK_MESSAGE(bad == 0, w << "x" << h << " " << bc1_decode_name(decode));
    }
  }
}

TEST_CASE("the shipped profiles' bc1 decodes, and bc1_decode as a profile field") {
  CHECK(profile_exact().bc1_decode == Bc1Decode::ext_spec);
  CHECK(profile_llvmpipe().bc1_decode == Bc1Decode::mesa_llvmpipe);
  CHECK(profile_softpipe().bc1_decode == Bc1Decode::mesa_softpipe);
  CHECK(profile_wide().bc1_decode == Bc1Decode::ext_spec);
  for (const Profile* p : all_profiles())
    CHECK(describe_profile(*p).find(std::string("bc1_decode=") + bc1_decode_name(p->bc1_decode) + "\n") !=
          std::string::npos);
  for (Bc1Decode d : all_bc1_decodes()) {
    const Profile p = parse_profile(std::string("exact:bc1_decode=") + bc1_decode_name(d));
    CHECK(p.bc1_decode == d);
  }
  CHECK_THROWS_WITH_AS(parse_profile("exact:bc1_decode=s3"), doctest::Contains("known: ext_spec"),
                       std::invalid_argument);
}

TEST_CASE("a bc1 texture renders as the rgb8 texture of its decode, in every profile and executor") {
  for (const Profile* profile : all_profiles())
    for (Filter filter : {Filter::nearest, Filter::bilinear}) {
      const Texture bc1 = bc1_texture(13, 9, filter, 5 + static_cast<int>(filter));
      Texture rgb = bc1;
      rgb.format = TextureFormat::rgb8;
      rgb.texels = decode_bc1(bc1.texels.data(), bc1.width, bc1.height, profile->bc1_decode);
      const DrawList a = aligned_quad(bc1), b = aligned_quad(rgb);
      for (Executor e : {Executor::plain, Executor::fused}) {
        const Framebuffer fa = execute(a, *profile, {e, 2}), fb = execute(b, *profile, {e, 1});
        CHECK_MESSAGE(same(fa, fb), profile->name);
        if (filter == Filter::nearest) {  // texel centres at pixel centres: the texels themselves
          int bad = 0;
          for (std::size_t i = 0; i < rgb.texels.size() / 3; ++i)
            for (int c = 0; c < 3; ++c) bad += fa.color[i * 4 + c] != rgb.texels[i * 3 + c];
          CHECK_MESSAGE(bad == 0, profile->name);
        }
      }
    }
}

TEST_CASE("decodes kept in a DecodedTextures render as fresh ones, found by content, never stale") {
  DecodedTextures cache;
  std::size_t expected_entries = 0;
  for (const Profile* profile : all_profiles())
    for (Filter filter : {Filter::nearest, Filter::bilinear}) {
      const DrawList list = aligned_quad(bc1_texture(13, 9, filter, 7));
      const Framebuffer fresh = execute(list, *profile, {Executor::fused, 1});
      for (int frame = 0; frame < 2; ++frame)  // the first decodes, the second finds the decode
        for (int threads : {1, 2}) CHECK_MESSAGE(same(execute(list, *profile, {Executor::fused, threads, &cache}), fresh), profile->name);
      // One entry per decode rule and filter: profiles that share a rule share the entry.
      bool seen = false;
      for (const Profile* q : all_profiles()) {
        if (q == profile) break;
        seen = seen || q->bc1_decode == profile->bc1_decode;
      }
      expected_entries += !seen;
      CHECK(cache.entries() == expected_entries);
    }
  // The same list with one block byte changed in place (same vector, same address): the new
  // content's decode, a new entry.
  const Profile& exact = *all_profiles()[0];
  DrawList list = aligned_quad(bc1_texture(13, 9, Filter::bilinear, 8));
  const Framebuffer before = execute(list, exact, {Executor::plain, 1, &cache});
  const std::size_t n = cache.entries();
  list.textures[0].texels[0] ^= 0x80;  // color0's low byte: the first block's palette changes
  const Framebuffer after = execute(list, exact, {Executor::plain, 1, &cache});
  CHECK(same(after, execute(list, exact, {Executor::plain, 1})));
  CHECK_FALSE(same(after, before));
  CHECK(cache.entries() == n + 1);
  // Two frames at once on one cache.
  std::vector<Framebuffer> out(2);
  std::thread other([&] { out[0] = execute(list, exact, {Executor::fused, 1, &cache}); });
  out[1] = execute(list, exact, {Executor::fused, 1, &cache});
  other.join();
  CHECK(same(out[0], after));
  CHECK(same(out[1], after));
  // Beyond its capacity a cache keeps the entry in use only, and still renders each frame right.
  DecodedTextures small(1);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const DrawList l = aligned_quad(bc1_texture(8, 8, Filter::nearest, seed));
    CHECK(same(execute(l, exact, {Executor::plain, 1, &small}), execute(l, exact, {Executor::plain, 1})));
    CHECK(small.entries() == 1);
  }
  small.clear();
  CHECK(small.entries() == 0);
  CHECK(small.bytes() == 0);
}

#ifdef LFM_WITH_GL
TEST_CASE("bc1 glcheck scenes render as the same scenes with their textures decoded") {
  // Sampling a bc1 texture is sampling the rgb8 texture of its decode (fused == plain on these
  // scenes: tests/raster_executor_test.cpp).
  constexpr int kScenes = 60;
  int bc1_textures = 0;
  for (const Profile* profile : all_profiles()) {
    int decoded_mismatches = 0;
    for (int i = 0; i < kScenes; ++i) {
      const DrawList list = lfm::gl::make_random_bc1_scene(1, i).list;
      DrawList decoded = list;
      for (Texture& t : decoded.textures)
        if (t.format == TextureFormat::bc1) {
          t.texels = decode_bc1(t.texels.data(), t.width, t.height, profile->bc1_decode);
          t.format = TextureFormat::rgb8;
          bc1_textures += profile == all_profiles()[0];
        }
      decoded_mismatches += !same(execute(list, *profile, {Executor::fused, 2}),
                                  execute(decoded, *profile, {Executor::plain, 1}));
    }
    CHECK_MESSAGE(decoded_mismatches == 0, profile->name);
  }
  CHECK(bc1_textures > kScenes);
}

TEST_CASE("bc1 scenes keep the uncompressed scenes' geometry, passes and coordinates") {
  for (int i = 0; i < 40; ++i) {
    const DrawList a = lfm::gl::random_scene(1, i), b = lfm::gl::make_random_bc1_scene(1, i).list;
    CHECK(a.positions.size() == b.positions.size());
    CHECK(a.passes.size() == b.passes.size());
    REQUIRE(a.textures.size() == b.textures.size());
    for (std::size_t t = 0; t < a.textures.size(); ++t) {
      CHECK(a.textures[t].width == b.textures[t].width);
      CHECK(a.textures[t].filter == b.textures[t].filter);
      if (b.textures[t].format != TextureFormat::bc1) CHECK(a.textures[t].texels == b.textures[t].texels);
    }
    for (std::size_t p = 0; p < a.passes.size(); ++p) CHECK(a.passes[p].triangles == b.passes[p].triangles);
  }
}
#endif

TEST_CASE("bc1 textures: validation and draw-list files") {
  Texture t = bc1_texture(6, 5, Filter::bilinear, 3);
  CHECK(t.texel_bytes() == 2 * 2 * 8);
  DrawList list = aligned_quad(t);
  CHECK(validate(list).empty());
  list.textures[0].texels.resize(31);
  const std::string e = validate(list);
  CHECK_MESSAGE(e.find("texture 0: holds 31 bytes") != std::string::npos, e);
  CHECK_MESSAGE(e.find("need 32 (8 bytes per 4x4 block)") != std::string::npos, e);
  CHECK_THROWS_AS(execute(list, profile_exact()), std::invalid_argument);
  // A file round trip keeps the blocks; a truncated block section is refused by name.
  list = aligned_quad(t);
  const std::vector<std::uint8_t> bytes = encode_draw_list(list);
  const DrawList back = decode_draw_list(bytes.data(), bytes.size(), "t.drawlist");
  REQUIRE(back.textures.size() == 1);
  CHECK(back.textures[0].format == TextureFormat::bc1);
  CHECK(back.textures[0].texels == t.texels);
  CHECK(encode_draw_list(back) == bytes);
  list.passes.clear();  // the blocks end the file
  const std::vector<std::uint8_t> short_bytes = encode_draw_list(list);
  CHECK_THROWS_WITH(decode_draw_list(short_bytes.data(), short_bytes.size() - 1, "t.drawlist"),
                    doctest::Contains("bc1 blocks (2x2 blocks of 8 bytes)"));
}
