// The wide kernel's f16c implementation: wide_kernel_sse2.h's lanes compiled for AVX2 CPUs
// with F16C (function-level target attributes: the build stays portable, and
// wide_kernel_isa chooses this only where the CPU has both), rounding 4 lanes to half with
// vcvtps2ph (immediate 0: nearest, ties to even; 3: toward zero), as float_to_half does.
#include "raster/exact_kernel_avx2.h"
#include "raster/wide_kernel.h"

#if defined(LFM_RASTER_AVX2)

#include "raster/wide_kernel_sse2.h"

#include <immintrin.h>

namespace lfm::raster {

namespace {
struct HalfF16c {
  [[gnu::target("avx2,f16c")]] static __m128 round(__m128 v, HalfRounding r) {
    return r == HalfRounding::toward_zero ? _mm_cvtph_ps(_mm_cvtps_ph(v, 3)) : _mm_cvtph_ps(_mm_cvtps_ph(v, 0));
  }
};
}  // namespace

[[gnu::target("avx2,f16c")]] unsigned shade_pixel_wide_f16c(const WideShading& ws, const std::uint8_t* act,
                                                           const std::size_t* entry, const CornerWeights& cw,
                                                           float* dst) {
  return wide_lanes::shade_pixel_wide_lanes<HalfF16c>(ws, act, entry, cw, dst);
}

}  // namespace lfm::raster

#else

namespace lfm::raster {
unsigned shade_pixel_wide_f16c(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst) {
  return shade_pixel_wide_sse2(ws, act, entry, cw, dst);
}
}  // namespace lfm::raster

#endif
