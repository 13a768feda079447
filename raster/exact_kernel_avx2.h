// The exact kernel's AVX2 variants, chosen at run time: on a CPU with AVX2 the fused executor
// addresses and shades the covered pixels two at a time (address_two_avx2, then
// shade_two_pairs_avx2 or shade_two_avx2; a lone pixel as a pair with itself), unless the
// environment says LFM_RASTER_ISA=sse2; on a CPU with AVX-512 as well, the pairs' addressing
// and pair shading take address_two_avx512 and shade_two_pairs_avx512, unless it says
// LFM_RASTER_ISA=avx2. The build stays portable: no -mavx2, only these functions are
// compiled for AVX2 or AVX-512 (function-level target attributes: exact_kernel_avx2.cpp and
// exact_kernel_avx512.cpp, with the AVX2 building blocks of exact_kernel_avx2_parts.h and the
// SSE2 code they inline), and the same double operations as the SSE2 path (floor is vroundpd
// or vrndscalepd, exact; no FMA, so every multiply and add still rounds on its own) give the
// same bits.
//
// Implements, where LFM_RASTER_AVX2 is defined (x86-64 with GCC or Clang): the run-time
// choice and the two-pixel variants. Does not implement: anything for other builds (the
// fused executor then uses exact_kernel_pixel.h alone).
#pragma once

#include "raster/exact_kernel.h"
#include "raster/interpolate.h"

#include <cstddef>
#include <cstdint>

#if defined(LFM_RASTER_AVX2)
namespace lfm::raster {

// The AVX2 kernels run when the CPU has AVX2, unless the environment says
// LFM_RASTER_ISA=sse2: both paths give the same bits, and the test suite runs the executor
// test both ways (tests/CMakeLists.txt) so the SSE2 path is exercised on AVX2 machines too.
bool use_avx2();

// AVX-512 (AVX512F and AVX512BW) addresses two lookups at two pixels in one register of eight
// doubles (address_two_avx512) and filters both lookups of a pass at both pixels in one
// register (shade_two_pairs_avx512) where the CPU has it and use_avx2(), unless the
// environment says LFM_RASTER_ISA=avx2 (the test suite runs the executor test that way too).
bool use_avx512();

// corner_weights at four fragments of one primitive (edge values e[0..3]), one fragment per
// 64-bit lane: the same divisions, products and sums in the same order, so each fragment's
// weights are corner_weights' bit for bit, with a quarter of its division instructions.
[[gnu::target("avx2")]] void corner_weights_four_avx2(const Primitive& prim, const std::int64_t* const e[4],
                                                      CornerWeights out[4]);

// The lookups of every active pass (address_pass for each pass `p` with act[p] != 0, at entry
// entry[p], into taps[2p] and taps[2p + 1]) and their shading (shade_taps in pass order) at two
// pixels A and B with the same winner (the same passes and entries, `act` and `entry`) and
// their own corner weights `a` and `b`, into and from their own taps `ta` and `tb` and colours
// `da` and `db` (B = A, the same pixel, is allowed): a bilinear MODULATE pass's corners are
// loaded once for both, the integer addressing of both pixels shares one register, and their
// filtered texels, combine and blend share 16-bit lanes (A in 0..3, B in 4..7). Each pixel's
// results are address_pass's and shade_taps' bit for bit. address_two_avx2 says how the two
// pixels may be shaded: `pairs` where every active pass is a bilinear MODULATE pass whose four
// texel rows at both pixels can be loaded 8 bytes at a time and whose weights filter in 32-bit
// integers (TexelGrid's vector_filter), `pairs_after_first` where that holds for every pass
// but pass 0, else `checked`. shade_two_pairs_avx2 (first_pair: `pairs`) does shade_two_avx2's
// operations without its per-pass checks and fallbacks after pass 0, a loop without calls, so
// the compiler keeps its constants in registers (the bunny's frame: 10% fewer instructions).
// A pass that reuses earlier lookups (ExactPass::reuses, link_reused_lookups) is not
// addressed: address_two_avx2 leaves its taps unwritten, shade_two_avx2 reads its sources'
// taps, and shade_two_pairs_avx2 (`reuse`: some pass reuses) their filtered texels, kept as
// it shades them (the bunny's frame: 12 of its 31 passes, 19% fewer instructions). A pass
// whose lookups share earlier lookups' addresses (ExactPass::shares, link_shared_addresses)
// addresses only its own, one lookup at both pixels in one register; the pair shading reads
// its shared ones from their sources' taps, moved to its textures (ExactPass::tap_index and
// share_shift), so address_two_avx2 writes their taps (write_shared_taps) only where it
// returns `checked`, whose shading reads every pass's own taps.
enum class TwoPixelShading : std::uint8_t { checked, pairs_after_first, pairs };
[[gnu::target("avx2")]] TwoPixelShading address_two_avx2(const ExactPass* passes, std::size_t npass,
                                                         const std::uint8_t* act, const std::size_t* entry,
                                                         const CornerWeights& a, const CornerWeights& b,
                                                         const TexelGrid& g, Tap* ta, Tap* tb);
// address_two_avx2's and address_two_avx512's verdict from the verdicts of pass 0 and of the
// passes after it, `pairs` (pass 0's covers both of its lookups: where it failed and a later
// pass shares one of them, those shared test their own, updating pairs[1]); writes the shared
// lookups' taps (write_shared_taps) where it returns `checked`.
[[gnu::target("avx2")]] TwoPixelShading two_pixel_shading(const ExactPass* passes, std::size_t npass,
                                                          const std::uint8_t* act, const TexelGrid& g, bool pairs[2],
                                                          bool shares_first, Tap* ta, Tap* tb);
// The taps of the shared lookups of every active pass (ExactPass::shares) at both pixels:
// their sources' taps moved to their textures.
[[gnu::target("avx2")]] void write_shared_taps(const ExactPass* passes, std::size_t npass, const std::uint8_t* act,
                                               Tap* ta, Tap* tb);
// address_two_avx2 with the lookups that make their own address (bilinear MODULATE passes:
// `pair` and `shared`) taken two at a time, in pass order, into one register of eight doubles
// (AVX512F, for CPUs where use_avx512()): the same double operations and integers in each
// lane, so the same taps and the same verdict.
[[gnu::target("avx2,avx512f")]] TwoPixelShading address_two_avx512(const ExactPass* passes, std::size_t npass,
                                                                   const std::uint8_t* act, const std::size_t* entry,
                                                                   const CornerWeights& a, const CornerWeights& b,
                                                                   const TexelGrid& g, Tap* ta, Tap* tb);
// shade_two_pairs_avx2 with both lookups of a pass at both pixels filtered in one register
// of sixteen 32-bit integers (AVX512F and AVX512BW, where use_avx512()): the same integers in
// each lane, so the same colours.
[[gnu::target("avx2,avx512f,avx512bw")]] unsigned shade_two_pairs_avx512(const ExactPass* passes, std::size_t npass,
                                                                        const std::uint8_t* act, const Tap* ta,
                                                                        const Tap* tb, const TexelGrid& g,
                                                                        bool first_pair, bool reuse,
                                                                        std::uint8_t* da, std::uint8_t* db);
[[gnu::target("avx2")]] unsigned shade_two_avx2(const ExactPass* passes, std::size_t npass, const std::uint8_t* act,
                                               const Tap* ta, const Tap* tb, const TexelGrid& g, std::uint8_t* da,
                                               std::uint8_t* db);
[[gnu::target("avx2")]] unsigned shade_two_pairs_avx2(const ExactPass* passes, std::size_t npass,
                                                     const std::uint8_t* act, const Tap* ta, const Tap* tb,
                                                     const TexelGrid& g, bool first_pair, bool reuse,
                                                     std::uint8_t* da, std::uint8_t* db);

}  // namespace lfm::raster
#endif  // LFM_RASTER_AVX2
