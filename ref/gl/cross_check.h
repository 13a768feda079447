// The cross-check loop behind `lfm glcheck` and tests/raster_gl_check_test.cpp: random scenes through
// raster::execute under a profile and through a GL driver, compared pixel by pixel.
#pragma once

#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/gl/compare.h"
#include "ref/gl/gl_render.h"
#include "ref/gl/random_scenes.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lfm::gl {

struct CrossCheckOptions {
  std::uint64_t seed = 1;
  int first = 0;   // first scene index
  int count = 40;  // scenes first .. first + count - 1
  raster::ExecuteOptions execute;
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

}  // namespace lfm::gl
