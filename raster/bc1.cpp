#include "raster/bc1.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace lfm::raster {

namespace {

// 5- and 6-bit channel values to 8 bits by bit replication (every decoder here but ext_spec,
// which rounds 255 v / (2^n - 1) instead: they differ by one on 4 of the 32 5-bit values and
// 10 of the 64 6-bit values, tests/raster_bc1_test.cpp).
int replicate(int v, int bits) { return bits == 5 ? (v << 3) | (v >> 2) : (v << 2) | (v >> 4); }

// round(num / den) for num >= 0, den > 0, halves up.
int round_div(int num, int den) { return (2 * num + den) / (2 * den); }

// One channel's four palette entries from the endpoints' n-bit values a (color0) and b
// (color1); `four`: color0 > color1 (else the 3-colour mode, index 3 black).
void palette_channel(Bc1Decode decode, int a, int b, int bits, bool four, int out[4]) {
  const int m = (1 << bits) - 1;
  const int A = replicate(a, bits), B = replicate(b, bits);
  out[0] = decode == Bc1Decode::ext_spec ? round_div(255 * a, m) : A;
  out[1] = decode == Bc1Decode::ext_spec ? round_div(255 * b, m) : B;
  out[3] = 0;
  switch (decode) {
    case Bc1Decode::ext_spec:
      if (four) {
        out[2] = round_div(255 * (2 * a + b), 3 * m);
        out[3] = round_div(255 * (a + 2 * b), 3 * m);
      } else {
        out[2] = round_div(255 * (a + b), 2 * m);
      }
      return;
    case Bc1Decode::mesa_softpipe:
    case Bc1Decode::swiftshader:
      if (four) {
        out[2] = (2 * A + B) / 3;
        out[3] = (A + 2 * B) / 3;
      } else {
        out[2] = (A + B) / 2;
      }
      return;
    case Bc1Decode::mesa_llvmpipe:
      if (four) {
        // lp_build_lerp23: the 16-bit product 85 * (B - A), shifted logically, added in 8 bits.
        const auto x = static_cast<std::uint16_t>(85 * (B - A));
        out[2] = static_cast<std::uint8_t>(A + (x >> 8));
        out[3] = static_cast<std::uint8_t>(A + ((x >> 7) & 255));
      } else {
        out[2] = (A + B + 1) >> 1;  // lp_build_pavgb
      }
      return;
    case Bc1Decode::nvidia:
      // rgbcx writes the red and blue endpoints as (3 * 22 * v) / 8: floor(8.25 v), which is
      // bit replication (8 v + floor(v / 4)).
      if (bits == 5) {
        out[2] = four ? ((2 * a + b) * 22) / 8 : ((a + b) * 33) / 8;
        if (four) out[3] = ((2 * b + a) * 22) / 8;
      } else {
        // The numerators stay positive (256 A dominates), so C's truncation is a floor here.
        auto g = [](int c0, int c1, int weight) {
          const int d = c1 - c0;
          return (256 * c0 + d / 4 + 128 + weight * d) / 256;
        };
        out[2] = four ? g(A, B, 80) : g(A, B, 128);
        if (four) out[3] = g(B, A, 80);
      }
      return;
    case Bc1Decode::amd:
      if (four) {
        out[2] = (43 * A + 21 * B + 32) >> 6;
        out[3] = (43 * B + 21 * A + 32) >> 6;
      } else {
        out[2] = (A + B + 1) >> 1;
      }
      return;
  }
}

struct Named {
  Bc1Decode value;
  const char* name;
};
constexpr Named kNames[] = {{Bc1Decode::ext_spec, "ext_spec"},
                            {Bc1Decode::mesa_softpipe, "mesa_softpipe"},
                            {Bc1Decode::mesa_llvmpipe, "mesa_llvmpipe"},
                            {Bc1Decode::swiftshader, "swiftshader"},
                            {Bc1Decode::nvidia, "nvidia"},
                            {Bc1Decode::amd, "amd"}};

}  // namespace

void decode_bc1_block(const std::uint8_t block[8], Bc1Decode decode, std::uint8_t rgb[16][3]) {
  const int c0 = block[0] | (block[1] << 8), c1 = block[2] | (block[3] << 8);
  const std::uint32_t indices = block[4] | (block[5] << 8) | (block[6] << 16) |
                                (static_cast<std::uint32_t>(block[7]) << 24);
  const bool four = c0 > c1;
  int palette[3][4];
  palette_channel(decode, (c0 >> 11) & 31, (c1 >> 11) & 31, 5, four, palette[0]);
  palette_channel(decode, (c0 >> 5) & 63, (c1 >> 5) & 63, 6, four, palette[1]);
  palette_channel(decode, c0 & 31, c1 & 31, 5, four, palette[2]);
  for (int k = 0; k < 16; ++k) {
    const int index = (indices >> (2 * k)) & 3;
    for (int c = 0; c < 3; ++c) rgb[k][c] = static_cast<std::uint8_t>(palette[c][index]);
  }
}

std::vector<std::uint8_t> decode_bc1(const std::uint8_t* blocks, int width, int height,
                                     Bc1Decode decode) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(width) * height * 3);
  const int bw = (width + 3) / 4, bh = (height + 3) / 4;
  std::uint8_t rgb[16][3];
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      decode_bc1_block(blocks + (static_cast<std::size_t>(by) * bw + bx) * 8, decode, rgb);
      if (4 * bx + 4 <= width && 4 * by + 4 <= height) {  // a whole block: 4 rows of 12 bytes
        for (int j = 0; j < 4; ++j)
          std::memcpy(out.data() + (static_cast<std::size_t>(4 * by + j) * width + 4 * bx) * 3, rgb[4 * j], 12);
        continue;
      }
      for (int j = 0; j < 4 && 4 * by + j < height; ++j)
        for (int i = 0; i < 4 && 4 * bx + i < width; ++i) {
          std::uint8_t* p = out.data() + (static_cast<std::size_t>(4 * by + j) * width + 4 * bx + i) * 3;
          for (int c = 0; c < 3; ++c) p[c] = rgb[4 * j + i][c];
        }
    }
  return out;
}

const char* bc1_decode_name(Bc1Decode decode) {
  for (const Named& n : kNames)
    if (n.value == decode) return n.name;
  return "?";
}

const std::vector<Bc1Decode>& all_bc1_decodes() {
  static const std::vector<Bc1Decode> all = [] {
    std::vector<Bc1Decode> v;
    for (const Named& n : kNames) v.push_back(n.value);
    return v;
  }();
  return all;
}

Bc1Decode parse_bc1_decode(std::string_view name) {
  for (const Named& n : kNames)
    if (name == n.name) return n.value;
  std::string known;
  for (const Named& n : kNames) known += (known.empty() ? "" : ", ") + std::string(n.name);
  throw std::invalid_argument("profile field bc1_decode: unknown value '" + std::string(name) +
                              "' (known: " + known + ")");
}

}  // namespace lfm::raster
