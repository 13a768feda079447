// lfm eval on the cube case: every requested run is scored against ground truth at the
// held-out camera, and the seam measurement tells the two partitions apart.
#include "ref/tools/eval.h"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

TEST_CASE("eval scores every method and rank at held-out cameras, and the triangle-centred "
          "partition shows seams the vertex-centred one does not") {
  lfm::EvalOptions o;
  o.methods = {"svd", "nmf"};
  o.ranks = {1, 2};
  o.threads = 2;
  const lfm::EvalReport r = lfm::evaluate_case(std::string(LFM_SOURCE_DIR) + "/cases/cube.json", o);
  REQUIRE(r.cameras.size() == 1);
  // 2 methods x 2 ranks vertex-centred, then the triangle-centred seam runs of the first method.
  REQUIRE(r.runs.size() == 6);
  for (const lfm::EvalRun& run : r.runs) {
    CAPTURE(run.method);
    CAPTURE(run.rank);
    CHECK(std::isfinite(run.psnr_db));
    // The cube's held-out view is reproduced to well above noise (measured 20-24 dB; the
    // silhouette's anti-aliasing in the truth bounds it).
    CHECK(run.psnr_db > 18);
    CHECK(run.psnr_db < 60);
    // The 8-bit atlases cost less than 0.5 dB against the float ideal.
    CHECK(std::abs(run.psnr_db - run.psnr_float_db) < 0.5);
    REQUIRE(run.cameras.size() == 1);
    CHECK(run.cameras[0].counted_pixels > 500);
  }
  // A larger rank never scores worse on the same partition (svd: Eckart-Young per matrix).
  CHECK(r.runs[1].psnr_db >= r.runs[0].psnr_db - 0.05);
  REQUIRE(r.seams.size() == 4);  // vertex-centred K=1,2; triangle-centred K=1,2
  for (int k = 0; k < 2; ++k) {
    const lfm::SeamStats& v = r.seams[k];
    const lfm::SeamStats& t = r.seams[2 + k];
    CHECK(v.partition == "vertex-centred");
    CHECK(t.partition == "triangle-centred");
    CHECK(v.seam_pairs == t.seam_pairs);
    // Across shared edges the triangle-centred jumps are further from the truth's than inside
    // triangles, and further than the vertex-centred ones (measured 15.5 vs 10.9 at K = 1).
    CHECK(t.seam_rmse > t.interior_rmse);
    CHECK(t.seam_rmse > 1.2 * v.seam_rmse);
  }
}
