// Rendering a raster::DrawList through real OpenGL fixed function, for the cross-check of
// raster/ against Mesa's llvmpipe and softpipe (OSMesa) and against a GPU (EGL).
//
// Every draw-list field maps to one piece of GL 1.3 + ARB_texture_env_combine +
// EXT_blend_subtract state (ref/gl/README.md lists the mapping); the scene is drawn
// into a framebuffer object (RGBA8 colour, DEPTH24_STENCIL8) on every driver, with the stencil
// buffer counting fragments written per pixel (INCR on depth pass) so that the result carries
// raster::Framebuffer::writes as well as colour.
//
// Each GlSession runs its GL context in its own worker process (lfm_gl_worker): Gallium OSMesa
// fixes its driver once per process, so a process can hold llvmpipe and softpipe sessions
// side by side, or one after the other, only this way. Context creation is slow (LLVM): keep a
// session and render many lists through it.
//
// Does not implement: anything a draw list cannot express; multisampling; windows.
#pragma once

#include "raster/draw_list.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace lfm::gl {

enum class Driver : std::uint8_t {
  llvmpipe,  // OSMesa with GALLIUM_DRIVER=llvmpipe
  softpipe,  // OSMesa with GALLIUM_DRIVER=softpipe
  egl,       // EGL device platform (a GPU), else EGL_PLATFORM_SURFACELESS_MESA
};

// "llvmpipe", "softpipe", "egl"; throws std::invalid_argument listing them otherwise.
Driver driver_by_name(std::string_view name);
std::string_view driver_name(Driver d);

struct GlImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> color;   // width * height * 4, RGBA, row 0 = bottom (glReadPixels)
  std::vector<std::uint8_t> writes;  // width * height stencil values: fragments written
  std::string renderer;              // GL_RENDERER
};

// Deliberate departures from the GL mapping above, to measure what the renderer's spec
// (ref/conform/SPEC.md) insists on: each is what a plausible implementation
// might do instead, and `lfm conform run --variant` renders a kit with it.
struct GlVariant {
  // Draw into the context's window-system framebuffer (OSMesa's own buffer, made the list's
  // size) instead of a framebuffer object; OSMesa only (EGL here has no surface).
  bool window_framebuffer = false;
  // GL_RGB_SCALE on unit 0 (the surface texture, REPLACE) instead of unit 1 (the MODULATE):
  // clamp(scale * surface) * view instead of clamp(scale * surface * view).
  bool rgb_scale_on_unit0 = false;
  // An RGBA16F colour renderbuffer instead of RGBA8 (framebuffer object only): blending
  // unclamped in float, each result stored as half (raster's BlendArithmetic::half_float),
  // read back as GL_UNSIGNED_BYTE.
  bool half_float_target = false;
  std::uint32_t flags() const {
    return (window_framebuffer ? 1u : 0u) | (rgb_scale_on_unit0 ? 2u : 0u) | (half_float_target ? 4u : 0u);
  }
};

class GlSession {
 public:
  // Starts the worker and creates its context; throws std::runtime_error with the worker's
  // explanation when the driver is unavailable (no OSMesa driver of that name, no EGL).
  explicit GlSession(Driver driver);
  ~GlSession();
  GlSession(GlSession&& other) noexcept;
  GlSession& operator=(GlSession&& other) noexcept;
  GlSession(const GlSession&) = delete;
  GlSession& operator=(const GlSession&) = delete;

  Driver driver() const { return driver_; }
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& version() const { return version_; }    // GL_VERSION
  // How the context was made: "osmesa", "egl-device", "egl-surfaceless".
  const std::string& platform() const { return platform_; }
  // Whether the context lists GL_EXT_texture_compression_s3tc (bc1 textures need it).
  bool s3tc() const { return s3tc_; }

  // Throws std::invalid_argument with raster::validate's message for an invalid list, and
  // std::runtime_error for a GL failure (the session stays usable after either).
  GlImage render(const raster::DrawList& list);
  // The same with a variant (GlVariant{} renders exactly as render(list)).
  GlImage render(const raster::DrawList& list, const GlVariant& variant);

  // Benchmark entry: uploads textures and vertex buffers once, draws one untimed warm-up
  // frame, then `frames` timed frames (clear, all passes, glFinish) and returns each frame's
  // wall-clock seconds.
  std::vector<double> time_frames(const raster::DrawList& list, int frames);

 private:
  void close();
  Driver driver_;
  int socket_ = -1;
  int pid_ = -1;
  std::string renderer_, version_, platform_;
  bool s3tc_ = false;
};

}  // namespace lfm::gl
