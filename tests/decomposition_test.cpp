// Vertex-centred and triangle-centred matrices (decomposition.h), their files (resample_io.h)
// and CheckResampling (check.h): hand-made light fields whose every entry is known, and the
// cube case end to end (capture, resample, write, check, and the check failing on damage).
#include "ref/base/files.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/check.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/resampling.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace {

namespace fs = std::filesystem;

double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("lfm_decomp_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A quad of two triangles (0 1 2) and (0 2 3), sizes 4 and 8, seen by views 0..4 (triangle 1
// also by view 5), random textures in [0, 1), and view maps built from given points.
lfm::ResampledLightField quad_field(lfm::Partition p, bool same_points_everywhere, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  lfm::ResampledLightField lf;
  lf.partition = p;
  lf.views = 6;
  lf.view_resolution = 8;
  lf.sizes = {4, 8};
  lf.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  lf.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  lf.rings = lfm::vertex_rings(lf.mesh);
  lf.textures.resize(2);
  for (int t = 0; t < 2; ++t) {
    lfm::TriangleTexture& tex = lf.textures[t];
    tex.size = t == 0 ? 4 : 8;
    tex.views = t == 0 ? std::vector<int>{0, 1, 2, 3, 4} : std::vector<int>{0, 1, 2, 3, 4, 5};
    tex.largest_view = 0;
    tex.longest_edge_px = t == 0 ? 3 : 6.5;
    tex.samples.resize(tex.views.size() * tex.texels() * 3);
    for (float& x : tex.samples) x = static_cast<float>(unit(g));
  }
  lf.value_min = 0;
  lf.value_max = 1;
  const int owners = p == lfm::Partition::vertex_centred ? 4 : 2;
  for (int o = 0; o < owners; ++o) {
    std::vector<int> views;
    if (p == lfm::Partition::vertex_centred) {
      // The views that see every triangle of the ring: vertex 3 has only triangle 1.
      views = o == 3 ? std::vector<int>{0, 1, 2, 3, 4, 5} : std::vector<int>{0, 1, 2, 3, 4};
    } else {
      views = lf.textures[o].views;
    }
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t k = 0; k < views.size(); ++k) {
      const double a = same_points_everywhere ? 1.3 * k : unit(g) * 6.28, r = 0.2 + 0.15 * k;
      pts.push_back({r * std::cos(a), r * std::sin(a)});
    }
    lf.view_maps.push_back(lfm::build_view_map(views, pts, lf.view_resolution));
  }
  return lf;
}

}  // namespace

TEST_CASE("vertex-centred F_v: row map, column map and every entry hat x blend") {
  const lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 7);
  CHECK(lfm::matrix_count(lf) == 4);
  for (int v = 0; v < 4; ++v) {
    const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, v);
    const lfm::ViewMap& map = lf.view_maps[v];
    // Rows: ring triangles ascending, texels in order.
    std::vector<lfm::MatrixRow> want_rows;
    for (int t : lf.rings[v])
      for (int k = 0; k < lf.textures[t].texels(); ++k) want_rows.push_back({t, k, 0});
    REQUIRE(m.rows.size() == want_rows.size());
    for (std::size_t r = 0; r < want_rows.size(); ++r) {
      CHECK(m.rows[r].triangle == want_rows[r].triangle);
      CHECK(m.rows[r].texel == want_rows[r].texel);
    }
    CHECK(m.columns == lfm::used_view_cells(8));
    for (const auto& ch : m.channel) {
      CHECK(ch.rows() == m.row_count());
      CHECK(ch.cols() == m.column_count());
    }
    for (Eigen::Index r = 0; r < m.row_count(); ++r) {
      const int t = m.rows[r].triangle, k = m.rows[r].texel;
      const lfm::TriangleTexture& tex = lf.textures[t];
      const auto ij = lfm::texel_coords(k, tex.size);
      const auto& tri = lf.mesh.triangles[t];
      const int corner = tri[0] == v ? 0 : tri[1] == v ? 1 : 2;
      const double hat = lfm::texel_hat_weights(ij[0], ij[1], tex.size)[corner];
      CHECK(m.rows[r].hat == static_cast<float>(hat));
      CHECK(lfm::hat_weight(lf, v, t, k) == hat);
      // At v's own corner texel the hat is 1, on the far edge 0.
      if (k == lfm::texel_index(corner == 1 ? tex.size - 1 : 0, corner == 2 ? tex.size - 1 : 0, tex.size))
        CHECK(hat == 1.0);
      for (Eigen::Index c = 0; c < m.column_count(); ++c) {
        const lfm::CellBlend& b = map.blends[c];
        for (int ch = 0; ch < 3; ++ch) {
          double blend = 0;
          for (int q = 0; q < 3; ++q)
            blend += b.weight[q] * tex.texture(tex.slot_of(map.views[b.slot[q]]))[k * 3 + ch];
          CHECK(m.channel[ch](r, c) == doctest::Approx(hat * blend).epsilon(3e-7));
        }
      }
    }
  }
  const lfm::CheckReport r = lfm::check_light_field(lf);
  INFO(r.summary());
  CHECK(r.ok);
}

TEST_CASE("the three weighted parts of a triangle sum back to its texture") {
  // Same view points at every vertex: all four maps blend alike, so for every column the rows
  // of triangle t in F_a + F_b + F_c equal the blended texture of t (to float rounding).
  const lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, true, 11);
  const lfm::Decomposition d = lfm::CalcDecomp(lf);
  const lfm::ResampledLightField tc = [&] {
    lfm::ResampledLightField x = quad_field(lfm::Partition::triangle_centred, true, 11);
    return x;
  }();
  for (int t = 0; t < 2; ++t) {
    const lfm::LightFieldMatrix whole = lfm::light_field_matrix(tc, t);  // unweighted blend
    Eigen::MatrixXf sum[3];
    for (auto& s : sum) s = Eigen::MatrixXf::Zero(whole.row_count(), whole.column_count());
    for (int corner = 0; corner < 3; ++corner) {
      const lfm::LightFieldMatrix& m = d.matrices[lf.mesh.triangles[t][corner]];
      Eigen::Index r0 = 0;
      while (m.rows[r0].triangle != t) ++r0;
      for (int ch = 0; ch < 3; ++ch)
        sum[ch] += m.channel[ch].block(r0, 0, whole.row_count(), m.column_count());
    }
    // Triangle 1's map has view 5 as well: compare only when the maps agree (triangle 0).
    if (t == 0)
      for (int ch = 0; ch < 3; ++ch)
        CHECK((sum[ch] - whole.channel[ch]).cwiseAbs().maxCoeff() <= 4 * 1.2e-7f);
    // Every view's own texture: the three weighted parts as the rows weight them.
    const lfm::TriangleTexture& tex = lf.textures[t];
    for (int slot = 0; slot < static_cast<int>(tex.views.size()); ++slot) {
      const auto p0 = lfm::weighted_texture(tex, slot, 0), p1 = lfm::weighted_texture(tex, slot, 1),
                 p2 = lfm::weighted_texture(tex, slot, 2);
      for (std::size_t i = 0; i < p0.size(); ++i)
        CHECK(std::abs(double(p0[i]) + p1[i] + p2[i] - tex.texture(slot)[i]) <= 4 * 1.2e-7 * tex.texture(slot)[i] + 1e-30);
    }
  }
}

TEST_CASE("triangle-centred matrices are unweighted blends on the triangle's own view map") {
  const lfm::ResampledLightField lf = quad_field(lfm::Partition::triangle_centred, false, 5);
  CHECK(lfm::matrix_count(lf) == 2);
  for (int t = 0; t < 2; ++t) {
    const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, t);
    CHECK(m.row_count() == lf.textures[t].texels());
    for (const auto& r : m.rows) CHECK(r.hat == 1.0f);
    const lfm::ViewMap& map = lf.view_maps[t];
    for (Eigen::Index c = 0; c < m.column_count(); ++c) {
      const lfm::CellBlend& b = map.blends[c];
      const float* t0 = lf.textures[t].texture(b.slot[0]);
      CHECK(m.channel[1](3, c) == doctest::Approx(b.weight[0] * t0[3 * 3 + 1] +
                                                  b.weight[1] * lf.textures[t].texture(b.slot[1])[3 * 3 + 1] +
                                                  b.weight[2] * lf.textures[t].texture(b.slot[2])[3 * 3 + 1]).epsilon(3e-7));
    }
  }
  CHECK(lfm::check_light_field(lf).ok);
}

TEST_CASE("check_light_field finds damage") {
  SUBCASE("non-finite sample") {
    lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 3);
    lf.textures[1].samples[17] = NAN;
    const auto r = lfm::check_light_field(lf);
    CHECK_FALSE(r.ok);
    CHECK(r.failure_count >= 1);
  }
  SUBCASE("sample outside the value range") {
    lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 3);
    lf.textures[0].samples[2] = 1.5f;
    CHECK_FALSE(lfm::check_light_field(lf).ok);
  }
  SUBCASE("blend weights that do not sum to 1") {
    lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 3);
    lf.view_maps[2].blends[5].weight[0] += 0.01;
    CHECK_FALSE(lfm::check_light_field(lf).ok);
  }
  SUBCASE("a view map holding a view that misses a ring triangle") {
    lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 3);
    lf.textures[0].views = {0, 1, 2, 3, 5};
    CHECK_FALSE(lfm::check_light_field(lf).ok);
  }
  SUBCASE("a size class that breaks the rule") {
    lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 3);
    lf.textures[1].longest_edge_px = 2;  // would be size 4
    CHECK_FALSE(lfm::check_light_field(lf).ok);
  }
}

TEST_CASE("files: .lfmat and .lfr round trip bit for bit, damaged files are refused") {
  const fs::path dir = temp_dir("io");
  const lfm::ResampledLightField lf = quad_field(lfm::Partition::vertex_centred, false, 9);
  const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, 2);
  const fs::path mf = dir / "m.lfmat";
  lfm::write_light_field_matrix(m, lfm::MatrixFileKind::vertex_centred, mf);
  lfm::MatrixFileKind kind;
  const lfm::LightFieldMatrix back = lfm::read_light_field_matrix(mf, &kind);
  CHECK(kind == lfm::MatrixFileKind::vertex_centred);
  CHECK(back.owner == 2);
  CHECK(back.columns == m.columns);
  for (int ch = 0; ch < 3; ++ch) CHECK(back.channel[ch] == m.channel[ch]);
  CHECK(lfm::is_light_field_matrix_file(mf));
  CHECK(lfm::read_matrix_for_factor(mf, 1) == m.channel[1].cast<double>());
  CHECK_THROWS_AS(lfm::read_matrix_for_factor(mf, 3), std::invalid_argument);
  // Truncated: the error names the file.
  {
    const std::string bytes = lfm::read_file(mf);
    lfm::write_file_atomic(dir / "cut.lfmat", bytes.substr(0, bytes.size() - 5));
    try {
      lfm::read_light_field_matrix(dir / "cut.lfmat");
      CHECK(false);
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("cut.lfmat") != std::string::npos);
    }
  }
  // A text matrix still reads through the same entry point.
  lfm::write_file_atomic(dir / "t.txt", "1 2\n3 4\n");
  CHECK(lfm::read_matrix_for_factor(dir / "t.txt").rows() == 2);

  const fs::path rf = dir / "r.lfr";
  lfm::write_resampled(lf, rf);
  const lfm::ResampledLightField lf2 = lfm::read_resampled(rf);
  const fs::path rf2 = dir / "r2.lfr";
  lfm::write_resampled(lf2, rf2);
  CHECK(lfm::read_file(rf) == lfm::read_file(rf2));
  CHECK(lfm::check_light_field(lf2).ok);
  {
    std::string bytes = lfm::read_file(rf);
    // Damage a triangle corner index (the first i32 after the vertices) beyond the vertices.
    const std::size_t body = bytes.find("\nend\n") + 5;
    const std::int32_t bad = 99;
    std::memcpy(&bytes[body + 4 * 3 * 8], &bad, 4);
    lfm::write_file_atomic(dir / "bad.lfr", bytes);
    CHECK_THROWS_AS(lfm::read_resampled(dir / "bad.lfr"), std::runtime_error);
  }
  fs::remove_all(dir);
}

TEST_CASE("cube case end to end: resample, keep intermediates, lfm check passes, damage fails") {
  const fs::path dir = temp_dir("cube");
  const lfm::Case c = lfm::read_case(std::string(LFM_SOURCE_DIR) + "/cases/cube.json");
  const lfm::PipelineInput in = lfm::read_input(c.file, dir / "capture", 2, false);
  lfm::ResampleOptions o;
  o.sizes = {4, 8, 16};  // keeps the kept matrices small (the cube's faces are large)
  o.view_resolution = 8;
  o.threads = 2;
  for (lfm::Partition p : {lfm::Partition::vertex_centred, lfm::Partition::triangle_centred}) {
    o.partition = p;
    const lfm::ResampledLightField lf = lfm::resample_input(in, o);
    CHECK(lf.diag.triangles_unseen == 0);
    const fs::path out = dir / (p == lfm::Partition::vertex_centred ? "vc" : "tc");
    lfm::write_resample_outputs(lf, out, true, 2);
    const lfm::CheckReport r = lfm::CheckResampling(out);
    INFO(r.summary());
    CHECK(r.ok);
    CHECK(r.matrix_files_checked == static_cast<std::size_t>(lfm::matrix_count(lf)));
    CHECK(r.texture_files_checked == lf.textures.size());
    CHECK(r.owners_delaunay + r.owners_fallback + r.owners_without_views == r.owners);
    // The matrices on disk are those in memory.
    const lfm::LightFieldMatrix m0 = lfm::read_light_field_matrix(out / lfm::matrix_file_name(p, 0));
    CHECK(m0.channel[0] == lfm::light_field_matrix(lf, 0).channel[0]);
  }
  const fs::path vc = dir / "vc";
  const nlohmann::json diag = nlohmann::json::parse(lfm::read_file(vc / lfm::kDiagnosticsFile));
  // The cube's corners see few views at once: fallbacks are expected and listed.
  CHECK(diag["fallback_owners"].size() >= 1);
  SUBCASE("a fallback vertex missing from diagnostics.json") {
    nlohmann::json d = diag;
    d["fallback_owners"].erase(0);
    lfm::write_file_atomic(vc / lfm::kDiagnosticsFile, d.dump());
    CHECK_FALSE(lfm::CheckResampling(vc).ok);
  }
  SUBCASE("a missing matrix file") {
    fs::remove(vc / lfm::matrix_file_name(lfm::Partition::vertex_centred, 3));
    const auto r = lfm::CheckResampling(vc);
    CHECK_FALSE(r.ok);
    CHECK(r.failures.front().find("vertex_00003") != std::string::npos);
  }
  SUBCASE("a changed matrix entry") {
    const fs::path f = vc / lfm::matrix_file_name(lfm::Partition::vertex_centred, 1);
    std::string bytes = lfm::read_file(f);
    bytes[bytes.size() - 7] ^= 0x10;
    lfm::write_file_atomic(f, bytes);
    CHECK_FALSE(lfm::CheckResampling(vc).ok);
  }
  SUBCASE("no resampled.lfr") {
    fs::remove(vc / lfm::kResampledFile);
    CHECK_FALSE(lfm::CheckResampling(vc).ok);
  }
  fs::remove_all(dir);
}
