// The cross-check loop behind `lfm glcheck` and tests/raster_gl_check_test.cpp: random scenes through
// raster::execute under a profile and through a GL driver, compared pixel by pixel.
#pragma once

#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/gl/compare.h"
#include "ref/gl/gl_render.h"
#include "ref/gl/random_scenes.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace lfm::gl {

struct CrossCheckOptions {
  std::uint64_t seed = 1;
  int first = 0;   // first scene index
  int count = 40;  // scenes first .. first + count - 1
  bool bc1 = false;  // make_random_bc1_scene's scenes instead of make_random_scene's
  raster::ExecuteOptions execute;
  GlVariant variant;  // how the GL side is set up (half_float_target for a half_float profile)
  std::string diff_dir;  // when set: diff_dir/scene_NNNN/{ours,gl,diff}.png per failing scene
  std::function<void(int done, int total)> progress;  // optional
};

struct SceneFailure {
  int index = 0;
  std::string description;
  ImageComparison comparison;
};

struct CrossCheckReport {
  SuiteComparison totals;
  // Scenes with any non-identical covered pixel or any writes mismatch.
  std::vector<SceneFailure> failures;
};

CrossCheckReport cross_check(GlSession& session, const raster::Profile& profile,
                             const CrossCheckOptions& options);

// DIR/{ours,gl,diff}.png for a frame that differs (compare.h write_png_rgb, diff_mask);
// creates DIR. Throws std::runtime_error naming the folder or file.
void write_diff_images(const std::filesystem::path& dir, const raster::Framebuffer& ours,
                       const GlImage& gl);

// The profile a driver is compared with when none is named (`lfm glcheck` without
// --profile): the Mesa driver's own (llvmpipe, softpipe; an EGL context is matched by its
// GL_RENDERER), else "exact" (a GPU: no profile reproduces it, the figures say how far it is).
std::string default_profile_for(const GlSession& session);

}  // namespace lfm::gl
