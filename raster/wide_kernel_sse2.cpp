// The wide kernel's sse2 implementation: wide_kernel_sse2.h's lanes, rounding to half lane by
// lane with float_to_half (SSE2 has no half conversion); builds without SSE2 use the portable
// implementation.
#include "raster/wide_kernel_sse2.h"

#include "raster/half_float.h"
#include "raster/wide_kernel.h"

namespace lfm::raster {

#if defined(__SSE2__)
namespace {
// float_to_half lane by lane.
struct HalfByLane {
  static __m128 round(__m128 v, HalfRounding r) {
    alignas(16) float x[4];
    _mm_store_ps(x, v);
    for (float& f : x) f = round_to_half(f, r);
    return _mm_load_ps(x);
  }
};
}  // namespace

unsigned shade_pixel_wide_sse2(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst) {
  return wide_lanes::shade_pixel_wide_lanes<HalfByLane>(ws, act, entry, cw, dst);
}
#else
unsigned shade_pixel_wide_sse2(const WideShading& ws, const std::uint8_t* act, const std::size_t* entry,
                               const CornerWeights& cw, float* dst) {
  return shade_pixel_wide_portable(ws, act, entry, cw, dst);
}
#endif

}  // namespace lfm::raster
