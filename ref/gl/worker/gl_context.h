// Context creation for the GL worker: OSMesa (the Gallium driver named by GALLIUM_DRIVER) or
// EGL without any surface (device platform for a GPU, else Mesa's surfaceless platform).
// Both give a compatibility-profile context; all drawing goes to a framebuffer object.
#pragma once

#include "ref/gl/worker/gl_functions.h"

#include <memory>
#include <stdexcept>
#include <string>

namespace lfm::gl {

class GlContext {
 public:
  virtual ~GlContext() = default;
  const GlFunctions& functions() const { return gl_; }
  const std::string& platform() const { return platform_; }
  // Makes the window-system framebuffer width x height (GlVariant::window_framebuffer);
  // throws std::runtime_error where the context has none.
  virtual void use_window(int width, int height) {
    (void)width;
    (void)height;
    throw std::runtime_error(platform_ + " has no window-system framebuffer to draw into");
  }

 protected:
  GlFunctions gl_;
  std::string platform_;
};

// `driver` is the GALLIUM_DRIVER the worker was started with; creation fails (throws
// std::runtime_error) if OSMesa gives a different renderer, so a session never silently
// compares against the wrong driver.
std::unique_ptr<GlContext> make_osmesa_context(const std::string& driver);
std::unique_ptr<GlContext> make_egl_context();

}  // namespace lfm::gl
