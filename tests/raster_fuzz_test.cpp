// Replays fixed-seed mutations of valid draw lists through the fuzz entry point (the same
// function the libFuzzer target calls): bit flips, truncations, and numbers replaced by NaN,
// infinities, huge, tiny and negative values. No input may crash, and every list that
// validates must execute with the plain and fused executors agreeing.
#include "tests/gl/fuzz_draw_list.h"
#include "tests/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

using namespace lfm;

TEST_CASE("fuzz replay: mutated draw lists are refused or executed, never a crash") {
  std::mt19937_64 rng(20261212);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), 1e30f, -1e30f, 1e-30f,
                            0.0f, -0.0f, 1.0f, -1.0f, 65536.0f, 0.5f};
  int outcomes[4] = {0, 0, 0, 0};
  for (int scene = 0; scene < 60; ++scene) {
    raster::DrawList list = gl::random_scene(3, scene);
    if (static_cast<long>(list.width) * list.height > gl::kFuzzMaxPixels) {
      list.width = std::min(list.width, 100);
      list.height = std::min(list.height, 100);
    }
    const std::vector<std::uint8_t> base = gl::draw_list_bytes(list);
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
      const gl::FuzzOutcome o = gl::fuzz_draw_list_bytes(bytes.data(), bytes.size());
      ++outcomes[static_cast<int>(o)];
    }
  }
  MESSAGE("unreadable ", outcomes[0], ", invalid ", outcomes[1], ", too large ", outcomes[2],
          ", executed ", outcomes[3]);
  // The replay must reach the rasterizer, not only the reader's refusals.
  CHECK(outcomes[static_cast<int>(gl::FuzzOutcome::executed)] > 50);
  CHECK(outcomes[static_cast<int>(gl::FuzzOutcome::unreadable)] > 0);
}
