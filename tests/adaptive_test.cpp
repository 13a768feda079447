// Adaptive rank (ref/factorization/adaptive_rank.h, the version-2 bundle of bundle.h): the
// rank rule, the exact truncation errors, the layout by rank, the pass plan over triangle
// subsets, and rendering: an adaptive bundle draws what a fixed-rank bundle with the dropped
// terms set to zero draws.
#include "ref/bundle/bundle.h"
#include "ref/bundle/tiling.h"
#include "ref/factorization/adaptive_rank.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "ref/studies/adapt.h"
#include "synthetic_light_field.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <set>

namespace {

namespace fs = std::filesystem;
using lfm::test::grid_field;

lfm::LightFieldFactors factor_with(const lfm::ResampledLightField& lf, lfm::factor::Method m, int rank,
                                   lfm::RankTarget target) {
  lfm::FactorLightFieldOptions fo;
  fo.factor.method = m;
  fo.factor.rank = rank;
  fo.factor.compute_bound = false;
  if (m == lfm::factor::Method::nmf) {
    fo.factor.tol = 1e-4;
    fo.factor.max_iter = 200;
  }
  fo.target = target;
  fo.threads = 2;
  return lfm::FactorLightField(lf, fo);
}

// The adaptive factors with every owner padded to K by zero columns: what a fixed-rank bundle
// of the same light field stores when the dropped terms are zero.
lfm::LightFieldFactors padded(lfm::LightFieldFactors f) {
  for (lfm::OwnerFactors& of : f.owners) {
    for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
      Eigen::MatrixXf s = Eigen::MatrixXf::Zero(of.surface[c].rows(), f.rank);
      Eigen::MatrixXf v = Eigen::MatrixXf::Zero(of.view[c].rows(), f.rank);
      s.leftCols(of.rank) = of.surface[c];
      v.leftCols(of.rank) = of.view[c];
      of.surface[c] = s;
      of.view[c] = v;
    }
    of.rank = f.rank;
  }
  f.target = {};
  return f;
}

double max_abs_diff(const lfm::Image& a, const lfm::Image& b) {
  REQUIRE(a.pixels.size() == b.pixels.size());
  double d = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) d = std::max(d, std::abs(double(a.pixels[i]) - b.pixels[i]));
  return d;
}

lfm::CameraView grid_camera() {
  return lfm::look_at_camera({1.4, 0.9, 3.5}, {1.5, 1.0, 0.0}, {0, 1, 0}, 50, 96, 80);
}

}  // namespace

TEST_CASE("truncation_errors: the residual of the first k terms, exactly, for random factors") {
  std::mt19937_64 g(17);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int trial = 0; trial < 20; ++trial) {
    const int rows = 3 + static_cast<int>(g() % 40), cols = 2 + static_cast<int>(g() % 30),
              K = 1 + static_cast<int>(g() % 5);
    Eigen::MatrixXf a(rows, cols), u(rows, K), v(cols, K);
    for (int i = 0; i < a.size(); ++i) a.data()[i] = n(g);
    for (int i = 0; i < u.size(); ++i) u.data()[i] = n(g);  // not orthogonal: the cross terms count
    for (int i = 0; i < v.size(); ++i) v.data()[i] = n(g);
    const std::vector<double> e = lfm::truncation_errors(a, u, v);
    REQUIRE(e.size() == static_cast<std::size_t>(K) + 1);
    for (int k = 0; k <= K; ++k) {
      const Eigen::MatrixXd r = a.cast<double>() - u.leftCols(k).cast<double>() * v.leftCols(k).cast<double>().transpose();
      CHECK(e[k] == doctest::Approx(r.norm()).epsilon(1e-9));
    }
  }
  // A factorization that reproduces the matrix has error 0 (clamped, never NaN).
  Eigen::MatrixXf u = Eigen::MatrixXf::Random(7, 2), v = Eigen::MatrixXf::Random(5, 2);
  const Eigen::MatrixXf a = u * v.transpose();
  const std::vector<double> e = lfm::truncation_errors(a, u, v);
  CHECK(e[2] < 1e-5 * e[0]);
  CHECK(std::isfinite(e[2]));
}

TEST_CASE("meets_target and choose_rank: the smallest k whose three channels together meet it") {
  const std::array<double, 3> norm{3, 4, 0};  // ||F||^2 = 25 over 3 x 100 entries
  const std::array<std::vector<double>, 3> errors{std::vector<double>{3, 1, 0.3, 0.1},
                                                  std::vector<double>{4, 1, 0.4, 0.1},
                                                  std::vector<double>{0, 0, 0, 0}};
  // Relative: k = 1 has sqrt(2) / 5 = 0.283, k = 2 has 0.5 / 5 = 0.1.
  CHECK(lfm::choose_rank(lfm::rank_target_error(0.3), errors, norm, 100) == 1);
  CHECK(lfm::choose_rank(lfm::rank_target_error(0.28), errors, norm, 100) == 2);
  CHECK(lfm::choose_rank(lfm::rank_target_error(0.1), errors, norm, 100) == 2);  // equality meets
  CHECK(lfm::choose_rank(lfm::rank_target_error(0.01), errors, norm, 100) == 3);  // the cap
  // PSNR: mse(k) = e^2 / 300: k = 0 25/300 (10.8 dB), k = 1 2/300 (21.76 dB), k = 2 0.25/300 (30.79 dB).
  CHECK(lfm::choose_rank(lfm::rank_target_psnr(10), errors, norm, 100) == 0);
  CHECK(lfm::choose_rank(lfm::rank_target_psnr(21.7), errors, norm, 100) == 1);
  CHECK(lfm::choose_rank(lfm::rank_target_psnr(21.8), errors, norm, 100) == 2);
  CHECK_FALSE(lfm::meets_target({}, {0, 0, 0}, norm, 100));  // kind none: never (K is kept)
  CHECK_THROWS_WITH(lfm::rank_target_error(1.5), doctest::Contains("--target-error"));
  CHECK_THROWS_WITH(lfm::rank_target_psnr(0), doctest::Contains("--target-psnr"));
  CHECK(lfm::to_string(lfm::rank_target_psnr(40)) == "psnr=40");
}

// The rule is "error <= target", and the boundary matters twice: an owner whose light field is
// all zero (error 0, norm 0) meets every relative target at rank 0 (with "<" it would get the
// most terms, each one zero, for nothing), and an error exactly at the target meets it. The
// numbers are exact in binary (0.5^2 * 4 = 1), so no rounding decides (issue 30's mutant 3).
TEST_CASE("the relative-error target at its boundary: an all-zero owner gets rank 0, an exact tie meets it") {
  const std::array<double, 3> zero{0, 0, 0};
  const std::array<std::vector<double>, 3> none{std::vector<double>(5, 0.0), std::vector<double>(5, 0.0),
                                                std::vector<double>(5, 0.0)};
  for (double e : {0.5, 0.02, 1e-9}) {
    CHECK(lfm::meets_target(lfm::rank_target_error(e), zero, zero, 100));
    CHECK(lfm::choose_rank(lfm::rank_target_error(e), none, zero, 100) == 0);
    CHECK_FALSE(lfm::is_capped(lfm::rank_target_error(e), 4, 4, zero, zero, 100));
  }
  CHECK(lfm::choose_rank(lfm::rank_target_psnr(60), none, zero, 100) == 0);  // mse 0 meets any PSNR
  CHECK(lfm::meets_target(lfm::rank_target_psnr(60), zero, zero, 0));  // no entries: met (not 0 / 0)
  // Exact tie: ||e||^2 = 1 = 0.5^2 * ||F||^2 (norms 2, 0, 0).
  const std::array<double, 3> norm{2, 0, 0};
  CHECK(lfm::meets_target(lfm::rank_target_error(0.5), {1, 0, 0}, norm, 100));
  CHECK_FALSE(lfm::meets_target(lfm::rank_target_error(0.5), {std::nextafter(1.0, 2.0), 0, 0}, norm, 100));
  const std::array<std::vector<double>, 3> tie{std::vector<double>{2, 1, 0.5}, std::vector<double>{0, 0, 0},
                                               std::vector<double>{0, 0, 0}};
  CHECK(lfm::choose_rank(lfm::rank_target_error(0.5), tie, norm, 100) == 1);
}

TEST_CASE("FactorLightField with a relative target: a triangle whose light field is all zero gets rank 0") {
  lfm::ResampledLightField lf = grid_field(lfm::Partition::triangle_centred, 1.0, 11);
  REQUIRE(!lf.textures[0].views.empty());
  std::fill(lf.textures[0].samples.begin(), lf.textures[0].samples.end(), 0.0f);
  for (auto method : {lfm::factor::Method::svd, lfm::factor::Method::power}) {
    INFO("method " << lfm::factor::to_string(method));
    const lfm::LightFieldFactors f = factor_with(lf, method, 4, lfm::rank_target_error(0.35));
    CHECK(f.owners[0].rank == 0);
    CHECK(f.owners[1].rank > 0);  // the others carry light
  }
}

TEST_CASE("FactorLightField with a target: each owner's rank is the smallest that meets it") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 11, true);
  for (auto method : {lfm::factor::Method::svd, lfm::factor::Method::power, lfm::factor::Method::nmf}) {
    INFO("method " << lfm::factor::to_string(method));
    const lfm::RankTarget target = lfm::rank_target_error(0.35);
    const lfm::LightFieldFactors f = factor_with(lf, method, 4, target);
    CHECK(f.rank == 4);
    std::set<int> ranks;
    for (int o = 0; o < static_cast<int>(f.owners.size()); ++o) {
      const lfm::OwnerFactors& of = f.owners[o];
      ranks.insert(of.rank);
      const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, o);
      for (int c = 0; c < 3; ++c) {
        REQUIRE(of.surface[c].cols() == of.rank);
        REQUIRE(of.view[c].cols() == of.rank);
      }
      if (m.column_count() == 0) {  // the blind vertex: nothing to store
        CHECK(of.rank == 0);
        continue;
      }
      // The stored errors are the factors' own, and meet the target unless capped at K.
      std::array<double, 3> err{}, norm{};
      for (int c = 0; c < 3; ++c) {
        const Eigen::MatrixXd r = m.channel[c].cast<double>() -
                                  of.surface[c].cast<double>() * of.view[c].cast<double>().transpose();
        err[c] = r.norm();
        norm[c] = m.channel[c].cast<double>().norm();
        CHECK(of.error[c] == doctest::Approx(err[c]).epsilon(1e-6));
      }
      const double entries = double(m.row_count()) * m.column_count();
      CHECK((lfm::meets_target(target, err, norm, entries) || of.rank == 4));
      if (method != lfm::factor::Method::nmf && of.rank > 0) {
        // Minimal: the first rank - 1 terms of the same factors do not meet it.
        std::array<std::vector<double>, 3> tr;
        for (int c = 0; c < 3; ++c) tr[c] = lfm::truncation_errors(m.channel[c], of.surface[c], of.view[c]);
        std::array<double, 3> below{};
        for (int c = 0; c < 3; ++c) below[c] = tr[c][of.rank - 1];
        CHECK_FALSE(lfm::meets_target(target, below, norm, entries));
      }
    }
    CHECK(ranks.size() >= 2);  // the target makes a difference on this field
  }
}

TEST_CASE("TileToImage, adaptive: layout by rank, cut atlases, passes over the triangles that have the term") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 11, true);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::LightFieldFactors f = factor_with(lf, lfm::factor::Method::svd, 4, lfm::rank_target_error(0.35));
  const lfm::Bundle b = lfm::TileToImage(lf, frames, f);
  REQUIRE(b.adaptive());
  CHECK(b.rank_target == "error=0.35");
  const int nt = static_cast<int>(b.mesh.triangles.size());
  for (int o = 0; o < static_cast<int>(b.frames.size()); ++o) {
    CHECK(b.owner_rank(o) == f.owners[o].rank);
    if (b.owner_rank(o) == 0) CHECK(b.view_tiles[o] == std::array<int, 2>{-1, -1});
    else CHECK(b.view_tiles[o][1] + b.view_resolution + 2 <= b.terms[b.owner_rank(o) - 1].view_size[1]);
  }
  for (int k = 0; k < b.rank; ++k) {
    CHECK(b.terms[k].surface_size[0] == b.surface_atlas_width);
    if (k > 0) CHECK(b.terms[k].surface_size[1] <= b.terms[k - 1].surface_size[1]);
    for (int s = 0; s < 2; ++s)
      if (b.terms[k].surface[s].present()) CHECK(b.terms[k].surface[s].height == b.terms[k].surface_size[1]);
  }
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      const int r = b.owner_rank(b.slot_owner(t, j));
      if (r == 0) CHECK(b.surface_blocks[t][j] == std::array<int, 2>{-1, -1});
      else CHECK(b.surface_blocks[t][j][1] + b.triangle_size[t] + 1 <= b.terms[r - 1].surface_size[1]);
    }
  // Every term pass draws exactly the triangles whose slot owner has the term, and no pass is
  // planned for a (term, slot) that no triangle has.
  for (const lfm::BundlePass& p : b.passes) {
    if (p.kind != lfm::BundlePass::Kind::term) continue;
    const std::vector<std::uint32_t> tris = lfm::pass_triangles(b, p.term, p.slot);
    CHECK_FALSE(tris.empty());
    for (int t = 0; t < nt; ++t)
      CHECK((std::find(tris.begin(), tris.end(), static_cast<std::uint32_t>(t)) != tris.end()) ==
            (b.owner_rank(b.slot_owner(t, p.slot)) > p.term));
  }
  const lfm::Bundle fixed = lfm::TileToImage(lf, frames, padded(f));
  CHECK(lfm::term_pass_triangles(b) < lfm::term_pass_triangles(fixed));
}

TEST_CASE("an adaptive bundle renders what the fixed-rank bundle with the dropped terms zero renders") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 11, true);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::LightFieldFactors f = factor_with(lf, lfm::factor::Method::svd, 4, lfm::rank_target_error(0.35));
  const lfm::Bundle adaptive = lfm::TileToImage(lf, frames, f);
  const lfm::Bundle fixed = lfm::TileToImage(lf, frames, padded(f));
  const lfm::CameraView cam = grid_camera();
  // In float: the same sums (a dropped term is a zero product), to float rounding.
  const lfm::Image fa = lfm::render_float(adaptive, cam, 2), ff = lfm::render_float(fixed, cam, 2);
  CHECK(max_abs_diff(fa, ff) < 1e-5);
  double sum = 0;
  for (float v : fa.pixels) sum += v;
  CHECK(sum > 1);  // the grid is in view and lit
  // Through the exact rasterizer: the same texels at other places; at most an LSB of
  // filtering differences where the normalized coordinates round differently.
  const lfm::ImageU8 ea = lfm::render_frame(adaptive, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 2);
  const lfm::ImageU8 ef = lfm::render_frame(fixed, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 2);
  REQUIRE(ea.pixels.size() == ef.pixels.size());
  int worst = 0;
  for (std::size_t i = 0; i < ea.pixels.size(); ++i) worst = std::max(worst, std::abs(ea.pixels[i] - ef.pixels[i]));
  CHECK(worst <= 1);
}

TEST_CASE("a target every owner misses gives the fixed-rank bundle's layout and image, bit for bit") {
  // Random textures are far from rank 2: a relative error of 1e-6 is met by no owner, so
  // every one is capped at K = 2 (an owner without views would get rank 0: none here).
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 23, false);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::LightFieldFactors capped = factor_with(lf, lfm::factor::Method::svd, 2, lfm::rank_target_error(1e-6));
  CHECK(capped.capped == static_cast<int>(capped.owners.size()));
  const lfm::Bundle a = lfm::TileToImage(lf, frames, capped);
  const lfm::Bundle b = lfm::TileToImage(lf, frames, factor_with(lf, lfm::factor::Method::svd, 2, {}));
  REQUIRE(a.adaptive());
  CHECK_FALSE(b.adaptive());
  CHECK(a.surface_blocks == b.surface_blocks);
  CHECK(a.view_tiles == b.view_tiles);
  CHECK(a.passes.size() == b.passes.size());
  const lfm::CameraView cam = grid_camera();
  CHECK(lfm::render_frame(a, cam, lfm::raster::profile_exact()).pixels ==
        lfm::render_frame(b, cam, lfm::raster::profile_exact()).pixels);
}

TEST_CASE("bundle version 2: written, read back, and refused when the plan and the ranks disagree") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 11, true);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  lfm::Bundle b = lfm::TileToImage(lf, frames, factor_with(lf, lfm::factor::Method::svd, 4, lfm::rank_target_error(0.35)));
  b.name = "grid";
  const TempDir dir("adaptive_bundle");
  const fs::path out = dir.path / "bundle";
  lfm::write_bundle(b, out, true, 2);
  const lfm::Bundle r = lfm::read_bundle(out, true);
  CHECK(r.owner_ranks == b.owner_ranks);
  CHECK(r.rank_target == b.rank_target);
  CHECK(r.view_tiles == b.view_tiles);
  CHECK(r.surface_blocks == b.surface_blocks);
  REQUIRE(r.passes.size() == b.passes.size());
  for (int k = 0; k < b.rank; ++k) {
    CHECK(r.terms[k].surface_size == b.terms[k].surface_size);
    CHECK(r.terms[k].view_size == b.terms[k].view_size);
  }
  const lfm::CameraView cam = grid_camera();
  CHECK(lfm::render_frame(r, cam, lfm::raster::profile_exact()).pixels ==
        lfm::render_frame(b, cam, lfm::raster::profile_exact()).pixels);

  // A fixed-rank bundle stays version 1.
  const fs::path out1 = dir.path / "fixed";
  lfm::write_bundle(lfm::TileToImage(lf, frames, lfm::test::factor_field(lf, lfm::factor::Method::svd, 2)), out1, false);
  CHECK(nlohmann::json::parse(slurp(out1 / "manifest.json"))["version"] == 1);

  nlohmann::json m = nlohmann::json::parse(slurp(out / "manifest.json"));
  CHECK(m["version"] == 2);
  auto refused = [&](nlohmann::json changed, const std::string& what) {
    spit(out / "manifest.json", changed.dump());
    CHECK_THROWS_WITH(lfm::read_bundle(out), doctest::Contains(what.c_str()));
  };
  {
    nlohmann::json c = m;
    for (auto& p : c["passes"])
      if (p["kind"] == "term") {
        p["triangles"] = p["triangles"].get<int>() + 1;
        break;
      }
    refused(c, "triangles");
  }
  {
    nlohmann::json c = m;
    c["owners"]["ranks"][0] = 2;  // vertex 0 is blind: its tile is null
    refused(c, "view_maps.tiles[0]");
  }
  {
    nlohmann::json c = m;
    for (auto& r : c["owners"]["ranks"]) r = 4;  // above what the cut atlases hold
    refused(c, "");
  }
}

TEST_CASE("lfm adapt on the cube: the adaptive bundle matches K = 2's interior PSNR with fewer fragments") {
  const TempDir dir("adapt");
  lfm::AdaptOptions o;
  o.rank = 2;
  o.view_resolution = 8;
  o.sizes = {4, 8, 16};
  o.threads = 2;
  const lfm::AdaptResult r = lfm::run_adapt(std::string(LFM_SOURCE_DIR) + "/cases/cube.json", o, dir.path);
  REQUIRE(r.matched);
  CHECK(std::abs(r.adaptive.interior_db - r.fixed.interior_db) <= lfm::kAdaptToleranceDb);
  CHECK(r.steps.size() == static_cast<std::size_t>(lfm::kAdaptMaxSteps));
  // The lowest target that reaches K = 2's PSNR less the tolerance: every lower target tried falls short.
  for (const lfm::AdaptBundle& s : r.steps) {
    if (s.target_psnr < r.adaptive.target_psnr) CHECK(s.interior_db < r.fixed.interior_db - lfm::kAdaptToleranceDb);
    if (s.interior_db >= r.fixed.interior_db - lfm::kAdaptToleranceDb) CHECK(s.target_psnr >= r.adaptive.target_psnr);
  }
  CHECK(r.adaptive.fragments_per_frame < r.fixed.fragments_per_frame);
  CHECK(r.adaptive.pass_triangles < r.fixed.pass_triangles);
  CHECK(r.fixed.mean_rank == 2);
  // Both bundles are kept, as lfm process writes them; the adaptive one is version 2, with the
  // ranks its histogram reports.
  const lfm::Bundle fixed = lfm::read_bundle(dir.path / "fixed");
  const lfm::Bundle adaptive = lfm::read_bundle(dir.path / "adaptive");
  CHECK_FALSE(fixed.adaptive());
  REQUIRE(adaptive.adaptive());
  std::vector<int> hist(adaptive.rank + 1, 0);
  for (int k : adaptive.owner_ranks) ++hist[k];
  CHECK(hist == r.adaptive.rank_histogram);
  CHECK(lfm::bundle_bytes(dir.path / "adaptive").total == r.adaptive.bytes);
  CHECK(lfm::term_pass_triangles(adaptive) == r.adaptive.pass_triangles);
  for (int s = 0; s < lfm::kAdaptMaxSteps; ++s) CHECK_FALSE(fs::exists(dir.path / ("adaptive.try" + std::to_string(s))));
  const nlohmann::json j = lfm::adapt_json(r);
  CHECK(j["matched"] == true);
  CHECK(j["steps"].size() == r.steps.size());
}
