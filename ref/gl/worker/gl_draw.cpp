#include "ref/gl/worker/gl_draw.h"

#include <cstdint>
#include <stdexcept>
#include <string>

namespace lfm::gl {

namespace {

constexpr int kPositionFloats = 4;  // clip-space x, y, z, w
constexpr int kTexcoordFloats = 2;

std::string error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    default: return "GL error " + std::to_string(e);
  }
}

const void* offset(std::size_t bytes) { return reinterpret_cast<const void*>(bytes); }

// Byte offsets of the three arrays in a pass's vertex buffer.
struct PassLayout {
  std::size_t vertices, texcoord0, texcoord1, bytes;
  explicit PassLayout(const raster::Pass& p) {
    vertices = p.triangles.size() * 3;
    texcoord0 = vertices * kPositionFloats * sizeof(float);
    texcoord1 = texcoord0 + vertices * kTexcoordFloats * sizeof(float);
    bytes = texcoord1 +
            (p.combine == raster::Combine::modulate ? vertices * kTexcoordFloats * sizeof(float) : 0);
  }
};

}  // namespace

bool has_s3tc(const GlFunctions& gl) {
  const auto* ext = reinterpret_cast<const char*>(gl.GetString(GL_EXTENSIONS));
  if (!ext) return false;
  const std::string all = std::string(" ") + ext + " ";
  return all.find(" GL_EXT_texture_compression_s3tc ") != std::string::npos;
}

void PreparedList::check(const char* where) {
  const GLenum e = gl_.GetError();
  if (e != GL_NO_ERROR) throw std::runtime_error(error_name(e) + " " + where);
}

PreparedList::PreparedList(const GlFunctions& gl, const raster::DrawList& list, bool window,
                           bool rgb_scale_on_unit0, bool half_float_target)
    : gl_(gl),
      list_(list),
      window_(window),
      rgb_scale_on_unit0_(rgb_scale_on_unit0),
      half_float_target_(half_float_target) {
  while (gl_.GetError() != GL_NO_ERROR) {
  }
  GLint max_texture = 0, max_renderbuffer = 0, max_viewport[2] = {0, 0};
  gl_.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture);
  gl_.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
  gl_.GetIntegerv(GL_MAX_VIEWPORT_DIMS, max_viewport);
  if (list.width > max_renderbuffer || list.height > max_renderbuffer)
    throw std::runtime_error("framebuffer " + std::to_string(list.width) + "x" +
                             std::to_string(list.height) + " exceeds GL_MAX_RENDERBUFFER_SIZE " +
                             std::to_string(max_renderbuffer));
  // GL would silently clamp a larger viewport, which raster/ does not: refuse instead.
  if (list.viewport.width > max_viewport[0] || list.viewport.height > max_viewport[1])
    throw std::runtime_error("viewport exceeds GL_MAX_VIEWPORT_DIMS " +
                             std::to_string(max_viewport[0]) + "x" +
                             std::to_string(max_viewport[1]));

  gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  textures_.resize(list.textures.size());
  if (!textures_.empty()) gl_.GenTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
  for (std::size_t i = 0; i < list.textures.size(); ++i) {
    const raster::Texture& t = list.textures[i];
    if (t.width > max_texture || t.height > max_texture)
      throw std::runtime_error("texture " + std::to_string(i) + " exceeds GL_MAX_TEXTURE_SIZE " +
                               std::to_string(max_texture));
    const bool rgba = t.format == raster::TextureFormat::rgba8;
    const GLint filter = t.filter == raster::Filter::bilinear ? GL_LINEAR : GL_NEAREST;
    gl_.BindTexture(GL_TEXTURE_2D, textures_[i]);
    if (t.format == raster::TextureFormat::bc1) {
      // The blocks as they are: the driver decodes them, as it would a real viewer's atlas.
      if (!has_s3tc(gl_))
        throw std::runtime_error("texture " + std::to_string(i) +
                                 " is bc1 and the GL context lacks GL_EXT_texture_compression_s3tc");
      gl_.CompressedTexImage2D(GL_TEXTURE_2D, 0, GL_COMPRESSED_RGB_S3TC_DXT1_EXT, t.width, t.height,
                               0, static_cast<GLsizei>(t.texels.size()), t.texels.data());
    } else {
      gl_.TexImage2D(GL_TEXTURE_2D, 0, rgba ? GL_RGBA8 : GL_RGB8, t.width, t.height, 0,
                     rgba ? GL_RGBA : GL_RGB, GL_UNSIGNED_BYTE, t.texels.data());
    }
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  check("uploading textures");

  // Unrolled vertex arrays: each listed triangle's corner positions copied bit for bit, so
  // every pass submits identical vertices (GL invariance then makes depth EQUAL exact).
  buffers_.resize(list.passes.size());
  if (!buffers_.empty()) gl_.GenBuffers(static_cast<GLsizei>(buffers_.size()), buffers_.data());
  for (std::size_t p = 0; p < list.passes.size(); ++p) {
    const raster::Pass& pass = list.passes[p];
    const PassLayout layout(pass);
    std::vector<float> data(layout.bytes / sizeof(float));
    float* pos = data.data();
    float* tc0 = data.data() + layout.texcoord0 / sizeof(float);
    float* tc1 = data.data() + layout.texcoord1 / sizeof(float);
    for (std::size_t k = 0; k < pass.triangles.size(); ++k) {
      const auto& tri = list.triangles[pass.triangles[k]];
      for (int c = 0; c < 3; ++c) {
        const raster::ClipPosition& v = list.positions[tri[c]];
        *pos++ = v.x;
        *pos++ = v.y;
        *pos++ = v.z;
        *pos++ = v.w;
        const raster::TexCoord& a = pass.texcoord0[k * 3 + c];
        *tc0++ = a.s;
        *tc0++ = a.t;
        if (pass.combine == raster::Combine::modulate) {
          const raster::TexCoord& b = pass.texcoord1[k * 3 + c];
          *tc1++ = b.s;
          *tc1++ = b.t;
        }
      }
    }
    gl_.BindBuffer(GL_ARRAY_BUFFER, buffers_[p]);
    gl_.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(layout.bytes),
                   data.empty() ? nullptr : data.data(), GL_STATIC_DRAW);
  }
  gl_.BindBuffer(GL_ARRAY_BUFFER, 0);
  check("uploading vertex buffers");

  if (window_) {  // framebuffer 0: OSMesa's buffer, single-buffered (GL_FRONT)
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl_.DrawBuffer(GL_FRONT);
    gl_.ReadBuffer(GL_FRONT);
    check("binding the window-system framebuffer");
    return;
  }
  gl_.GenFramebuffers(1, &fbo_);
  gl_.GenRenderbuffers(1, &color_rb_);
  gl_.GenRenderbuffers(1, &depth_stencil_rb_);
  gl_.BindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  gl_.RenderbufferStorage(GL_RENDERBUFFER, half_float_target_ ? GL_RGBA16F : GL_RGBA8, list.width,
                          list.height);
  gl_.BindRenderbuffer(GL_RENDERBUFFER, depth_stencil_rb_);
  gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, list.width, list.height);
  gl_.BindRenderbuffer(GL_RENDERBUFFER, 0);
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                              depth_stencil_rb_);
  const GLenum status = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("framebuffer object incomplete (status " + std::to_string(status) +
                             ")");
  gl_.DrawBuffer(GL_COLOR_ATTACHMENT0);
  gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
  check("creating the framebuffer object");
}

PreparedList::~PreparedList() {
  gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
  gl_.BindBuffer(GL_ARRAY_BUFFER, 0);
  if (fbo_) gl_.DeleteFramebuffers(1, &fbo_);
  if (color_rb_) gl_.DeleteRenderbuffers(1, &color_rb_);
  if (depth_stencil_rb_) gl_.DeleteRenderbuffers(1, &depth_stencil_rb_);
  if (!buffers_.empty()) gl_.DeleteBuffers(static_cast<GLsizei>(buffers_.size()), buffers_.data());
  if (!textures_.empty())
    gl_.DeleteTextures(static_cast<GLsizei>(textures_.size()), textures_.data());
  while (gl_.GetError() != GL_NO_ERROR) {
  }
}

// State that is the same for every pass.
void PreparedList::set_fixed_state() {
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  // Dithering is enabled by default in GL and would add position-dependent noise on drivers
  // that implement it for RGBA8.
  gl_.Disable(GL_DITHER);
  gl_.Disable(GL_LIGHTING);
  gl_.Disable(GL_CULL_FACE);
  gl_.Disable(GL_ALPHA_TEST);
  gl_.Disable(GL_FOG);
  gl_.Disable(GL_SCISSOR_TEST);
  gl_.Disable(GL_MULTISAMPLE);
  gl_.Disable(GL_POLYGON_OFFSET_FILL);
  gl_.Disable(GL_COLOR_LOGIC_OP);
  gl_.ShadeModel(GL_SMOOTH);
  gl_.Hint(GL_PERSPECTIVE_CORRECTION_HINT, GL_NICEST);
  gl_.Color4f(1.0f, 1.0f, 1.0f, 1.0f);
  // Positions are already clip space.
  gl_.MatrixMode(GL_PROJECTION);
  gl_.LoadIdentity();
  gl_.MatrixMode(GL_MODELVIEW);
  gl_.LoadIdentity();
  for (GLenum unit : {GL_TEXTURE0, GL_TEXTURE1}) {
    gl_.ActiveTexture(unit);
    gl_.MatrixMode(GL_TEXTURE);
    gl_.LoadIdentity();
  }
  gl_.MatrixMode(GL_MODELVIEW);
  gl_.Viewport(list_.viewport.x, list_.viewport.y, list_.viewport.width, list_.viewport.height);
  gl_.DepthRange(0.0, 1.0);
  // The stencil buffer counts fragments written: INCR on depth pass (with the depth test off
  // every fragment takes the zpass path), saturating at 255 like Framebuffer::writes.
  gl_.Enable(GL_STENCIL_TEST);
  gl_.StencilFunc(GL_ALWAYS, 0, 0xff);
  gl_.StencilOp(GL_KEEP, GL_KEEP, GL_INCR);
  gl_.StencilMask(0xff);
  gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  gl_.EnableClientState(GL_VERTEX_ARRAY);
}

void PreparedList::set_pass_state(const raster::Pass& pass) {
  const bool modulate = pass.combine == raster::Combine::modulate;
  const float scale = static_cast<float>(pass.rgb_scale);

  // Unit 0: texture0 replaces (RGB_SCALE applies here only when it is the whole combine).
  gl_.ActiveTexture(GL_TEXTURE0);
  gl_.Enable(GL_TEXTURE_2D);
  gl_.BindTexture(GL_TEXTURE_2D, textures_[pass.texture0]);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_COMBINE_RGB, GL_REPLACE);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE0_RGB, GL_TEXTURE);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND0_RGB, GL_SRC_COLOR);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_COMBINE_ALPHA, GL_REPLACE);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE0_ALPHA, GL_TEXTURE);
  gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND0_ALPHA, GL_SRC_ALPHA);
  gl_.TexEnvf(GL_TEXTURE_ENV, GL_RGB_SCALE, modulate && !rgb_scale_on_unit0_ ? 1.0f : scale);
  gl_.TexEnvf(GL_TEXTURE_ENV, GL_ALPHA_SCALE, 1.0f);

  // Unit 1: previous x texture1, scaled.
  gl_.ActiveTexture(GL_TEXTURE1);
  if (modulate) {
    gl_.Enable(GL_TEXTURE_2D);
    gl_.BindTexture(GL_TEXTURE_2D, textures_[pass.texture1]);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_COMBINE);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_COMBINE_RGB, GL_MODULATE);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE0_RGB, GL_PREVIOUS);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND0_RGB, GL_SRC_COLOR);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE1_RGB, GL_TEXTURE);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND1_RGB, GL_SRC_COLOR);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_COMBINE_ALPHA, GL_MODULATE);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE0_ALPHA, GL_PREVIOUS);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND0_ALPHA, GL_SRC_ALPHA);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_SOURCE1_ALPHA, GL_TEXTURE);
    gl_.TexEnvi(GL_TEXTURE_ENV, GL_OPERAND1_ALPHA, GL_SRC_ALPHA);
    gl_.TexEnvf(GL_TEXTURE_ENV, GL_RGB_SCALE, rgb_scale_on_unit0_ ? 1.0f : scale);
    gl_.TexEnvf(GL_TEXTURE_ENV, GL_ALPHA_SCALE, 1.0f);
  } else {
    gl_.Disable(GL_TEXTURE_2D);
  }

  switch (pass.blend) {
    case raster::Blend::none:
      gl_.Disable(GL_BLEND);
      break;
    case raster::Blend::add:
    case raster::Blend::reverse_subtract:
      gl_.Enable(GL_BLEND);
      gl_.BlendFunc(GL_ONE, GL_ONE);
      gl_.BlendEquation(pass.blend == raster::Blend::add ? GL_FUNC_ADD : GL_FUNC_REVERSE_SUBTRACT);
      break;
  }
  switch (pass.depth) {
    case raster::DepthMode::off:
      gl_.Disable(GL_DEPTH_TEST);
      gl_.DepthMask(GL_FALSE);
      break;
    case raster::DepthMode::less_write:
      gl_.Enable(GL_DEPTH_TEST);
      gl_.DepthFunc(GL_LESS);
      gl_.DepthMask(GL_TRUE);
      break;
    case raster::DepthMode::equal:
      gl_.Enable(GL_DEPTH_TEST);
      gl_.DepthFunc(GL_EQUAL);
      gl_.DepthMask(GL_FALSE);
      break;
  }
}

void PreparedList::draw_frame() {
  set_fixed_state();
  gl_.ClearColor(list_.clear_color[0] / 255.0f, list_.clear_color[1] / 255.0f,
                 list_.clear_color[2] / 255.0f, list_.clear_color[3] / 255.0f);
  gl_.ClearDepth(list_.clear_depth);
  gl_.ClearStencil(0);
  gl_.DepthMask(GL_TRUE);
  gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  for (std::size_t p = 0; p < list_.passes.size(); ++p) {
    const raster::Pass& pass = list_.passes[p];
    if (pass.triangles.empty()) continue;
    set_pass_state(pass);
    const PassLayout layout(pass);
    gl_.BindBuffer(GL_ARRAY_BUFFER, buffers_[p]);
    gl_.VertexPointer(kPositionFloats, GL_FLOAT, 0, offset(0));
    gl_.ClientActiveTexture(GL_TEXTURE0);
    gl_.EnableClientState(GL_TEXTURE_COORD_ARRAY);
    gl_.TexCoordPointer(kTexcoordFloats, GL_FLOAT, 0, offset(layout.texcoord0));
    gl_.ClientActiveTexture(GL_TEXTURE1);
    if (pass.combine == raster::Combine::modulate) {
      gl_.EnableClientState(GL_TEXTURE_COORD_ARRAY);
      gl_.TexCoordPointer(kTexcoordFloats, GL_FLOAT, 0, offset(layout.texcoord1));
    } else {
      gl_.DisableClientState(GL_TEXTURE_COORD_ARRAY);
    }
    gl_.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(layout.vertices));
  }
  gl_.BindBuffer(GL_ARRAY_BUFFER, 0);
  check("drawing");
}

ReadBack PreparedList::read_back() {
  ReadBack r;
  r.width = list_.width;
  r.height = list_.height;
  const std::size_t n = static_cast<std::size_t>(r.width) * r.height;
  r.color.resize(n * 4);
  r.writes.resize(n);
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl_.ReadPixels(0, 0, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, r.color.data());
  gl_.ReadPixels(0, 0, r.width, r.height, GL_STENCIL_INDEX, GL_UNSIGNED_BYTE, r.writes.data());
  check("reading back");
  return r;
}

}  // namespace lfm::gl
