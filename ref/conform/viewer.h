// `lfm view`: the bundle viewer as a web page. The original project's viewer drew bundles on
// the GPU and let the user turn the model (WSAD) and zoom (=/-); this one is a self-contained
// page (no network, no external scripts) that renders a bundle with WebGL2 exactly as a
// fixed-function GPU implementation would: per frame, clip positions and view-map coordinates
// computed in double from the manifest (ref/render/README.md), a depth pre-pass, then
// every term pass of the plan as the MODULATE product of a surface atlas and a view atlas with
// RGB_SCALE, blended with ONE/ONE ADD or REVERSE_SUBTRACT into an RGBA8 framebuffer object with
// depth EQUAL. It shares no code with raster/: it is a second, independent implementation that
// the reference checks (tests/viewer_test.cpp runs it in headless Chromium and compares its
// pixels with `lfm verify`'s auto tolerance).
//
// The folder written: index.html (the page and its script) and bundle.js (the manifest as a
// JavaScript object and every atlas PNG as a data: URL; data URLs keep WebGL's same-origin
// rule satisfied when the page is opened from the file system).
//
// URL parameters: `?camera=NAME` selects a named camera of the bundle; `?view=JSON` gives a
// camera with the manifest's camera fields (width, height, fx, fy, cx, cy, skew, rotation,
// translation); `&keys=wwd=` replays key presses first; `&readback=1` writes the framebuffer's pixels (glReadPixels order: bottom row
// first, RGBA) base64-encoded into the element #pixels and the WebGL renderer string into
// #renderer, then sets #status to "done" (or "error: ..."), so that a test reads them with
// `chromium --headless --dump-dom`.
//
// BC1 atlases (a compressed bundle, ref/bundle/compress.h) travel as their KTX files. The page
// decodes the blocks itself by the EXT spec's formula (ref/conform/SPEC.md, version 3) and
// uploads RGB8 texels, in any browser; with `&variant=bc1-s3tc-upload` it uploads the blocks
// with compressedTexImage2D through WEBGL_compressed_texture_s3tc (headless Chromium has it)
// and the browser decodes them. Measured on the kit's compressed cases: the page's decode
// passes `conform check --profile exact`; SwiftShader's decode (integer thirds of
// bit-replicated endpoints) raises the mean difference to 1.03-1.19 LSB on four of the six
// tests, over the exact rule's 1.0. The #webgl JSON says which ran ("bc1":
// "WEBGL_compressed_texture_s3tc", "decoded by the page" or "none"; "s3tc": whether the
// extension exists).
//
// VQ atlases are decoded by lfm view, with the bundle reader's decode (read_bundle, as lfm
// render reads them): a vq atlas travels as a PNG of its texels, a vq+bc1 atlas as a KTX file
// of its assembled BC1 blocks, which the page then takes as any BC1 atlas; a quant atlas is a
// PNG file already. The page tells a KTX atlas from a PNG one by its data URL's media type.
//
// Does not implement: mipmapping, the float atlases.
#pragma once

#include "raster/atomic_file.h"

#include <filesystem>
#include <string>

namespace lfm {

struct ViewerStats {
  std::size_t bytes = 0;  // bundle.js + index.html
  int atlases = 0;
};

// The output rule of a view page's folder (raster/atomic_file.h): it carries the marker.
const OutputFolderRule& viewer_folder_rule();

// Writes the viewer for the bundle folder `bundle` into `out` (created, or replaced whole when
// it is empty or an earlier view page: viewer_folder_rule). The bundle is read by bundle.h
// read_bundle, so the page holds only what lfm render accepts; throws naming the file and the
// field otherwise.
ViewerStats write_viewer(const std::filesystem::path& bundle, const std::filesystem::path& out);

// The page itself (viewer_page.cpp): HTML, CSS and the WebGL2 renderer in JavaScript.
const std::string& viewer_page_html();

}  // namespace lfm
