// `lfm demo` (what `./build.sh demo` runs): a case end to end. The emulated scanner captures it
// into OUT/capture, every stage runs up to a bundle (OUT/bundle), and the bundle is rendered
// at the case's held-out render cameras (never captured) with the exact profile, each beside
// its ground truth (OUT/NAME.png, OUT/NAME.truth.png) with the PSNR over the object
// (eval.h's rule). The case is read before OUT is created, and an OUT this run created is
// removed again when the run fails, so a failed demo leaves no empty or partial folder.
#pragma once

#include "ref/pipeline/pipeline.h"

#include <filesystem>
#include <functional>
#include <string>

namespace lfm {

struct DemoOptions {
  std::string case_file = "cases/bunny.json";
  std::filesystem::path out = "out";
  std::string method = kProcessMethod;  // the pipeline's defaults (ref/pipeline/pipeline.h)
  int rank = kProcessRank;
  int threads = 1;
  bool progress = false;
};

struct DemoCaptured {  // after capture and resampling
  std::size_t views = 0, triangles = 0;
  std::filesystem::path capture_dir;
  double capture_s = 0, resample_s = 0;  // resample_s: visibility and resampling
};
struct DemoBundled {  // after factorization, tiling and writing the bundle
  std::filesystem::path bundle_dir;
  double factor_s = 0;  // factorization and tiling
  double factor_rel_error = 0;
};
struct DemoFrame {  // one held-out camera rendered
  std::string camera;
  std::filesystem::path image, truth;
  double psnr_db = 0;
};

// What the demo reports as it goes (each may be empty).
struct DemoSteps {
  std::function<void()> started;  // the case was read; nothing written yet
  std::function<void(const DemoCaptured&)> captured;
  std::function<void(const DemoBundled&)> bundled;
  std::function<void(const DemoFrame&)> rendered;
};

// Throws naming the case file when it does not exist or is not a case (nothing is created).
void run_demo(const DemoOptions& options, const DemoSteps& steps);

}  // namespace lfm
