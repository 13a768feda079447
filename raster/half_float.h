// IEEE 754 binary16 ("half"), the storage of an RGBA16F colour buffer
// (BlendArithmetic::half_float): 1 sign bit, 5 exponent bits (bias 15), 10 fraction bits;
// largest finite value 65504, smallest normal 2^-14, subnormals down to 2^-24.
//
// float_to_half rounds to nearest, ties to even, as IEEE 754's default and as x86's F16C
// vcvtps2ph with rounding immediate 0 (tests/raster_half_float_test.cpp compares the two where the
// CPU has F16C); magnitudes of 65520 and above become infinity, NaN stays NaN (quiet).
// half_to_float is exact (every half is a float).
#pragma once

#include <cstdint>
#include <cstring>

namespace lfm::raster {

// How a float becomes a half: the IEEE default, or toward zero (F16C's immediate 3).
enum class HalfRounding : std::uint8_t { nearest_even, toward_zero };

inline std::uint16_t float_to_half(float f, HalfRounding rounding = HalfRounding::nearest_even) {
  const bool rtz = rounding == HalfRounding::toward_zero;
  std::uint32_t x;
  std::memcpy(&x, &f, sizeof x);
  const std::uint16_t sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t ax = x & 0x7fffffffu;
  if (ax >= 0x7f800000u)  // infinity, or NaN (quiet, its top fraction bits kept)
    return static_cast<std::uint16_t>(sign | 0x7c00u | (ax > 0x7f800000u ? 0x200u | ((ax >> 13) & 0x3ffu) : 0u));
  if (rtz && ax >= 0x477fe000u) return static_cast<std::uint16_t>(sign | 0x7bffu);  // 65504
  if (ax >= 0x477ff000u) return static_cast<std::uint16_t>(sign | 0x7c00u);  // >= 65520: overflow
  if (ax >= 0x38800000u) {  // a normal half: rebias the exponent (127 -> 15), round 13 bits off
    const std::uint32_t r = ax - (112u << 23);
    return static_cast<std::uint16_t>(sign | ((rtz ? r : r + 0x0fffu + ((r >> 13) & 1u)) >> 13));
  }
  // A subnormal half (or zero): the value in units of 2^-24 is mant * 2^(e - 126).
  const std::uint32_t e = ax >> 23;
  const std::uint32_t shift = 126u - e;  // >= 14 here
  if (shift > 24u) return sign;          // below 2^-25: rounds to zero (2^-25 itself ties to 0)
  const std::uint32_t mant = (ax & 0x7fffffu) | 0x800000u;
  std::uint32_t q = mant >> shift;
  const std::uint32_t rem = mant & ((1u << shift) - 1u), halfway = 1u << (shift - 1u);
  if (!rtz && (rem > halfway || (rem == halfway && (q & 1u)))) ++q;  // may carry into the smallest normal
  return static_cast<std::uint16_t>(sign | q);
}

inline float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  const std::uint32_t e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
  std::uint32_t x;
  if (e == 0x1fu) {
    x = sign | 0x7f800000u | (m << 13);  // infinity or NaN
  } else if (e != 0) {
    x = sign | ((e + 112u) << 23) | (m << 13);
  } else if (m == 0) {
    x = sign;
  } else {  // subnormal: m * 2^-24, normalized
    int shift = 0;
    std::uint32_t mm = m;
    while (!(mm & 0x400u)) {
      mm <<= 1;
      ++shift;
    }
    x = sign | ((113u - static_cast<std::uint32_t>(shift)) << 23) | ((mm & 0x3ffu) << 13);
  }
  float f;
  std::memcpy(&f, &x, sizeof f);
  return f;
}

// The float a half-float colour buffer holds after storing `f`.
inline float round_to_half(float f, HalfRounding rounding = HalfRounding::nearest_even) {
  return half_to_float(float_to_half(f, rounding));
}

}  // namespace lfm::raster
