// Exhaustive tests of every profile's byte arithmetic against its definition: texture
// combine, float-to-unorm conversion, blending and bilinear lerps over all 65,536 byte pairs.
#include "raster/blend.h"
#include "raster/combine.h"
#include "raster/profile.h"
#include "raster/texture_sample.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <ios>
#include <random>

using namespace lfm::raster;

namespace {

// The definitions, written independently of the kernels (in double, from the spec's words).
int ideal_product(int a, int b, int scale) {
  const double v = std::min(1.0, (a / 255.0) * (b / 255.0) * scale);
  return static_cast<int>(std::floor(v * 255.0 + 0.5));
}

SampledTexel texel(int v) {
  const auto b = static_cast<std::uint8_t>(v);
  const float f = texel_to_float(b);
  return SampledTexel{{{b, b, b, b}}, {f, f, f, f}};
}

}  // namespace

TEST_CASE("exact profile: modulate equals round(a*b*scale/255) for all byte pairs") {
  const Profile& p = profile_exact();
  for (int scale : {1, 2, 4}) {
    int mismatches = 0;
    for (int a = 0; a < 256; ++a)
      for (int b = 0; b < 256; ++b) {
        const FragmentColor c = combine(p, Combine::modulate, scale, texel(a), texel(b));
        mismatches += c.q[0] != ideal_product(a, b, scale);
        mismatches += c.q[3] != ideal_product(a, b, 1);  // alpha is never scaled
      }
    CHECK_MESSAGE(mismatches == 0, "scale " << scale);
  }
}

TEST_CASE("exact profile: replace with RGB_SCALE saturates") {
  const Profile& p = profile_exact();
  for (int scale : {1, 2, 4})
    for (int a = 0; a < 256; ++a) {
      const FragmentColor c = combine(p, Combine::texture0, scale, texel(a), texel(0));
      REQUIRE(c.q[0] == std::min(255, a * scale));
      REQUIRE(c.q[3] == a);
    }
}

TEST_CASE("float32 product quantized once equals the exact product for all byte pairs") {
  // FACTS.md: float32 (a/255)*(b/255)*255 rounded to nearest equals round(a*b/255); this is
  // why a single llvmpipe pass matches the exact profile.
  for (const Profile* p : {&profile_llvmpipe(), &profile_softpipe()}) {
    if (p->product != ProductRounding::float32) continue;
    int mismatches = 0;
    for (int a = 0; a < 256; ++a)
      for (int b = 0; b < 256; ++b) {
        const FragmentColor c = combine(*p, Combine::modulate, 1, texel(a), texel(b));
        mismatches += float_to_unorm8(*p, c.f[0]) != ideal_product(a, b, 1);
      }
    CHECK_MESSAGE(mismatches == 0, p->name);
  }
}

TEST_CASE("the product's rounding is the point: the Mesa mul_norm shortcut is off for 24 pairs") {
  // A guard that the definition above can tell rounding formulas apart (FACTS.md).
  int off = 0;
  for (int a = 0; a < 256; ++a)
    for (int b = 0; b < 256; ++b) {
      const int ab = a * b;
      off += ((ab + (ab >> 8) + 128) >> 8) != ideal_product(a, b, 1);
    }
  CHECK(off == 24);
}

TEST_CASE("unorm8 blending saturates: all 65,536 (dst, src) pairs, every profile") {
  for (const Profile* p : all_profiles()) {
    int mismatches = 0;
    for (int d = 0; d < 256; ++d)
      for (int s = 0; s < 256; ++s) {
        FragmentColor src{};
        for (int c = 0; c < 4; ++c) {
          src.q[c] = static_cast<std::uint8_t>(s);
          src.f[c] = static_cast<float>(s) / 255.0f;
        }
        for (Blend mode : {Blend::none, Blend::add, Blend::reverse_subtract}) {
          std::uint8_t dst[4] = {static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(d),
                                 static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(d)};
          blend(*p, mode, src, dst);
          const int expected = mode == Blend::none  ? s
                               : mode == Blend::add ? std::min(255, d + s)
                                                    : std::max(0, d - s);
          for (int c = 0; c < 4; ++c) mismatches += dst[c] != expected;
        }
      }
    CHECK_MESSAGE(mismatches == 0, p->name);
  }
}

TEST_CASE("float_to_unorm8 is within half a step of x * 255, clamps, and maps NaN to 0") {
  for (const Profile* p : all_profiles()) {
    for (int v = 0; v < 256; ++v) REQUIRE(float_to_unorm8(*p, static_cast<float>(v) / 255.0f) == v);
    // Every 61st float bit pattern in [0, 1].
    int bad = 0;
    for (std::uint32_t bits = 0; bits <= 0x3f800000u; bits += 61) {
      float x;
      std::memcpy(&x, &bits, sizeof x);
      const double exact = static_cast<double>(x) * 255.0;
      bad += std::fabs(float_to_unorm8(*p, x) - exact) > 0.5 + 1e-4;
    }
    CHECK_MESSAGE(bad == 0, p->name);
    CHECK(float_to_unorm8(*p, -1.0f) == 0);
    CHECK(float_to_unorm8(*p, 2.0f) == 255);
    CHECK(float_to_unorm8(*p, std::nanf("")) == 0);
    CHECK(float_to_unorm8(*p, INFINITY) == 255);
  }
}

// FloatToUnorm8::truncate_half, which no built-in profile uses (a profile given as
// "NAME:to_unorm8=truncate_half" does): (int)(x * 255 + 0.5) in float arithmetic, for every
// float in [0, 1). The reference does each float operation in double (the product x * 255 and
// the sum + 0.5 are exact there for every x whose result is not 0) and rounds to float once,
// which is what one float operation is. It differs from round_nearest exactly at the ties
// x * 255 = k + 0.5 with k even (half up against half to even); issue 30's mutant 1 (its
// rounding changed) went unseen while no test used the field.
TEST_CASE("to_unorm8 = truncate_half: (int)(x * 255 + 0.5) in float for every float from 0 up to 1, ties up") {
  const Profile half_up = parse_profile("exact:to_unorm8=truncate_half");
  REQUIRE(half_up.to_unorm8 == FloatToUnorm8::truncate_half);
  const Profile& nearest = profile_exact();
  REQUIRE(nearest.to_unorm8 == FloatToUnorm8::round_nearest);
  long long wrong = 0, ties = 0, sums_rounded_up = 0, other_differences = 0;
  std::uint32_t first_wrong = 0;
  for (std::uint32_t bits = 0; bits < 0x3f800000u; ++bits) {  // 0 up to the float below 1
    float x;
    std::memcpy(&x, &bits, sizeof x);
    const float product = static_cast<float>(static_cast<double>(x) * 255.0);
    const float sum = static_cast<float>(static_cast<double>(product) + 0.5);
    const int expected = static_cast<int>(sum);
    const int got = float_to_unorm8(half_up, x);
    if (got != expected && wrong++ == 0) first_wrong = bits;
    const int even = float_to_unorm8(nearest, x);
    if (got != even) {
      const bool tie = product - std::floor(product) == 0.5f && static_cast<int>(product) % 2 == 0;
      // Or the float sum itself rounds up: product = k + 0.5 - 2^-25 (k = 0) gives the sum
      // 1 - 2^-25, a tie in float, rounded to 1 (the +0.5 idiom's known float artefact).
      const bool sum_up = static_cast<double>(product) + 0.5 < sum && sum == std::floor(sum);
      if (got != even + 1) ++other_differences;
      else if (tie) ++ties;
      else if (sum_up) ++sums_rounded_up;
      else ++other_differences;
    }
  }
  CHECK_MESSAGE(wrong == 0, "first wrong input bits 0x" << std::hex << first_wrong);
  CHECK(ties > 0);  // ties exist among floats, and truncate_half rounds each of them up
  CHECK(sums_rounded_up == 1);
  CHECK(other_differences == 0);
  for (int v = 0; v < 256; ++v) CHECK(float_to_unorm8(half_up, static_cast<float>(v) / 255.0f) == v);
  CHECK(float_to_unorm8(half_up, 0.5f / 255.0f) == 1);  // the tie at 0.5 rounds up (to even: 0)
  CHECK(float_to_unorm8(nearest, 0.5f / 255.0f) == 0);
  CHECK(float_to_unorm8(half_up, 1.0f) == 255);
  CHECK(float_to_unorm8(half_up, std::nanf("")) == 0);
}

// Where blending uses it: the float_clamp blend quantizes dst +- src once, with to_unorm8.
TEST_CASE("to_unorm8 = truncate_half in the float_clamp blend: all 65,536 (dst, src) pairs") {
  const Profile p = parse_profile("softpipe:blend=float_clamp,to_unorm8=truncate_half");
  REQUIRE(p.blend == BlendArithmetic::float_clamp);
  auto reference = [](float v) {  // clamp, then (int)(v * 255 + 0.5) as above
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return 255;
    const float product = static_cast<float>(static_cast<double>(v) * 255.0);
    return static_cast<int>(static_cast<float>(static_cast<double>(product) + 0.5));
  };
  int mismatches = 0;
  for (int d = 0; d < 256; ++d)
    for (int s = 0; s < 256; ++s) {
      FragmentColor src{};
      for (int c = 0; c < 4; ++c) {
        src.q[c] = static_cast<std::uint8_t>(s);
        src.f[c] = static_cast<float>(s) / 255.0f * 0.999f;  // off the byte grid: rounding matters
      }
      for (Blend mode : {Blend::add, Blend::reverse_subtract}) {
        std::uint8_t dst[4] = {static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(d),
                               static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(d)};
        blend(p, mode, src, dst);
        const float df = texel_to_float(static_cast<std::uint8_t>(d));
        const float sf = p.product == ProductRounding::exact ? texel_to_float(src.q[0]) : src.f[0];
        const int expected = reference(mode == Blend::add ? df + sf : df - sf);
        for (int c = 0; c < 4; ++c) mismatches += dst[c] != expected;
      }
    }
  CHECK(mismatches == 0);
}

TEST_CASE("bilinear exact_sum: one rounding of the weighted sum, for every weight pair") {
  // Texture 2x2 sampled at every 8-bit weight pair; compared with the rounded double sum.
  Profile p = profile_exact();
  p.bilinear = BilinearBlend::exact_sum;
  std::mt19937_64 rng(20261211);
  Texture tex;
  tex.width = 2;
  tex.height = 2;
  tex.format = TextureFormat::rgba8;
  tex.filter = Filter::bilinear;
  tex.texels.resize(16);
  for (int trial = 0; trial < 4; ++trial) {
    for (auto& t : tex.texels) t = static_cast<std::uint8_t>(rng() >> 56);
    int mismatches = 0;
    for (int wu = 0; wu < 256; ++wu)
      for (int wv = 0; wv < 256; ++wv) {
        // s such that s * 2 - 0.5 = wu / 256 exactly: the sample sits between texels 0 and 1.
        const double s = (0.5 + wu / 256.0) / 2.0, t = (0.5 + wv / 256.0) / 2.0;
        const Texel got = sample_texture(tex, p, s, t);
        for (int c = 0; c < 4; ++c) {
          const double fu = wu / 256.0, fv = wv / 256.0;
          const double v = tex.texels[0 * 4 + c] * (1 - fu) * (1 - fv) +
                           tex.texels[1 * 4 + c] * fu * (1 - fv) +
                           tex.texels[2 * 4 + c] * (1 - fu) * fv + tex.texels[3 * 4 + c] * fu * fv;
          mismatches += got.rgba[c] != static_cast<int>(std::floor(v + 0.5));
        }
      }
    CHECK(mismatches == 0);
  }
}

TEST_CASE("bilinear lerp_llvmpipe: each 1D lerp is a + round((b - a) w / 256), all byte pairs") {
  Profile p = profile_exact();
  p.bilinear = BilinearBlend::lerp_llvmpipe;
  Texture tex;
  tex.width = 2;
  tex.height = 1;
  tex.format = TextureFormat::rgb8;
  tex.filter = Filter::bilinear;
  tex.texels.resize(6);
  int mismatches = 0;
  for (int a = 0; a < 256; ++a)
    for (int b = 0; b < 256; ++b) {
      tex.texels = {static_cast<std::uint8_t>(a), 0, 0, static_cast<std::uint8_t>(b), 0, 0};
      for (int w : {0, 1, 64, 127, 128, 129, 200, 255}) {
        const double s = (0.5 + w / 256.0) / 2.0;
        const Texel got = sample_texture(tex, p, s, 0.5);
        const int expected = a + static_cast<int>(std::floor((b - a) * w / 256.0 + 0.5));
        mismatches += got.rgba[0] != expected;
      }
    }
  CHECK(mismatches == 0);
}

TEST_CASE("texture addressing: nearest picks floor(s * size), clamp to edge beyond [0, 1]") {
  Texture tex;
  tex.width = 5;
  tex.height = 1;
  tex.format = TextureFormat::rgb8;
  tex.filter = Filter::nearest;
  tex.texels.assign(15, 0);
  for (int i = 0; i < 5; ++i) tex.texels[3 * i] = static_cast<std::uint8_t>(10 * i);
  const Profile& p = profile_exact();
  CHECK(sample_texture(tex, p, 0.0, 0.5).rgba[0] == 0);
  CHECK(sample_texture(tex, p, 0.2, 0.5).rgba[0] == 10);  // exactly on the texel boundary
  CHECK(sample_texture(tex, p, 0.15, 0.5).rgba[0] == 0);  // floor, not round: u = 0.75 is texel 0
  CHECK(sample_texture(tex, p, 0.39, 0.5).rgba[0] == 10);  // u = 1.95
  CHECK(sample_texture(tex, p, 0.999, 0.5).rgba[0] == 40);
  CHECK(sample_texture(tex, p, 1.0, 0.5).rgba[0] == 40);
  CHECK(sample_texture(tex, p, -3.0, 0.5).rgba[0] == 0);
  CHECK(sample_texture(tex, p, 1e30, 0.5).rgba[0] == 40);
  CHECK(sample_texture(tex, p, -1e30, 0.5).rgba[0] == 0);
  CHECK(sample_texture(tex, p, 0.5, 0.5).rgba[3] == 255);  // RGB8 alpha reads as one
}
