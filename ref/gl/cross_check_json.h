// `lfm glcheck --json`: the cross-check's results as one JSON object (ref/gl/README.md lists
// every field): a random-scene run (cross_check.h) or a run over draw-list files
// (draw_file_check.h), and an exported scene.
#pragma once

#include "ref/gl/cross_check.h"
#include "ref/gl/draw_file_check.h"
#include "ref/gl/gl_render.h"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfm::gl {

// What was compared: the --driver name, the raster profile as given and the executor.
struct CrossCheckContext {
  std::string driver, profile, executor;
  std::string target = "rgba8";  // the GL colour buffer: rgba8, or rgba16f for a half_float profile
};

// The comparison figures shared by every report: scenes, pixels, identical(_fraction),
// max_diff, coverage_mismatch, writes_mismatch, histogram, p99, p999.
nlohmann::json totals_json(const SuiteComparison& totals);
// {"index", "description", "pixels", "differing", "max_diff", "coverage_mismatch",
// "writes_mismatch", "first": {...} when there is a first differing pixel}.
nlohmann::json failure_json(const SceneFailure& failure);

// The random-scene report: totals, context (driver, renderer, gl_version, platform, profile,
// executor), seed, first, min_identical, pass, failing_scenes, failures.
nlohmann::json cross_check_json(const CrossCheckContext& context, const GlSession& session,
                                const CrossCheckOptions& options, const CrossCheckReport& report,
                                double min_identical, bool pass);

// The --draws report: totals over all files, context, "mode": "draws", pass, failures (each
// with its "file"), and "files": per file its figures, pass, failures and gl_image.
nlohmann::json draw_files_json(const CrossCheckContext& context, const GlSession& session,
                               const std::vector<DrawFileCheck>& checks);

// {"scene", "seed", "description", "file"}.
nlohmann::json exported_scene_json(const ExportedScene& scene);

}  // namespace lfm::gl
