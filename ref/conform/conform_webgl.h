// `lfm conform run --driver webgl`: the kit rendered by the WebGL2 viewer (`lfm view`,
// conform/viewer.h) in headless Chromium (conform/viewer_browser.h), a second, independent
// GPU-style implementation that shares no code with raster/. Per case of the selection: the
// viewer page of KIT/cases/CASE/bundle (written into a temporary folder), one page load that
// draws and reads back every selected camera of the case, ACTUAL/CASE/CAMERA.png. The page's
// deliberately broken variants (viewer_browser.h viewer_variants) render a broken viewer.
#pragma once

#include "ref/conform/conform_run.h"
#include "ref/conform/viewer_browser.h"

#include <string>

namespace lfm {

struct KitWebglRun {
  KitRunResult run;
  WebglInfo webgl;  // the backend Chromium used (the last page load's)
};

// Throws std::invalid_argument for a variant the page does not implement or a fault (the
// page does not take the draw list), std::runtime_error when Chromium or the page fails.
KitWebglRun run_kit_webgl(const Kit& kit, const KitRunOptions& options, const std::string& variant);

}  // namespace lfm
