// lfm eval on the cube case: every requested run is scored against ground truth at the
// held-out camera, and the seam measurement tells the two partitions apart.
#include "ref/studies/eval.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>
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

TEST_CASE("region masks: the interior is the pixels whose 5x5 neighbourhood both images cover, "
          "the band the rest of the object's pixels") {
  const int W = 14, H = 12;
  std::vector<std::int32_t> ours(W * H, -1);
  std::vector<std::uint8_t> covered(W * H, 0), centre(W * H, 0);
  // Ours: the square x, y in [2, 9]; the truth's centres: the same but pixel (4, 4); the truth's
  // samples: one more column (x = 10).
  for (int y = 2; y <= 9; ++y)
    for (int x = 2; x <= 10; ++x) {
      if (x <= 9) ours[y * W + x] = 0;
      if (x <= 9 && !(x == 4 && y == 4)) centre[y * W + x] = 1;
      covered[y * W + x] = 1;
    }
  const lfm::RegionMasks m = lfm::region_masks(ours, covered, centre, W, H);
  int all = 0, interior = 0, band = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::uint8_t b = m.bits[y * W + x];
      all += (b & 1) != 0;
      interior += (b & 2) != 0;
      band += (b & 4) != 0;
      CHECK(((b & 2) != 0) + ((b & 4) != 0) == ((b & 1) != 0));  // interior and band split all
      // Interior exactly where the 5x5 around the pixel lies in [2, 9]^2 and avoids (4, 4).
      const bool expect = x >= 4 && x <= 7 && y >= 4 && y <= 7 && (std::abs(x - 4) > 2 || std::abs(y - 4) > 2);
      CHECK(((b & 2) != 0) == expect);
    }
  CHECK(all == 8 * 9);       // ours or any truth sample
  CHECK(interior == 7);      // x = 7 or y = 7 in [4, 7]^2: the 5x5 misses (4, 4)
  CHECK(band == all - 7);

  // Highlights: the brightest 2% (rounded up) of the interior pixels over every camera.
  std::vector<std::int32_t> big(20 * 20, 0);
  std::vector<std::uint8_t> full(20 * 20, 1);
  std::vector<lfm::RegionMasks> ms = {lfm::region_masks(big, full, full, 20, 20),
                                      lfm::region_masks(big, full, full, 20, 20)};
  lfm::ImageU8 a{20, 20, 3, std::vector<std::uint8_t>(20 * 20 * 3, 100)};
  lfm::ImageU8 b = a;
  a.pixels[(5 * 20 + 5) * 3 + 1] = 250;  // one bright pixel in camera 0 (green: luma weight 0.7152)
  for (int i = 0; i < 3; ++i) b.pixels[(8 * 20 + 9) * 3 + i] = 200;  // one in camera 1
  lfm::mark_highlights(ms, {&a, &b});
  int hl[2] = {0, 0};
  for (int k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < ms[k].bits.size(); ++i) hl[k] += (ms[k].bits[i] & 8) != 0;
  // 2 x 16 x 16 interior pixels -> ceil(10.24) = 11 highlights: the two bright ones, then ties
  // broken by camera and pixel index (camera 0 first).
  CHECK(hl[0] + hl[1] == 11);
  CHECK((ms[0].bits[5 * 20 + 5] & 8) != 0);
  CHECK((ms[1].bits[8 * 20 + 9] & 8) != 0);
  CHECK(hl[0] == 10);
}

TEST_CASE("the error budget: the stage costs add up, the rows are the runs' figures, and the "
          "ceiling is the limit of the factorization") {
  lfm::EvalOptions o;
  o.methods = {"svd"};
  o.ranks = {1, 3};
  o.seams = false;
  o.threads = 2;
  o.captured = 2;
  const lfm::EvalReport r = lfm::evaluate_case(std::string(LFM_SOURCE_DIR) + "/cases/cube.json", o);
  REQUIRE(r.runs.size() == 2);
  REQUIRE(r.captured_cameras.size() == 2);
  for (const lfm::EvalRun& run : r.runs) {
    CAPTURE(run.rank);
    const std::vector<lfm::BudgetRow> rows = lfm::eval_budget(r, run, "exact");
    REQUIRE(rows.size() == 5);
    CHECK(rows[0].stage == "photographs");
    CHECK(rows[4].stage == "rasterization");
    for (int k = 0; k < lfm::kRegionCount; ++k) {
      CAPTURE(k);
      double sum = 0;
      for (std::size_t i = 1; i < rows.size(); ++i) sum += rows[i].cost_db[k];
      CHECK(sum == doctest::Approx(rows[0].psnr.db[k] - rows[4].psnr.db[k]).epsilon(1e-12));
      CHECK(rows[0].psnr.db[k] == r.photographs.db[k]);
      CHECK(rows[1].psnr.db[k] == r.ceiling.db[k]);
      CHECK(rows[2].psnr.db[k] == run.float_like.db[k]);
      CHECK(rows[3].psnr.db[k] == run.atlas8_like.db[k]);
      CHECK(rows[4].psnr.db[k] == run.like.db[k]);
      CHECK(std::isfinite(rows[4].psnr.db[k]));
    }
    // The regions partition the object's pixels; highlights are 2% of the interior.
    const auto& px = run.like.pixels;
    CHECK(px[1] + px[2] == px[0]);
    CHECK(px[3] == static_cast<long long>(std::ceil(0.02 * static_cast<double>(px[1]))));
    CHECK(px[1] > 300);
    CHECK(run.captured.pixels[0] > 500);
    CHECK(run.captured[lfm::Region::all] > 15);
  }
  // K = 1 loses to the ceiling; at K = 3 the cube's matrices (rank <= 3) are reproduced
  // exactly, and the factorized render is the ceiling (render_light_field is what the
  // factorization converges to, not another rendering).
  CHECK(r.runs[0].factor_rel_error > 0.01);
  CHECK(r.runs[1].factor_rel_error < 1e-4);
  for (int k = 0; k < lfm::kRegionCount; ++k) {
    CAPTURE(k);
    CHECK(r.ceiling.db[k] >= r.runs[0].float_like.db[k] - 0.005);
    CHECK(r.runs[1].float_like.db[k] == doctest::Approx(r.ceiling.db[k]).epsilon(1e-3));
  }
  CHECK(r.ceiling[lfm::Region::interior] > r.runs[0].float_like[lfm::Region::interior]);
}

TEST_CASE("eval --triangle-centred: the runs, the ceiling and the budget on the other partition, "
          "the seams against the vertex-centred one") {
  lfm::EvalOptions o;
  o.settings = {{"svd", 1}, {"svd", 3}};
  o.threads = 2;
  o.captured = 0;
  o.partition = lfm::Partition::triangle_centred;
  int bundles = 0, hooks = 0;
  o.on_bundle = [&](const lfm::Bundle& b, const lfm::StageTimes&) {
    CHECK(b.partition == "triangle-centred");
    ++bundles;
  };
  double hook_interior = 0;
  o.after_runs = [&](const lfm::EvalContext& cx) {
    ++hooks;
    CHECK(cx.lf.partition == lfm::Partition::triangle_centred);
    // The scorer gives the runs' own figures for a bundle of the same setting.
    lfm::ProcessOptions po = cx.options;
    po.factor.method = lfm::factor::parse_method("svd");
    po.factor.rank = 3;
    const lfm::EvalScore s = cx.score(lfm::bundle_light_field(cx.lf, cx.in, po));
    hook_interior = s.like[lfm::Region::interior];
    CHECK(s.fragments_per_frame > 0);
  };
  const lfm::EvalReport r = lfm::evaluate_case(std::string(LFM_SOURCE_DIR) + "/cases/cube.json", o);
  CHECK(r.partition == "triangle-centred");
  CHECK(bundles == 2);  // the main runs only, not the seam runs
  CHECK(hooks == 1);
  REQUIRE(r.runs.size() == 4);  // svd K=1, 3 triangle-centred, then the vertex-centred seam runs
  CHECK(r.runs[0].partition == "triangle-centred");
  CHECK(r.runs[2].partition == "vertex-centred");
  CHECK(hook_interior == r.runs[1].like[lfm::Region::interior]);
  CHECK(r.runs[1].fragments_per_frame > 0);
  CHECK(r.runs[2].fragments_per_frame == 0);  // measured on the main partition only
  REQUIRE(r.seams.size() == 4);
  CHECK(r.seams[0].partition == "triangle-centred");
  CHECK(r.seams[2].partition == "vertex-centred");
  // The cube: every triangle seen, so no unseen surface.
  CHECK(r.triangles_unseen == 0);
  CHECK(r.unseen_pixels == 0);
  CHECK(r.runs[1].unseen_db == lfm::kInfinitePsnr);
  // The budget is the triangle-centred runs'; the costliest stage is the row after the
  // photographs whose interior cost is the largest.
  const std::vector<lfm::BudgetRow> rows = lfm::eval_budget(r, r.runs[1], "exact");
  CHECK(rows[1].psnr.db == r.ceiling.db);
  CHECK(rows[4].psnr.db == r.runs[1].like.db);
  const lfm::BudgetRow& worst = lfm::costliest_stage(rows);
  const int in = static_cast<int>(lfm::Region::interior);
  for (std::size_t i = 1; i < rows.size(); ++i) CHECK(worst.cost_db[in] >= rows[i].cost_db[in]);
  CHECK(worst.stage != "photographs");
}

TEST_CASE("eval --ring-split: the cube's corners split after the visibility, the report counts "
          "them, and the bundles and ceiling are of the split mesh") {
  lfm::EvalOptions o;
  o.settings = {{"svd", 1}};
  o.threads = 2;
  o.captured = 0;
  o.seams = false;
  o.with_float = false;
  const std::string cube = std::string(LFM_SOURCE_DIR) + "/cases/cube.json";
  const lfm::EvalReport plain = lfm::evaluate_case(cube, o);
  CHECK(plain.ring_share == 0);
  CHECK(plain.ring_split.vertices_added == 0);
  o.ring_share = lfm::kRingShareFraction;
  std::size_t owners = 0;
  o.on_bundle = [&](const lfm::Bundle& b, const lfm::StageTimes&) { owners = b.frames.size(); };
  const lfm::EvalReport split = lfm::evaluate_case(cube, o);
  CHECK(split.ring_share == lfm::kRingShareFraction);
  // Each corner of the cube joins three faces at 90 degrees: the views that see all three are
  // under half of those that see one, so corners split.
  CHECK(split.ring_split.rings_poor > 0);
  CHECK(split.ring_split.vertices_added > 0);
  CHECK(split.vertices == plain.vertices + static_cast<int>(split.ring_split.vertices_added));
  CHECK(owners == static_cast<std::size_t>(split.vertices));  // one view map per vertex of the split mesh
  const nlohmann::json j = lfm::eval_report_json(split, o);
  CHECK(j.at("ring_split").at("vertices_added") == split.ring_split.vertices_added);
  CHECK(j.at("vertices") == split.vertices);
  REQUIRE(split.runs.size() == 1);
  CHECK(std::isfinite(split.runs[0].like[lfm::Region::interior]));
}
