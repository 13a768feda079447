// How OSMesa's llvmpipe and softpipe decode BC1, measured: a texture of every endpoint case
// (each channel's value pairs in both modes, every 16-bit colour against itself, its
// neighbours and its complement; each block showing its four palette entries), uploaded with
// glCompressedTexImage2D and drawn 1:1 with nearest filtering, is read back and compared with
// every raster::Bc1Decode: the driver's profile value must match every texel.
#ifdef LFM_WITH_GL

#include "raster/bc1.h"
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/gl/gl_render.h"

#include <doctest/doctest.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace {

using namespace lfm;

// The blocks of every endpoint case, indices 0, 1, 2, 3 along each block row.
std::vector<std::uint8_t> endpoint_case_blocks() {
  std::vector<std::array<int, 2>> pairs;
  const int shift[3] = {11, 5, 0}, bits[3] = {5, 6, 5};
  for (int c = 0; c < 3; ++c) {
    const int m = (1 << bits[c]) - 1;
    for (int a = 0; a <= m; ++a)
      for (int b = 0; b <= m; ++b) {
        const int c0 = a << shift[c], c1 = b << shift[c];
        // Another channel set to decide the mode where this one ties: blue for red, red for
        // green and blue.
        const int tie = c == 0 ? 1 : 1 << 11;
        pairs.push_back({c0 | tie, c1});
        pairs.push_back({c0, c1 | tie});
        if (c == 0) pairs.push_back({c0, c1});
      }
  }
  for (int v = 0; v < 65536; ++v)
    for (int w : {v, v - 1, v + 1, 65535 - v})
      if (w >= 0 && w < 65536) pairs.push_back({v, w});
  std::vector<std::uint8_t> blocks;
  for (const auto& [c0, c1] : pairs)
    for (int byte : {c0 & 255, c0 >> 8, c1 & 255, c1 >> 8, 0xe4, 0xe4, 0xe4, 0xe4})
      blocks.push_back(static_cast<std::uint8_t>(byte));
  return blocks;
}

raster::DrawList texture_quad(const raster::Texture& tex) {
  raster::DrawList list;
  list.width = tex.width;
  list.height = tex.height;
  list.viewport = {0, 0, tex.width, tex.height};
  list.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  list.triangles = {{0, 1, 2}, {0, 2, 3}};
  list.textures.push_back(tex);
  raster::Pass p;
  p.triangles = {0, 1};
  p.texture0 = 0;
  p.texcoord0 = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
  p.blend = raster::Blend::none;
  p.depth = raster::DepthMode::off;
  list.passes.push_back(p);
  return list;
}

void measure(gl::Driver driver, raster::Bc1Decode expected) {
  constexpr int kBlocksPerRow = 256;
  std::vector<std::uint8_t> blocks = endpoint_case_blocks();
  const std::size_t rows = (blocks.size() / 8 + kBlocksPerRow - 1) / kBlocksPerRow;
  blocks.resize(rows * kBlocksPerRow * 8, 0);
  raster::Texture tex;
  tex.width = 4 * kBlocksPerRow;
  tex.height = static_cast<int>(4 * rows);
  tex.format = raster::TextureFormat::bc1;
  tex.filter = raster::Filter::nearest;
  tex.texels = blocks;
  gl::GlSession session(driver);
  MESSAGE(session.renderer() << ": GL_EXT_texture_compression_s3tc "
                             << (session.s3tc() ? "listed" : "not listed"));
  REQUIRE(session.s3tc());
  const raster::DrawList list = texture_quad(tex);
  const gl::GlImage image = session.render(list);
  REQUIRE(image.color.size() == static_cast<std::size_t>(tex.width) * tex.height * 4);
  for (raster::Bc1Decode d : raster::all_bc1_decodes()) {
    const std::vector<std::uint8_t> texels = raster::decode_bc1(tex.texels.data(), tex.width, tex.height, d);
    long long differ = 0;
    for (std::size_t i = 0; i < texels.size() / 3; ++i)
      for (int c = 0; c < 3; ++c) differ += texels[i * 3 + c] != image.color[i * 4 + c];
    MESSAGE(std::string(gl::driver_name(driver)) << " vs " << raster::bc1_decode_name(d) << ": "
                                                 << differ << " of " << texels.size()
                                                 << " texel channels differ");
    if (d == expected) CHECK(differ == 0);
  }
  // And raster/ under the driver's profile draws the same image.
  const raster::Framebuffer ours = raster::execute(
      list, raster::profile_by_name(driver == gl::Driver::llvmpipe ? "llvmpipe" : "softpipe"));
  CHECK(ours.color == image.color);
}

}  // namespace

TEST_CASE("OSMesa llvmpipe decodes bc1 as mesa_llvmpipe, every endpoint case") {
  measure(gl::Driver::llvmpipe, raster::Bc1Decode::mesa_llvmpipe);
}

TEST_CASE("OSMesa softpipe decodes bc1 as mesa_softpipe, every endpoint case") {
  measure(gl::Driver::softpipe, raster::Bc1Decode::mesa_softpipe);
}

#endif  // LFM_WITH_GL
