// raster/half_float.h: the binary16 conversions of the half-float colour buffer, exhaustive
// over the 65,536 halves, against x86's F16C conversions where the CPU has them (an
// independent implementation), and against an arithmetic definition in double everywhere.
#include "raster/blend.h"
#include "raster/half_float.h"
#include "raster/profile.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define LFM_TEST_HAVE_F16C_PATH 1
#endif

namespace {

using lfm::raster::float_to_half;
using lfm::raster::half_to_float;
using lfm::raster::HalfRounding;

float from_bits(std::uint32_t x) {
  float f;
  std::memcpy(&f, &x, sizeof f);
  return f;
}

// The half nearest to (or toward zero from) a finite float, by definition: the halves are
// the values m * 2^(e - 10) for |m| < 2^11 and e in [-14, 15] (subnormals: e = -14,
// m < 2^10); in double every step is exact.
std::uint16_t reference_half(float f, HalfRounding rounding) {
  const double v = std::fabs(static_cast<double>(f));
  const std::uint16_t sign = std::signbit(f) ? 0x8000 : 0;
  int e = v > 0 ? std::ilogb(v) : -14;
  if (e < -14) e = -14;
  const double ulp = std::ldexp(1.0, e - 10);
  double m = v / ulp;  // exact: a power-of-two division
  double q = std::floor(m);
  if (rounding == HalfRounding::nearest_even) {
    const double r = m - q;
    if (r > 0.5 || (r == 0.5 && std::fmod(q, 2.0) == 1.0)) q += 1;
  }
  double value = q * ulp;
  if (value > 65504.0) return static_cast<std::uint16_t>(sign | 0x7c00);
  // Encode value: exponent field from its binade.
  if (value == 0) return sign;
  int be = std::ilogb(value);
  if (be < -14) return static_cast<std::uint16_t>(sign | static_cast<std::uint16_t>(value / std::ldexp(1.0, -24)));
  const double frac = value / std::ldexp(1.0, be) - 1.0;
  return static_cast<std::uint16_t>(sign | ((be + 15) << 10) |
                                    static_cast<std::uint16_t>(frac * 1024.0));
}

#ifdef LFM_TEST_HAVE_F16C_PATH
__attribute__((target("f16c"))) std::uint16_t f16c_half(float f, HalfRounding rounding) {
  const __m128 v = _mm_set_ss(f);
  const __m128i h = rounding == HalfRounding::nearest_even ? _mm_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT)
                                                           : _mm_cvtps_ph(v, _MM_FROUND_TO_ZERO);
  return static_cast<std::uint16_t>(_mm_extract_epi16(h, 0));
}
__attribute__((target("f16c"))) float f16c_float(std::uint16_t h) {
  return _mm_cvtss_f32(_mm_cvtph_ps(_mm_cvtsi32_si128(h)));
}
bool cpu_has_f16c() { return __builtin_cpu_supports("f16c"); }
#endif

}  // namespace

TEST_CASE("every half converts to a float and back to itself, in both rounding modes") {
  int nan_count = 0;
  for (std::uint32_t h = 0; h < 65536; ++h) {
    const auto hh = static_cast<std::uint16_t>(h);
    const float f = half_to_float(hh);
    const bool nan = ((h >> 10) & 0x1f) == 0x1f && (h & 0x3ff) != 0;
    if (nan) {
      ++nan_count;
      CHECK(std::isnan(f));
      // A quiet NaN stays a NaN (its payload's top bits kept, the quiet bit set).
      const std::uint16_t back = float_to_half(f);
      CHECK(((back >> 10) & 0x1f) == 0x1f);
      CHECK((back & 0x3ff) != 0);
      continue;
    }
    CHECK(float_to_half(f, HalfRounding::nearest_even) == hh);
    CHECK(float_to_half(f, HalfRounding::toward_zero) == hh);
  }
  CHECK(nan_count == 2 * 1023);
  CHECK(half_to_float(0x3c00) == 1.0f);
  CHECK(half_to_float(0x7bff) == 65504.0f);
  CHECK(half_to_float(0x0400) == std::ldexp(1.0f, -14));
  CHECK(half_to_float(0x0001) == std::ldexp(1.0f, -24));
  CHECK(std::signbit(half_to_float(0x8000)));
}

TEST_CASE("float to half: midpoints, their neighbours and a sweep agree with the definition") {
  // Around every pair of neighbouring positive halves: the midpoint and 3 floats either side
  // (ties, just above, just below), then every 4099th float bit pattern below the overflow.
  long checked = 0, mismatches = 0;
  auto check = [&](float f) {
    if (!std::isfinite(f) || std::fabs(f) >= 65520.0f) return;
    for (HalfRounding r : {HalfRounding::nearest_even, HalfRounding::toward_zero}) {
      ++checked;
      if (float_to_half(f, r) != reference_half(f, r)) {
        if (++mismatches <= 5) MESSAGE("float " << f << " mode " << static_cast<int>(r));
      }
    }
  };
  for (std::uint32_t h = 0; h < 0x7bff; ++h) {
    const float lo = half_to_float(static_cast<std::uint16_t>(h));
    const float hi = half_to_float(static_cast<std::uint16_t>(h + 1));
    const float mid = static_cast<float>((static_cast<double>(lo) + hi) / 2);  // exact in float
    float x = mid;
    for (int k = 0; k < 3; ++k) x = std::nextafter(x, 0.0f);
    for (int k = 0; k < 7; ++k, x = std::nextafter(x, 1e9f)) {
      check(x);
      check(-x);
    }
  }
  for (std::uint32_t bits = 0; bits < 0x477ff000u; bits += 4099) check(from_bits(bits));
  CHECK(checked > 1000000);
  CHECK(mismatches == 0);
  // Overflow: nearest rounds 65520 and above to infinity, toward zero stays at 65504.
  CHECK(float_to_half(65519.0f) == 0x7bff);
  CHECK(float_to_half(65520.0f) == 0x7c00);
  CHECK(float_to_half(1e9f, HalfRounding::toward_zero) == 0x7bff);
  CHECK(float_to_half(-1e9f) == 0xfc00);
  CHECK(float_to_half(std::numeric_limits<float>::infinity(), HalfRounding::toward_zero) == 0x7c00);
  // Ties to even: 1 + 2^-11 lies halfway between 1 and 1 + 2^-10.
  CHECK(float_to_half(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);
  CHECK(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)) == 0x3c02);
  // 2^-25 ties to zero, just above it rounds to the smallest subnormal.
  CHECK(float_to_half(std::ldexp(1.0f, -25)) == 0x0000);
  CHECK(float_to_half(std::nextafter(std::ldexp(1.0f, -25), 1.0f)) == 0x0001);
}

TEST_CASE("float to half agrees with the CPU's F16C conversions (where it has them)") {
#ifdef LFM_TEST_HAVE_F16C_PATH
  if (!cpu_has_f16c()) {
    MESSAGE("this CPU has no F16C: the hardware comparison is skipped");
    return;
  }
  long mismatches = 0, checked = 0;
  for (std::uint32_t h = 0; h < 65536; ++h)
    if (!std::isnan(half_to_float(static_cast<std::uint16_t>(h))))
      mismatches += half_to_float(static_cast<std::uint16_t>(h)) != f16c_float(static_cast<std::uint16_t>(h));
  // Every 257th float bit pattern (16.7 million, both signs, NaN and infinity included).
  for (std::uint64_t bits = 0; bits <= 0xffffffffu; bits += 257) {
    const float f = from_bits(static_cast<std::uint32_t>(bits));
    for (HalfRounding r : {HalfRounding::nearest_even, HalfRounding::toward_zero}) {
      const std::uint16_t ours = float_to_half(f, r), cpu = f16c_half(f, r);
      ++checked;
      // NaNs: both quiet NaNs with the same sign (payload details are not part of the model).
      if (std::isnan(f)) mismatches += (ours & 0xfe00) != (cpu & 0xfe00);
      else mismatches += ours != cpu;
    }
  }
  MESSAGE(checked << " conversions compared with F16C");
  CHECK(mismatches == 0);
#else
  MESSAGE("not an x86 build: the F16C comparison is skipped");
#endif
}

TEST_CASE("half-float blending: unclamped, each result rounded, per the profile's rounding") {
  using namespace lfm::raster;
  Profile p = profile_wide();
  FragmentColor src{};
  for (int c = 0; c < 4; ++c) src.f[c] = 0.7f;
  float dst[4] = {0.5f, 0.5f, 0.5f, 0.5f};
  blend_half(p, Blend::add, src, dst);
  CHECK(dst[0] == round_to_half(1.2f));  // above 1: a float buffer keeps it
  CHECK(dst[0] > 1.0f);
  blend_half(p, Blend::reverse_subtract, src, dst);
  blend_half(p, Blend::reverse_subtract, src, dst);
  CHECK(dst[0] < 0.0f);  // below 0 too
  blend_half(p, Blend::none, src, dst);
  CHECK(dst[0] == round_to_half(0.7f));
  // toward_zero never rounds up: the stored magnitude is at most the exact one.
  p.to_half = HalfRounding::toward_zero;
  for (int k = 1; k < 1000; ++k) {
    const float v = static_cast<float>(k) / 997.0f;
    for (int c = 0; c < 4; ++c) src.f[c] = v;
    blend_half(p, Blend::none, src, dst);
    CHECK(dst[0] <= v);
    CHECK(v - dst[0] < std::ldexp(1.0f, -10));
  }
  CHECK(check_profile(p).empty());
  Profile bad = profile_wide();
  bad.product = ProductRounding::exact;
  CHECK(!check_profile(bad).empty());
}
