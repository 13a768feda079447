// lfm_gl_worker: holds one GL context and renders the draw lists a GlSession sends it on
// stdin (a Unix socket). Started by ref/gl/gl_render.cpp, never by hand:
//   lfm_gl_worker osmesa llvmpipe|softpipe     (GALLIUM_DRIVER set by the parent)
//   lfm_gl_worker egl
// It exits when the socket closes.
#include "ref/gl/gl_wire.h"
#include "ref/gl/worker/gl_context.h"
#include "ref/gl/worker/gl_draw.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

namespace {

using lfm::gl::wire::MessageType;
constexpr int kChannel = STDIN_FILENO;
// render_variant flags (gl_render.h GlVariant::flags).
constexpr std::uint32_t kWindowFramebuffer = 1, kRgbScaleOnUnit0 = 2, kHalfFloatTarget = 4;

void send_error(const std::string& message) {
  lfm::gl::wire::Writer w;
  w.put_string(message);
  lfm::gl::wire::send_message(kChannel, MessageType::error, w.bytes());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace lfm::gl;
  const std::string mode = argc > 1 ? argv[1] : "";
  std::unique_ptr<GlContext> context;
  try {
    if (mode == "osmesa" && argc > 2)
      context = make_osmesa_context(argv[2]);
    else if (mode == "egl")
      context = make_egl_context();
    else
      throw std::runtime_error("usage: lfm_gl_worker osmesa DRIVER | egl (started by lfm_gl)");
  } catch (const std::exception& e) {
    send_error(e.what());
    return 1;
  }
  const GlFunctions& gl = context->functions();
  {
    wire::Writer w;
    w.put_string(reinterpret_cast<const char*>(gl.GetString(GL_RENDERER)));
    w.put_string(reinterpret_cast<const char*>(gl.GetString(GL_VERSION)));
    w.put_string(context->platform());
    w.put<std::uint8_t>(has_s3tc(gl) ? 1 : 0);
    if (!wire::send_message(kChannel, MessageType::hello, w.bytes())) return 1;
  }

  MessageType type{};
  std::vector<std::uint8_t> payload;
  try {
    while (wire::receive_message(kChannel, type, payload)) {
      wire::Writer w;
      MessageType answer = MessageType::error;
      try {
        wire::Reader r(payload);
        if (type == MessageType::render || type == MessageType::render_variant) {
          const std::uint32_t flags = type == MessageType::render ? 0 : r.get<std::uint32_t>();
          const lfm::raster::DrawList list = wire::get_draw_list(r);
          const bool window = (flags & kWindowFramebuffer) != 0;
          const bool half = (flags & kHalfFloatTarget) != 0;
          if (window && half) throw std::runtime_error("a half-float target needs a framebuffer object");
          if (window) context->use_window(list.width, list.height);
          PreparedList prepared(gl, list, window, (flags & kRgbScaleOnUnit0) != 0, half);
          prepared.draw_frame();
          const ReadBack image = prepared.read_back();
          w.put<std::int32_t>(image.width);
          w.put<std::int32_t>(image.height);
          w.put_vector(image.color);
          w.put_vector(image.writes);
          answer = MessageType::image;
        } else if (type == MessageType::time) {
          const int frames = r.get<std::int32_t>();
          const lfm::raster::DrawList list = wire::get_draw_list(r);
          PreparedList prepared(gl, list);
          // The first frame compiles llvmpipe's shaders and touches every buffer: untimed.
          prepared.draw_frame();
          gl.Finish();
          std::vector<double> seconds;
          for (int f = 0; f < frames; ++f) {
            const auto start = std::chrono::steady_clock::now();
            prepared.draw_frame();
            gl.Finish();
            seconds.push_back(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
          }
          w.put_vector(seconds);
          answer = MessageType::times;
        } else {
          throw std::runtime_error("unknown request " +
                                   std::to_string(static_cast<std::uint32_t>(type)));
        }
      } catch (const std::exception& e) {
        w = wire::Writer{};
        w.put_string(e.what());
        answer = MessageType::error;
      }
      if (!wire::send_message(kChannel, answer, w.bytes())) return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm_gl_worker: %s\n", e.what());
    return 1;
  }
  return 0;
}
