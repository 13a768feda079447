// The GL entry points the worker uses, all loaded through the context's GetProcAddress
// (OSMesaGetProcAddress or eglGetProcAddress), never through link-time symbols: libOSMesa
// exports its own gl* symbols, which must not be called with an EGL context current.
#pragma once

#define GL_GLEXT_PROTOTYPES 1  // declarations only, for decltype; nothing links against them
#include <GL/gl.h>
#include <GL/glext.h>

#include <stdexcept>
#include <string>

#define LFM_GL_FUNCTION_LIST(X)                                                              \
  X(GetString) X(GetIntegerv) X(GetError) X(Finish) X(Viewport) X(DepthRange) X(ClearColor) \
  X(ClearDepth) X(ClearStencil) X(Clear) X(Enable) X(Disable) X(DepthFunc) X(DepthMask)     \
  X(StencilFunc) X(StencilOp) X(StencilMask) X(ColorMask) X(BlendFunc) X(BlendEquation)     \
  X(ActiveTexture) X(ClientActiveTexture) X(GenTextures) X(DeleteTextures) X(BindTexture)   \
  X(TexImage2D) X(CompressedTexImage2D) X(TexParameteri) X(TexEnvi) X(TexEnvf) X(PixelStorei) X(MatrixMode)          \
  X(LoadIdentity) X(Color4f) X(ShadeModel) X(Hint) X(EnableClientState)                     \
  X(DisableClientState) X(VertexPointer) X(TexCoordPointer) X(DrawArrays) X(ReadPixels)     \
  X(ReadBuffer) X(DrawBuffer) X(GenFramebuffers) X(DeleteFramebuffers) X(BindFramebuffer)   \
  X(FramebufferRenderbuffer) X(CheckFramebufferStatus) X(GenRenderbuffers)                  \
  X(DeleteRenderbuffers) X(BindRenderbuffer) X(RenderbufferStorage) X(GenBuffers)           \
  X(DeleteBuffers) X(BindBuffer) X(BufferData)

namespace lfm::gl {

using ProcLoader = void (*(*)(const char*))();

struct GlFunctions {
#define LFM_GL_DECLARE(name) decltype(&::gl##name) name = nullptr;
  LFM_GL_FUNCTION_LIST(LFM_GL_DECLARE)
#undef LFM_GL_DECLARE

  // Throws std::runtime_error naming the first entry point the context does not provide.
  void load(ProcLoader get) {
#define LFM_GL_LOAD(name)                                                       \
  name = reinterpret_cast<decltype(name)>(get("gl" #name));                     \
  if (!name) throw std::runtime_error("the GL context does not provide gl" #name);
    LFM_GL_FUNCTION_LIST(LFM_GL_LOAD)
#undef LFM_GL_LOAD
  }
};

}  // namespace lfm::gl
