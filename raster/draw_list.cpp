#include "raster/draw_list.h"

#include <cmath>
#include <string>

namespace lfm::raster {

namespace {
std::string at_pass(std::size_t p) { return "pass " + std::to_string(p) + ": "; }
}  // namespace

std::string validate(const DrawList& list) {
  if (list.width <= 0 || list.height <= 0 || list.width > kMaxFramebufferSize ||
      list.height > kMaxFramebufferSize)
    return "framebuffer size " + std::to_string(list.width) + "x" + std::to_string(list.height) +
           " is outside 1.." + std::to_string(kMaxFramebufferSize) + " per side";
  const Viewport& v = list.viewport;
  if (v.width <= 0 || v.height <= 0 || v.width > kMaxFramebufferSize ||
      v.height > kMaxFramebufferSize || v.x < -kMaxFramebufferSize || v.x > kMaxFramebufferSize ||
      v.y < -kMaxFramebufferSize || v.y > kMaxFramebufferSize)
    return "viewport " + std::to_string(v.x) + "," + std::to_string(v.y) + " " +
           std::to_string(v.width) + "x" + std::to_string(v.height) +
           " is outside the supported range (sizes 1.." + std::to_string(kMaxFramebufferSize) +
           ", offsets within +-" + std::to_string(kMaxFramebufferSize) + ")";
  if (!(list.clear_depth >= 0.0f && list.clear_depth <= 1.0f))
    return "clear_depth must be in [0, 1]";
  for (std::size_t t = 0; t < list.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      if (list.triangles[t][c] >= list.positions.size())
        return "triangle " + std::to_string(t) + " corner " + std::to_string(c) +
               ": vertex index " + std::to_string(list.triangles[t][c]) + " is out of range (" +
               std::to_string(list.positions.size()) + " positions)";
  for (std::size_t i = 0; i < list.textures.size(); ++i) {
    const Texture& tex = list.textures[i];
    if (tex.width <= 0 || tex.height <= 0 || tex.width > kMaxTextureSize ||
        tex.height > kMaxTextureSize)
      return "texture " + std::to_string(i) + ": size " + std::to_string(tex.width) + "x" +
             std::to_string(tex.height) + " is outside 1.." + std::to_string(kMaxTextureSize);
    if (tex.format != TextureFormat::rgb8 && tex.format != TextureFormat::rgba8 &&
        tex.format != TextureFormat::bc1)
      return "texture " + std::to_string(i) + ": format " +
             std::to_string(static_cast<int>(tex.format)) + " is not rgb8, rgba8 or bc1";
    const std::size_t expected = tex.texel_bytes();
    if (tex.texels.size() != expected)
      return "texture " + std::to_string(i) + ": holds " + std::to_string(tex.texels.size()) +
             " bytes, its size and format need " + std::to_string(expected) +
             (tex.format == TextureFormat::bc1 ? " (8 bytes per 4x4 block)" : "");
  }
  for (std::size_t p = 0; p < list.passes.size(); ++p) {
    const Pass& pass = list.passes[p];
    for (std::size_t k = 0; k < pass.triangles.size(); ++k)
      if (pass.triangles[k] >= list.triangles.size())
        return at_pass(p) + "triangle " + std::to_string(pass.triangles[k]) + " (entry " +
               std::to_string(k) + ") is out of range (" + std::to_string(list.triangles.size()) +
               " triangles)";
    auto check_unit = [&](int unit, int tex, const std::vector<TexCoord>& tc) -> std::string {
      if (tex < 0 || static_cast<std::size_t>(tex) >= list.textures.size())
        return at_pass(p) + "texture" + std::to_string(unit) + " index " + std::to_string(tex) +
               " is out of range (" + std::to_string(list.textures.size()) + " textures)";
      if (tc.size() != pass.triangles.size() * 3)
        return at_pass(p) + "texcoord" + std::to_string(unit) + " has " +
               std::to_string(tc.size()) + " entries, 3 per triangle needs " +
               std::to_string(pass.triangles.size() * 3);
      for (std::size_t k = 0; k < tc.size(); ++k)
        if (!std::isfinite(tc[k].s) || !std::isfinite(tc[k].t))
          return at_pass(p) + "texcoord" + std::to_string(unit) + " entry " + std::to_string(k) +
                 " is not finite";
      return {};
    };
    if (std::string e = check_unit(0, pass.texture0, pass.texcoord0); !e.empty()) return e;
    if (pass.combine == Combine::modulate) {
      if (std::string e = check_unit(1, pass.texture1, pass.texcoord1); !e.empty()) return e;
    }
    if (pass.rgb_scale != 1 && pass.rgb_scale != 2 && pass.rgb_scale != 4)
      return at_pass(p) + "rgb_scale " + std::to_string(pass.rgb_scale) + " is not 1, 2 or 4";
  }
  return {};
}

}  // namespace lfm::raster
