// Drawing a raster::DrawList with fixed-function GL state that mirrors the draw list
// semantics of raster/draw_list.h one to one (ref/gl/README.md tabulates it).
#pragma once

#include "raster/draw_list.h"
#include "ref/gl/worker/gl_functions.h"

#include <cstdint>
#include <vector>

namespace lfm::gl {

struct ReadBack {
  int width = 0, height = 0;
  std::vector<std::uint8_t> color;   // RGBA, row 0 = bottom
  std::vector<std::uint8_t> writes;  // stencil: fragments written per pixel
};

// Whether the current context lists GL_EXT_texture_compression_s3tc (bc1 textures are
// uploaded with glCompressedTexImage2D(GL_COMPRESSED_RGB_S3TC_DXT1_EXT) only where it does).
bool has_s3tc(const GlFunctions& gl);

// Textures, vertex buffers and the framebuffer object of one draw list, created on
// construction (the current context must stay current) and deleted on destruction.
// Throws std::runtime_error when the list exceeds the context's limits or GL reports an error.
class PreparedList {
 public:
  // window: draw into the current window-system framebuffer (framebuffer 0, which must be the
  // list's size) instead of a framebuffer object; rgb_scale_on_unit0: GL_RGB_SCALE set on unit
  // 0 instead of unit 1 (both gl_render.h GlVariant, for measuring the spec's rules).
  // half_float_target: an RGBA16F colour renderbuffer instead of RGBA8.
  PreparedList(const GlFunctions& gl, const raster::DrawList& list, bool window = false,
               bool rgb_scale_on_unit0 = false, bool half_float_target = false);
  ~PreparedList();
  PreparedList(const PreparedList&) = delete;
  PreparedList& operator=(const PreparedList&) = delete;

  void draw_frame();  // clear, then every pass in order
  ReadBack read_back();

 private:
  void set_fixed_state();
  void set_pass_state(const raster::Pass& pass);
  void check(const char* where);

  const GlFunctions& gl_;
  const raster::DrawList& list_;
  std::vector<GLuint> textures_;
  std::vector<GLuint> buffers_;  // one per pass: positions, texcoord0, texcoord1 (unrolled)
  GLuint fbo_ = 0, color_rb_ = 0, depth_stencil_rb_ = 0;
  bool window_ = false, rgb_scale_on_unit0_ = false, half_float_target_ = false;
};

}  // namespace lfm::gl
