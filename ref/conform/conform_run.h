// `lfm conform run`: renders every test of a kit (conform/conform_kit.h) with an implementation
// of this project into ACTUAL/CASE/CAMERA.png (default KIT/actual), so that `lfm conform
// check` can judge it: our rasterizer under a profile (driver `reference`), or OpenGL through
// the GL worker (ref/cli/conform.cpp: llvmpipe, softpipe, egl). Either may be broken on
// purpose, to show that the kit catches it: a renderer fault (render.h RenderFault, the same
// list as `lfm render --fault`) or a variant: a plausible departure from the spec whose cost
// the spec states (ref/conform/SPEC.md). Draw-list variants change what every
// driver is given; GL variants change the GL state of the worker (gl_render.h GlVariant).
#pragma once

#include "raster/draw_list.h"
#include "ref/base/image_io.h"
#include "ref/render/render.h"
#include "ref/conform/conform_expect.h"
#include "ref/conform/conform_kit.h"

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

enum class KitVariant : std::uint8_t {
  none,
  float_matrices,       // positions through float modelview and projection matrices (GL's path)
  double_matrix,        // positions through one premultiplied double 4x4 matrix, rounded once
  float_view_coords,    // view-map coordinates computed in float instead of double
  depth_pass_no_color,  // the depth pre-pass leaves colour alone (as with glColorMask off)
  window_framebuffer,   // GL only: drawn into the window-system framebuffer, not an FBO
  rgb_scale_on_unit0,   // GL only: GL_RGB_SCALE on texture unit 0 instead of unit 1
  half_float_target,    // GL only: an RGBA16F colour renderbuffer instead of RGBA8
};
std::string_view to_string(KitVariant v);  // "none", "float-matrices", ...
KitVariant parse_variant(std::string_view s);  // throws std::invalid_argument listing the names
const std::vector<KitVariant>& all_variants();  // every variant but none
bool variant_needs_gl(KitVariant v);  // window_framebuffer, rgb_scale_on_unit0, half_float_target

// The draw list an implementation under test renders for a test: render.h build_draw_list
// (with `fault`), changed by a draw-list variant (GL variants leave it as it is).
raster::DrawList kit_draw_list(const Bundle& bundle, const CameraView& camera, RenderFault fault,
                               KitVariant variant);

// Renders one draw list to an 8-bit RGB image, row 0 = top.
using KitRenderer = std::function<ImageU8(const raster::DrawList&)>;

struct KitRunOptions {
  std::filesystem::path actual;  // empty: KIT/actual
  std::string cases;             // select_tests filter; empty: all
  KitShard shard;                // the tests of this shard of the selection (conform_expect.h)
  RenderFault fault = RenderFault::none;
  KitVariant variant = KitVariant::none;
  bool progress = false;         // one line per test on stderr
};

struct KitRunResult {
  std::size_t images = 0;
  std::vector<std::string> skipped;  // tests the fault cannot apply to ("CASE/CAMERA: why")
  double seconds = 0;
};

// Renders the selected tests with `render` into ACTUAL/CASE/CAMERA.png (each written under a
// temporary name and renamed; other files of ACTUAL are left alone). A test whose bundle the
// fault cannot apply to (render.h build_draw_list's std::invalid_argument, e.g. no second term)
// is skipped and listed, and its old image removed, so that check reports it missing.
KitRunResult run_kit(const Kit& kit, const KitRunOptions& options, const KitRenderer& render);

// The reference renderer: raster/ under `profile` (threads 0: all cores).
KitRenderer reference_renderer(const raster::Profile& profile, int threads = 0);

}  // namespace lfm
