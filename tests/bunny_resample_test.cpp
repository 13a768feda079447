// Issue 4's "must show" on the real case: the bunny resamples completely and CheckResampling
// passes, with the diagnostics saying how many vertices fell back and why. View maps 16 x 16
// (the pipeline's default, ref/pipeline/pipeline.h) keep the checker's recomputation of every matrix
// entry (about 1.6 billion) within a test's time; `lfm resample` + `lfm check` at N = 32 is
// the README's measured command.
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/check.h"
#include "ref/resampling/resample_io.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

TEST_CASE("bunny: every triangle resampled, every vertex on a Delaunay view map or listed with "
          "its fallback, and CheckResampling passes") {
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("lfm-bunny-resample-test-" + std::to_string(::getpid()));
  lfm::ResampleOptions o;
  o.view_resolution = 16;
  o.threads = 2;
  lfm::StageTimes times;
  const lfm::PipelineInput in =
      lfm::read_input(std::string(LFM_SOURCE_DIR) + "/cases/bunny.json", tmp / "capture", 2, false, &times);
  lfm::ResampledLightField lf = lfm::resample_input(in, o, &times);
  fs::remove_all(tmp);
  const lfm::ResampleDiagnostics& d = lf.diag;
  CHECK(d.triangles == 3674);
  CHECK(d.triangles_unseen == 0);
  int maps = 0;
  for (int c : d.fallback_counts) maps += c;
  CHECK(maps == d.vertices);
  // The diagnostics name every fallback owner (none expected on a 300-camera sphere rig).
  const nlohmann::json diag = nlohmann::json::parse(lfm::diagnostics_json(lf, false));
  REQUIRE(diag.contains("fallback_owners"));
  CHECK(diag["fallback_owners"].size() == static_cast<std::size_t>(d.vertices - d.fallbacks(lfm::ViewMapFallback::delaunay)));
  std::printf("bunny: %d triangles, %d vertices: %d delaunay, %d single_view, %d two_views, "
              "%d collinear, %d no_views\n",
              d.triangles, d.vertices, d.fallbacks(lfm::ViewMapFallback::delaunay),
              d.fallbacks(lfm::ViewMapFallback::single_view), d.fallbacks(lfm::ViewMapFallback::two_views),
              d.fallbacks(lfm::ViewMapFallback::collinear), d.fallbacks(lfm::ViewMapFallback::no_views));
  lfm::CheckOptions co;
  co.threads = 2;
  const lfm::CheckReport r = lfm::check_light_field(lf, co);
  std::printf("%s\n", r.summary().c_str());
  CHECK(r.ok);
  CHECK(r.failure_count == 0);
  CHECK(r.textures_checked == 3674);
  CHECK(r.matrices_checked == static_cast<std::size_t>(d.vertices));
}
