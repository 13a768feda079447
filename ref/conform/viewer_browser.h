// The `lfm view` page (viewer.h) run in headless Chromium: how `lfm conform run --driver webgl`
// and the tests drive the WebGL2 viewer as an implementation under test. One place for the
// command line that works here (../shared/FACTS.md "Headless Chromium": the Debian package
// runs headless as root with these flags; without the background-networking ones it keeps
// trying to reach the closed network). A page load renders a list of cameras, and the page
// hands every framebuffer back through the DOM (`--dump-dom`): `#frame-I` "W H BASE64", the RGBA
// bytes of camera I, bottom row first (glReadPixels order); `#webgl` what the browser's WebGL
// says it is (renderer, version, SUBPIXEL_BITS, depth bits); `#status` "done" or "error: ...".
//
// Does not implement: other browsers, a persistent browser (each call starts Chromium afresh).
#pragma once

#include "ref/base/image_io.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// Longest one page load may take (Chromium is killed after it): the bunny's five kit cameras
// take about 20 s on 2 loaded cores; this leaves a wide margin.
inline constexpr int kChromiumSeconds = 600;
// Virtual time Chromium grants the page's scripts before dumping the DOM (--virtual-time-budget,
// milliseconds): the page's work is synchronous once its atlases decoded, so this only bounds
// the image decoding.
inline constexpr int kChromiumVirtualTimeMs = 60000;

bool chromium_available();  // `chromium` is on PATH (Debian package `chromium`)

// "chromium --headless ... ARGS [URL]" with a fresh profile folder (removed afterwards), killed
// after `seconds`; returns stdout (the DOM with --dump-dom), the exit status in *rc.
std::string run_chromium(const std::string& args, const std::string& url = "", int* rc = nullptr,
                         int seconds = kChromiumSeconds);

// The text of the first element with id="ID" in a dumped DOM ("" when absent).
std::string dom_element_text(const std::string& dom, const std::string& id);

// What the browser's WebGL2 context reports (the page's #webgl).
struct WebglInfo {
  std::string renderer;  // WEBGL_debug_renderer_info UNMASKED_RENDERER_WEBGL, else RENDERER
  std::string vendor;    // UNMASKED_VENDOR_WEBGL, else VENDOR
  std::string version;   // VERSION
  int subpixel_bits = 0; // SUBPIXEL_BITS: the rasterizer's vertex snapping precision
  int depth_bits = 0;    // FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE of the page's framebuffer object
  bool s3tc = false;     // whether the browser offers WEBGL_compressed_texture_s3tc
  // How the page uploaded BC1 atlases: "WEBGL_compressed_texture_s3tc", "decoded by the page"
  // (viewer.h), or "none" (the bundle has none).
  std::string bc1 = "none";
};
nlohmann::json webgl_info_json(const WebglInfo& info);

// The deliberately broken variants the page implements (`?variant=`), for checking checkers:
// rgb-scale-on-unit0 (RGB_SCALE on the surface texel, clamped there, before the product),
// drop-subtract (the reverse-subtract passes left out), mirror-view-map (view-map x mirrored),
// one-view-resolution (every owner read at view_maps.resolution: per-owner N ignored); and
// half-float-target, a departure that is not a mistake (an RGBA16F colour buffer, read back
// as floats rounded to 8 bits once: for conform check --profile wide); bc1-s3tc-upload, not
// a mistake either (BC1 atlases uploaded with compressedTexImage2D through
// WEBGL_compressed_texture_s3tc, decoded by the browser: viewer.h says what that measures).
const std::vector<std::string>& viewer_variants();

struct ViewerRenderOptions {
  std::string variant;  // "" or one of viewer_variants()
  std::string keys;     // key presses replayed after choosing each camera (W S A D = -)
};

struct ViewerRender {
  WebglInfo webgl;
  std::vector<ImageU8> frames;  // one per camera asked for, 8-bit RGB, row 0 = top
};

// Opens PAGE (viewer.h write_viewer's index.html) and renders `cameras`: names of the bundle's
// cameras, or camera objects in the manifest's camera fields (the page's `?cameras=`, a JSON
// array of both). Throws std::runtime_error naming the page when Chromium fails, the page
// reports an error, or a frame does not come back whole.
ViewerRender render_viewer(const std::filesystem::path& page, const std::vector<nlohmann::json>& cameras,
                           const ViewerRenderOptions& options = {});

}  // namespace lfm
