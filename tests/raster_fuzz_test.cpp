// Replays fixed-seed mutations of valid draw lists through the fuzz entry points (the same
// functions the libFuzzer targets call), in the wire format and the .drawlist file format:
// bit flips, truncations, and numbers replaced by NaN, infinities, huge, tiny and negative
// values. No input may crash, and every list that validates must execute with the plain and
// fused executors agreeing.
#include "raster/draw_list_io.h"
#include "ref/fuzz/fuzz_draw_list.h"
#include "ref/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

using namespace lfm;

namespace {

using Entry = fuzz::FuzzOutcome (*)(const std::uint8_t*, std::size_t);

// 60 scenes x 8 mutations of `encode(scene)` through `entry`; returns the outcome counts.
template <typename Encode>
std::array<int, 4> replay(Encode&& encode, Entry entry, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), 1e30f, -1e30f, 1e-30f,
                            0.0f, -0.0f, 1.0f, -1.0f, 65536.0f, 0.5f};
  std::array<int, 4> outcomes{0, 0, 0, 0};
  for (int scene = 0; scene < 60; ++scene) {
    raster::DrawList list = gl::random_scene(3, scene);
    if (static_cast<long>(list.width) * list.height > fuzz::kFuzzMaxPixels) {
      list.width = std::min(list.width, 100);
      list.height = std::min(list.height, 100);
    }
    const std::vector<std::uint8_t> base = encode(list);
    for (int m = 0; m < 8; ++m) {
      std::vector<std::uint8_t> bytes = base;
      switch (m % 4) {
        case 0:  // a few random bit flips
          for (int k = 0; k < 3; ++k) bytes[rng() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
          break;
        case 1:  // truncated
          bytes.resize(rng() % bytes.size());
          break;
        case 2:  // aligned float slots replaced by special values
          for (int k = 0; k < 16; ++k) {
            const std::size_t at = (rng() % (bytes.size() / 4)) * 4;
            std::memcpy(&bytes[at], &specials[rng() % std::size(specials)], 4);
          }
          break;
        default:  // a random byte run overwritten
          for (std::size_t k = rng() % bytes.size(), n = 0; k < bytes.size() && n < 12; ++k, ++n)
            bytes[k] = static_cast<std::uint8_t>(rng());
      }
      ++outcomes[static_cast<int>(entry(bytes.data(), bytes.size()))];
    }
  }
  MESSAGE("unreadable ", outcomes[0], ", invalid ", outcomes[1], ", too large ", outcomes[2],
          ", executed ", outcomes[3]);
  return outcomes;
}

}  // namespace

TEST_CASE("fuzz replay, wire format: mutated draw lists are refused or executed, never a crash") {
  const std::array<int, 4> o = replay(fuzz::draw_list_bytes, fuzz::fuzz_draw_list_bytes, 20261212);
  // The replay must reach the rasterizer, not only the reader's refusals.
  CHECK(o[static_cast<int>(fuzz::FuzzOutcome::executed)] > 50);
  CHECK(o[static_cast<int>(fuzz::FuzzOutcome::unreadable)] > 0);
}

TEST_CASE("fuzz replay, .drawlist files: mutated files are refused or executed, never a crash") {
  const std::array<int, 4> o = replay(raster::encode_draw_list, fuzz::fuzz_draw_list_file_bytes, 20261213);
  CHECK(o[static_cast<int>(fuzz::FuzzOutcome::executed)] > 50);
  CHECK(o[static_cast<int>(fuzz::FuzzOutcome::unreadable)] > 0);
  // decode_draw_list validates what it reads: a file never yields an invalid list.
  CHECK(o[static_cast<int>(fuzz::FuzzOutcome::invalid)] == 0);
}
