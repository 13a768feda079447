// Deterministic random draw lists for the OpenGL cross-check (`lfm glcheck --scenes random:N`
// and tests/raster_gl_check_test.cpp). Scene `index` under `seed` is always the same list: it draws
// from its own std::mt19937_64, seeded from (seed, index), and turns raw 64-bit draws into
// numbers itself (std::uniform_*_distribution output is implementation-defined). Geometry uses
// std::sin/cos/tan/pow from the C library, so a different libm may move a vertex by an ulp.
//
// Each scene has a framebuffer (mostly 32..200 pixels a side, 10% 200..320, 5% 400..640), a
// viewport (full; smaller and offset inside; or partly outside the framebuffer), a clear
// colour and depth, 1..6 random textures, geometry from one to three families, and 1..12
// passes. Families:
//   grid        a jittered grid of quads (random diagonals) on a plane seen in perspective,
//               often tilted so w varies from the near plane to beyond the far plane; large
//               ones cross the near plane and pass behind the camera (shared vertices/edges)
//   fan         a closed fan around a centre vertex, 3..32 segments (shared edges meeting at
//               one vertex: every pixel must be covered exactly once)
//   huge        1..3 triangles reaching far outside the viewport (up to 30x its size, rarely
//               1000x), with w from 0.1 to 50
//   tiny        10..200 triangles of 0.05..4 pixels, random w
//   sliver      3..30 needle triangles, 0.001..0.7 pixels wide, some in a fan sharing a vertex
//   layers      2..6 large overlapping triangles at distinct depths (depth LESS/EQUAL work)
//   crossing    two planes intersecting in depth (the intersection line is decided by depth
//               arithmetic, so it is a known source of differences)
//   clip        5..60 triangles with random clip coordinates, w in 0.1..50 and z beyond
//               [-w, w]: clipped at the near and the far plane
//   aligned     (alone in its scene) one quad exactly covering the viewport, textures 1/2, 1
//               or 2 times the viewport size, coordinates 0..1: pixel centres fall exactly on
//               texel centres, texel boundaries, or quarter points (exact ties in sampling)
// Textures: sizes from {1x1, 2x2, 3x5, 5x3, 16x16, 32x8, 64x64, 128x128, 257x129} or random
// 1..300 a side; RGB8 or RGBA8; nearest or bilinear; noise, gradients, checkers or extreme
// values (0, 1, 127, 128, 254, 255), scaled so that twelve additive passes do not simply
// saturate.
// Passes: texture0 alone or texture0 x texture1, RGB_SCALE 1/2/4, blend none (first pass
// only), ADD or REVERSE_SUBTRACT; depth: LESS+write then EQUAL (the LFM scheme, 65%), all off
// (15%), all LESS (10%) or mixed per pass (10%); each pass draws all triangles, a shuffled
// order, or a random subset. Texture coordinates: a per-pass affine map of a per-vertex
// parameter (a continuous mesh mapping, often beyond [0, 1] into clamp-to-edge), independent
// per-corner values, or values snapped to texel boundaries or centres.
#pragma once

#include "raster/draw_list.h"

#include <cstdint>
#include <string>

namespace lfm::gl {

struct RandomScene {
  raster::DrawList list;
  std::string description;  // e.g. "96x120 vp 0,0 96x120; grid+tiny; 7 passes, depth lfm"
};

RandomScene make_random_scene(std::uint64_t seed, int index);
// make_random_scene's scene with each texture, with probability 3/4, replaced by a bc1 texture
// of its size and filter (`lfm glcheck --scenes bc1:N`): random blocks, from a stream of their
// own (so make_random_scene's scenes stay as they are), of five kinds: any endpoints,
// 4-colour, 3-colour, equal endpoints and extreme channel values, at random indices.
RandomScene make_random_bc1_scene(std::uint64_t seed, int index);
raster::DrawList random_scene(std::uint64_t seed, int index);

}  // namespace lfm::gl
