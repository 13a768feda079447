#include "ref/gl/worker/gl_context.h"

#include <GL/osmesa.h>

#ifdef LFM_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

#include <array>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfm::gl {

namespace {

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

void check_renderer(const GlFunctions& gl) {
  if (!gl.GetString(GL_RENDERER)) throw std::runtime_error("glGetString(GL_RENDERER) failed");
}

class OsmesaContext final : public GlContext {
 public:
  explicit OsmesaContext(const std::string& driver) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                           OSMESA_STENCIL_BITS, 8, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) throw std::runtime_error("OSMesaCreateContextAttribs failed");
    // OSMesa wants a colour buffer to make a context current; drawing goes to an FBO.
    if (!OSMesaMakeCurrent(ctx_, window_.data(), GL_UNSIGNED_BYTE, kWindow, kWindow))
      throw std::runtime_error("OSMesaMakeCurrent failed");
    gl_.load(reinterpret_cast<ProcLoader>(&OSMesaGetProcAddress));
    check_renderer(gl_);
    const std::string renderer = reinterpret_cast<const char*>(gl_.GetString(GL_RENDERER));
    if (renderer.find(driver) == std::string::npos)
      throw std::runtime_error("GALLIUM_DRIVER=" + driver + " gave the renderer '" + renderer +
                               "' (is that Gallium driver built into this Mesa?)");
    platform_ = "osmesa";
  }
  ~OsmesaContext() override {
    if (ctx_) OSMesaDestroyContext(ctx_);
  }
  void use_window(int width, int height) override {
    big_window_.assign(static_cast<std::size_t>(width) * height * 4, 0);
    if (!OSMesaMakeCurrent(ctx_, big_window_.data(), GL_UNSIGNED_BYTE, width, height))
      throw std::runtime_error("OSMesaMakeCurrent " + std::to_string(width) + "x" +
                               std::to_string(height) + " failed");
  }

 private:
  static constexpr int kWindow = 4;
  OSMesaContext ctx_ = nullptr;
  std::array<unsigned char, kWindow * kWindow * 4> window_{};
  std::vector<unsigned char> big_window_;  // use_window's buffer (row 0 = bottom, OSMesa's y up)
};

#ifdef LFM_HAVE_EGL
class EglContext final : public GlContext {
 public:
  EglContext() {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display)
      throw std::runtime_error("EGL has no eglGetPlatformDisplayEXT (EGL_EXT_platform_base)");
    std::string tried;
    // A GPU through the device platform, skipping Mesa's software device: the surfaceless
    // fallback below reaches the same software driver.
    if (has_extension(client, "EGL_EXT_platform_device")) {
      auto query_devices =
          reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
      auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
          eglGetProcAddress("eglQueryDeviceStringEXT"));
      std::array<EGLDeviceEXT, 16> devices{};
      EGLint count = 0;
      if (query_devices && query_devices(devices.size(), devices.data(), &count)) {
        for (EGLint i = 0; i < count && !ctx_; ++i) {
          const char* ext = query_device_string ? query_device_string(devices[i], EGL_EXTENSIONS)
                                                : nullptr;
          if (has_extension(ext, "EGL_MESA_device_software")) continue;
          EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          if (try_display(d, tried, "device " + std::to_string(i))) platform_ = "egl-device";
        }
      }
    }
    if (!ctx_ && has_extension(client, "EGL_MESA_platform_surfaceless")) {
      EGLDisplay d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                                          nullptr);
      if (try_display(d, tried, "surfaceless")) platform_ = "egl-surfaceless";
    }
    if (!ctx_)
      throw std::runtime_error("no EGL display gave an OpenGL compatibility context without a "
                               "surface (tried: " + (tried.empty() ? "none" : tried) + ")");
    gl_.load(reinterpret_cast<ProcLoader>(&eglGetProcAddress));
    check_renderer(gl_);
  }
  ~EglContext() override {
    if (display_ != EGL_NO_DISPLAY) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      if (ctx_) eglDestroyContext(display_, ctx_);
      eglTerminate(display_);
    }
  }

 private:
  bool try_display(EGLDisplay d, std::string& tried, const std::string& what) {
    tried += (tried.empty() ? "" : ", ") + what;
    EGLint major = 0, minor = 0;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) return false;
    const char* ext = eglQueryString(d, EGL_EXTENSIONS);
    if (!has_extension(ext, "EGL_KHR_surfaceless_context") || !eglBindAPI(EGL_OPENGL_API)) {
      eglTerminate(d);
      return false;
    }
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!has_extension(ext, "EGL_KHR_no_config_context")) {
      const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                             EGL_PBUFFER_BIT, EGL_NONE};
      EGLint n = 0;
      if (!eglChooseConfig(d, want, &config, 1, &n) || n < 1) {
        eglTerminate(d);
        return false;
      }
    }
    const EGLint attribs[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, attribs);
    if (c == EGL_NO_CONTEXT || !eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
      if (c != EGL_NO_CONTEXT) eglDestroyContext(d, c);
      eglTerminate(d);
      return false;
    }
    display_ = d;
    ctx_ = c;
    return true;
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};
#endif

}  // namespace

std::unique_ptr<GlContext> make_osmesa_context(const std::string& driver) {
  return std::make_unique<OsmesaContext>(driver);
}

std::unique_ptr<GlContext> make_egl_context() {
#ifdef LFM_HAVE_EGL
  return std::make_unique<EglContext>();
#else
  throw std::runtime_error("this build has no EGL (pkg-config egl was not found)");
#endif
}

}  // namespace lfm::gl
