#include "ref/render/bc1_faults.h"

#include <array>
#include <stdexcept>

namespace lfm {

namespace {

// round(255 n / d) with halves up, the EXT formula's one rounding of a channel whose value is
// n / d of full scale (d = 31 or 63 for an endpoint, 3x that for the 1/3 and 2/3 colours, 2x
// for the midpoint). `wrong`: the other integer next to 255 n / d (none when it is exact).
int channel(int n, int d, bool wrong) {
  const int nearest = (510 * n + d) / (2 * d);
  if (!wrong || (255 * n) % d == 0) return nearest;
  return nearest * d > 255 * n ? nearest - 1 : nearest + 1;
}

}  // namespace

std::vector<std::uint8_t> faulty_bc1_texels(const std::uint8_t* blocks, int width, int height, Bc1Fault fault) {
  if (width % 4 != 0 || height % 4 != 0) throw std::invalid_argument("faulty_bc1_texels: sizes must be multiples of 4");
  const int bw = width / 4, bh = height / 4;
  const bool thirds = fault == Bc1Fault::thirds_rounding;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(width) * height * 3);
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      // Transposed addressing: the block grid walked column by column.
      const int index = fault == Bc1Fault::blocks_transposed ? bx * bh + by : by * bw + bx;
      const std::uint8_t* k = blocks + static_cast<std::size_t>(index) * 8;
      const int c0 = k[0] | k[1] << 8, c1 = k[2] | k[3] << 8;
      const int e0[3] = {(c0 >> 11) & 31, (c0 >> 5) & 63, c0 & 31};
      const int e1[3] = {(c1 >> 11) & 31, (c1 >> 5) & 63, c1 & 31};
      const int full[3] = {31, 63, 31};
      std::array<std::array<std::uint8_t, 3>, 4> pal{};
      const bool four = c0 > c1 || fault == Bc1Fault::no_three_colour;
      for (int c = 0; c < 3; ++c) {
        const int d = full[c];
        pal[0][c] = static_cast<std::uint8_t>(channel(e0[c], d, false));
        pal[1][c] = static_cast<std::uint8_t>(channel(e1[c], d, false));
        if (four) {
          pal[2][c] = static_cast<std::uint8_t>(channel(2 * e0[c] + e1[c], 3 * d, thirds));
          pal[3][c] = static_cast<std::uint8_t>(channel(e0[c] + 2 * e1[c], 3 * d, thirds));
        } else {
          pal[2][c] = static_cast<std::uint8_t>(channel(e0[c] + e1[c], 2 * d, false));
          pal[3][c] = 0;  // black
        }
      }
      for (int t = 0; t < 16; ++t) {
        const int i = (k[4 + (t >> 2)] >> (2 * (t & 3))) & 3;
        const std::size_t at = (static_cast<std::size_t>(4 * by + (t >> 2)) * width + 4 * bx + (t & 3)) * 3;
        for (int c = 0; c < 3; ++c) out[at + c] = pal[i][c];
      }
    }
  return out;
}

}  // namespace lfm
