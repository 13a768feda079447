// Fuzzing the draw-list readers and the rasterizer behind them: arbitrary bytes are read as a
// wire-format draw list (ref/gl/gl_wire.h, what lfm_gl_worker reads) or as a .drawlist file
// (raster/draw_list_io.h, what `lfm draw` and `glcheck --draws` read); a list that validates
// is executed under every profile with both executors, which must agree. Used by the targets
// draw_list and draw_list_file (ref/fuzz/fuzz_targets.h) and by tests/raster_fuzz_test.cpp,
// which replays fixed-seed mutations of valid lists in every build.
#pragma once

#include "raster/draw_list.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lfm::fuzz {

// Work caps that keep one input fast; a list above them is skipped after validation.
inline constexpr long kFuzzMaxPixels = 128 * 128;
inline constexpr std::size_t kFuzzMaxTriangles = 512;
inline constexpr std::size_t kFuzzMaxPasses = 16;
inline constexpr long kFuzzMaxTexels = 256 * 256;

// What happened to one input.
enum class FuzzOutcome { unreadable, invalid, too_large, executed };

// Never crashes or leaks on any input; throws only if the plain and fused executors disagree
// (std::logic_error), which is a bug.
FuzzOutcome fuzz_draw_list_bytes(const std::uint8_t* data, std::size_t size);
// The same for the bytes of a .drawlist file (decode_draw_list); a reader exception other than
// its documented std::runtime_error propagates (a bug, as a crash would be).
FuzzOutcome fuzz_draw_list_file_bytes(const std::uint8_t* data, std::size_t size);

// The wire bytes of a draw list (the seed corpus).
std::vector<std::uint8_t> draw_list_bytes(const raster::DrawList& list);

}  // namespace lfm::fuzz
