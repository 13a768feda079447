// ResampleLF (resampling.h): texel layout, size classes and hat weights on hand-made triangles;
// projection with distortion and bilinear sampling against images whose values are known at
// every point; a diffuse plane whose resampled texels and matrix columns match the analytic
// albedo x shading; determinism across thread counts.
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/visibility.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "ref/scene/material.h"

#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

namespace {

namespace fs = std::filesystem;

// A pixel function and the float image that holds it at the pixel centres.
template <class F>
lfm::Image image_of(int w, int h, F&& f) {
  lfm::Image img;
  img.width = w;
  img.height = h;
  img.channels = 3;
  img.pixels.resize(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d v = f(x, y);
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = static_cast<float>(v[c]);
    }
  return img;
}

lfm::Visibility visibility_of(const lfm::Mesh& m, const lfm::Calibration& calib) {
  lfm::VisibilityOptions o;
  return lfm::CalcVisibility(m, lfm::GenVerInfo(m), calib, o);
}

// Plane z = z0 over [-half, half]^2, n x n quads, two CCW triangles (front side +z) each.
lfm::Mesh plane_grid(int n, double half, double z0) {
  lfm::Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.push_back({-half + 2 * half * i / n, -half + 2 * half * j / n, z0});
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Float rounding of a bilinear lookup of float pixels: relative 2^-24 per operation, a few
// operations; 1e-6 absolute on values below 2.
constexpr double kFloatSampleTolerance = 1e-6;
// The bilinear interpolation error bound max|f - I f| <= (max|f_xx| + max|f_yy|) / 8 for a
// unit pixel grid (tensor-product linear interpolation, e.g. de Boor, "A Practical Guide to
// Splines", ch. 17) is estimated from the image's second differences; those estimate the
// derivatives to O(h^2), so the bound gets this safety factor.
constexpr double kBilinearBoundSafety = 1.5;

// Per pixel: |f_xx| + |f_yy| estimated by second differences (the border copies its neighbour).
std::vector<double> curvature_map(const lfm::Image& img) {
  std::vector<double> k(static_cast<std::size_t>(img.width) * img.height, 0.0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const int xc = std::clamp(x, 1, img.width - 2), yc = std::clamp(y, 1, img.height - 2);
      double m = 0;
      for (int c = 0; c < 3; ++c)
        m = std::max(m, std::abs(img.at(xc + 1, yc, c) - 2.0 * img.at(xc, yc, c) + img.at(xc - 1, yc, c)) +
                            std::abs(img.at(xc, yc + 1, c) - 2.0 * img.at(xc, yc, c) + img.at(xc, yc - 1, c)));
      k[static_cast<std::size_t>(y) * img.width + x] = m;
    }
  return k;
}

// The bound at image point (u, v): the curvature over the 3 x 3 pixels around it.
double local_bilinear_bound(const lfm::Image& img, const std::vector<double>& curv, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  double m = 0;
  for (int y = y0 - 1; y <= y0 + 2; ++y)
    for (int x = x0 - 1; x <= x0 + 2; ++x)
      m = std::max(m, curv[static_cast<std::size_t>(std::clamp(y, 0, img.height - 1)) * img.width +
                           std::clamp(x, 0, img.width - 1)]);
  return kBilinearBoundSafety * m / 8 + kFloatSampleTolerance;
}

}  // namespace

TEST_CASE("texel layout: membership, order, corners and hat weights") {
  for (int s : {2, 3, 8, 16, 33}) {
    CHECK(lfm::texel_count(s) == s * (s + 1) / 2);
    int k = 0;
    for (int j = 0; j < s; ++j)
      for (int i = 0; i + j <= s - 1; ++i, ++k) {
        CHECK(lfm::texel_index(i, j, s) == k);
        const auto ij = lfm::texel_coords(k, s);
        CHECK(ij[0] == i);
        CHECK(ij[1] == j);
        const auto w = lfm::texel_hat_weights(i, j, s);
        CHECK(w[0] + w[1] + w[2] == doctest::Approx(1.0).epsilon(1e-15));
        for (double x : w) CHECK((x >= 0 && x <= 1));
        // Edge membership: a texel lies on edge 1-2 (w0 = 0) exactly when i + j = S - 1.
        CHECK((w[0] == 0) == (i + j == s - 1));
        CHECK((w[1] == 0) == (i == 0));
        CHECK((w[2] == 0) == (j == 0));
      }
    CHECK(k == lfm::texel_count(s));
  }
  // S = 4 by hand: rows of 4, 3, 2, 1 texels.
  CHECK(lfm::texel_index(0, 1, 4) == 4);
  CHECK(lfm::texel_index(2, 1, 4) == 6);
  CHECK(lfm::texel_index(0, 3, 4) == 9);
  const auto corner0 = lfm::texel_hat_weights(0, 0, 4), corner1 = lfm::texel_hat_weights(3, 0, 4),
             corner2 = lfm::texel_hat_weights(0, 3, 4), mid = lfm::texel_hat_weights(1, 1, 4);
  CHECK(corner0 == std::array<double, 3>{1, 0, 0});
  CHECK(corner1 == std::array<double, 3>{0, 1, 0});
  CHECK(corner2 == std::array<double, 3>{0, 0, 1});
  CHECK(mid[0] == doctest::Approx(1.0 / 3));
  CHECK(mid[1] == doctest::Approx(1.0 / 3));
}

TEST_CASE("size class rule") {
  const std::vector<int> sizes = lfm::default_size_classes();
  CHECK(lfm::size_class_for(0.5, sizes) == 8);
  CHECK(lfm::size_class_for(7.0, sizes) == 8);
  CHECK(lfm::size_class_for(7.001, sizes) == 16);
  CHECK(lfm::size_class_for(31.0, sizes) == 32);
  CHECK(lfm::size_class_for(63.0, sizes) == 64);
  CHECK(lfm::size_class_for(400.0, sizes) == 64);  // capped at the largest class
  CHECK(lfm::size_class_for(5.0, {4, 6}) == 6);
  CHECK_THROWS_AS(lfm::check_size_classes({16, 8}), std::invalid_argument);
  CHECK_THROWS_AS(lfm::check_size_classes({1, 8}), std::invalid_argument);
  CHECK_THROWS_AS(lfm::check_size_classes({}), std::invalid_argument);
}

TEST_CASE("hand-made triangle: the largest view sets the size, every texel is sampled where "
          "its surface point projects, distortion included") {
  lfm::Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  lfm::Calibration calib;
  // 90 degrees over 201 pixels: fx = 100.5, so the unit legs seen from 10 units are 10.05 px
  // and the hypotenuse 14.2 px (S = 16); from 4 units the hypotenuse is 35.5 px (S = 64).
  calib.views.push_back(lfm::look_at_camera({0.3, 0.3, 10}, {0.3, 0.3, 0}, {0, 1, 0}, 90, 201, 201));
  calib.views.push_back(lfm::look_at_camera({0.3, 0.3, 4}, {0.3, 0.3, 0}, {0, 1, 0}, 90, 201, 201));
  calib.views[1].k1 = -0.08;
  calib.views[1].p2 = 0.01;
  // An image linear in pixel coordinates is reproduced exactly by bilinear interpolation.
  auto linear = [](int x, int y) { return Eigen::Vector3d(0.001 * x + 0.002 * y + 0.1, 0.5 - 0.001 * x, 0.25); };
  const std::vector<lfm::Image> images = {image_of(201, 201, linear), image_of(201, 201, linear)};
  const lfm::Visibility vis = visibility_of(m, calib);
  REQUIRE(vis(0, 0));
  REQUIRE(vis(1, 0));
  const lfm::ResampledLightField lf = lfm::ResampleLF(
      m, lfm::GenVerInfo(m), calib, vis, [&](int u) { return images[u]; });
  const lfm::TriangleTexture& tex = lf.textures[0];
  CHECK(tex.views == std::vector<int>{0, 1});
  CHECK(tex.largest_view == 1);
  double longest = 0;
  for (int k = 0; k < 3; ++k)
    longest = std::max(longest, (*calib.views[1].project(m.vertices[k]) -
                                 *calib.views[1].project(m.vertices[(k + 1) % 3])).norm());
  CHECK(tex.longest_edge_px == doctest::Approx(longest));
  CHECK(longest > 31);
  CHECK(longest <= 63);
  CHECK(tex.size == 64);
  // Only the far view: S = 16.
  lfm::Calibration far = calib;
  far.views.resize(1);
  const lfm::ResampledLightField lf_far = lfm::ResampleLF(
      m, lfm::GenVerInfo(m), far, visibility_of(m, far), [&](int u) { return images[u]; });
  CHECK(lf_far.textures[0].size == 16);
  for (int slot = 0; slot < 2; ++slot) {
    const lfm::CameraView& cam = calib.views[slot];
    double max_err = 0;
    for (int k = 0; k < tex.texels(); ++k) {
      const auto ij = lfm::texel_coords(k, tex.size);
      const double s1 = tex.size - 1;
      // The documented surface point of texel (i, j).
      const Eigen::Vector3d p = (s1 - ij[0] - ij[1]) / s1 * m.vertices[0] + ij[0] / s1 * m.vertices[1] +
                                ij[1] / s1 * m.vertices[2];
      const Eigen::Vector2d uv = *cam.project(p);
      const Eigen::Vector3d want = linear(0, 0) + (linear(1, 0) - linear(0, 0)) * uv.x() +
                                   (linear(0, 1) - linear(0, 0)) * uv.y();
      for (int c = 0; c < 3; ++c)
        max_err = std::max(max_err, std::abs(tex.texture(slot)[k * 3 + c] - want[c]));
    }
    CHECK(max_err <= kFloatSampleTolerance);
  }
}

TEST_CASE("bilinear sampling: exact on linear images, clamped at the border") {
  const lfm::Image img = image_of(5, 4, [](int x, int y) { return Eigen::Vector3d(x, y, x + 10 * y); });
  auto s = lfm::sample_bilinear(img, 2.25, 1.5);
  CHECK(s[0] == doctest::Approx(2.25));
  CHECK(s[1] == doctest::Approx(1.5));
  CHECK(s[2] == doctest::Approx(17.25));
  s = lfm::sample_bilinear(img, 4.0, 3.0);  // the last pixel centre
  CHECK(s[2] == doctest::Approx(34));
  s = lfm::sample_bilinear(img, -0.3, 3.4);  // clamped into the rectangle of centres
  CHECK(s[0] == doctest::Approx(0));
  CHECK(s[1] == doctest::Approx(3));
}

namespace {

// The diffuse plane scene: analytic images of the infinite plane z = z0 through distorted
// cameras, so the only error of a resampled texel is bilinear interpolation.
struct DiffuseScene {
  lfm::Mesh mesh;
  lfm::Calibration calib;
  lfm::Material material;
  std::vector<lfm::Image> images;
  double z0 = 0.75;  // sin(2 pi z0 / 3) = 1: the sines albedo varies fully in x and y

  Eigen::Vector3d truth(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d n(0, 0, 1);
    const Eigen::Vector3d lin = lfm::shade(material, p, n, n, {});
    return {lfm::srgb_encode(lin[0]), lfm::srgb_encode(lin[1]), lfm::srgb_encode(lin[2])};
  }
};

DiffuseScene diffuse_scene() {
  DiffuseScene s;
  s.mesh = plane_grid(8, 2.0, s.z0);
  s.material.pattern = lfm::AlbedoPattern::sines;
  s.material.albedo_a = {0.7, 0.5, 0.3};
  s.material.albedo_b = {0.2, 0.3, 0.6};
  s.material.pattern_scale = 3.0;
  s.material.ambient = {0.05, 0.05, 0.05};
  s.material.gloss = lfm::GlossModel::none;
  s.material.lights = {{{1, 2, 6}, {30, 30, 30}}};
  const double polar[] = {4, 18, 30}, pi = 3.14159265358979323846;
  for (int k = 0; k < 9; ++k) {
    const double th = polar[k % 3] * pi / 180, ph = k * 137.5 * pi / 180;
    const Eigen::Vector3d eye(6 * std::sin(th) * std::cos(ph), 6 * std::sin(th) * std::sin(ph),
                              s.z0 + 6 * std::cos(th));
    lfm::CameraView cam = lfm::look_at_camera(eye, {0, 0, s.z0}, {0, 1, 0}, 60, 96, 96);
    cam.k1 = -0.12;
    cam.k2 = 0.02;
    cam.p1 = 0.002;
    s.calib.views.push_back(cam);
    s.images.push_back(image_of(96, 96, [&](int x, int y) {
      const Eigen::Vector3d d = cam.ray_direction({double(x), double(y)});
      const Eigen::Vector3d c = cam.center();
      return s.truth(c + (s.z0 - c.z()) / d.z() * d);
    }));
  }
  return s;
}

}  // namespace

TEST_CASE("diffuse case: texels match albedo x shading within the bilinear error, and every "
          "column of every matrix is the same") {
  const DiffuseScene s = diffuse_scene();
  std::vector<std::vector<double>> curv;
  for (const auto& img : s.images) curv.push_back(curvature_map(img));
  double tol = 0;  // the largest local bound, for the matrix comparisons below
  for (std::size_t u = 0; u < s.images.size(); ++u)
    for (double k : curv[u]) tol = std::max(tol, kBilinearBoundSafety * k / 8 + kFloatSampleTolerance);
  const lfm::VertexFrames frames = lfm::GenVerInfo(s.mesh);
  const lfm::Visibility vis = visibility_of(s.mesh, s.calib);
  lfm::ResampleOptions o;
  o.view_resolution = 16;
  // Largest ratio of a texel's error to its local bilinear bound (<= 1: within the bound).
  auto worst_ratio = [&](const lfm::ResampledLightField& lf) {
    double worst = 0;
    for (std::size_t t = 0; t < lf.textures.size(); ++t) {
      const lfm::TriangleTexture& tex = lf.textures[t];
      const auto& tri = s.mesh.triangles[t];
      for (int k = 0; k < tex.texels(); ++k) {
        const auto ij = lfm::texel_coords(k, tex.size);
        const auto w = lfm::texel_hat_weights(ij[0], ij[1], tex.size);
        const Eigen::Vector3d p = w[0] * s.mesh.vertices[tri[0]] + w[1] * s.mesh.vertices[tri[1]] +
                                  w[2] * s.mesh.vertices[tri[2]];
        const Eigen::Vector3d want = s.truth(p);
        for (std::size_t slot = 0; slot < tex.views.size(); ++slot) {
          const int u = tex.views[slot];
          const Eigen::Vector2d uv = *s.calib.views[u].project(p);  // the true lens
          const double bound = local_bilinear_bound(s.images[u], curv[u], uv.x(), uv.y());
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(tex.texture(static_cast<int>(slot))[k * 3 + c] - want[c]) / bound);
        }
      }
    }
    return worst;
  };
  const lfm::ResampledLightField lf =
      lfm::ResampleLF(s.mesh, frames, s.calib, vis, [&](int u) { return s.images[u]; }, o);
  REQUIRE(lf.diag.samples > 100000);
  const double ratio = worst_ratio(lf);
  MESSAGE("worst texel error / local bilinear bound: " << ratio << "; largest bound " << tol);
  CHECK(ratio <= 1.0);

  // The same images resampled as if the lenses had no distortion are off by far more than the
  // bound: the comparison above can see a projection error of a fraction of a pixel.
  lfm::Calibration pinhole = s.calib;
  for (auto& v : pinhole.views) v.k1 = v.k2 = v.p1 = 0;
  const lfm::ResampledLightField wrong = lfm::ResampleLF(
      s.mesh, frames, pinhole, visibility_of(s.mesh, pinhole), [&](int u) { return s.images[u]; }, o);
  const double wrong_ratio = worst_ratio(wrong);
  MESSAGE("without distortion: " << wrong_ratio);
  CHECK(wrong_ratio > 4.0);

  // Columns: each is hat x (a blend of views, each within tol of the truth).
  const lfm::Decomposition d = lfm::CalcDecomp(lf, 2);
  int multi_column = 0;
  for (const lfm::LightFieldMatrix& m : d.matrices) {
    if (m.column_count() < 2) continue;
    ++multi_column;
    double spread = 0;
    for (const auto& ch : m.channel)
      for (Eigen::Index c = 1; c < ch.cols(); ++c)
        spread = std::max(spread, static_cast<double>((ch.col(c) - ch.col(0)).cwiseAbs().maxCoeff()));
    CHECK(spread <= 2 * tol);
    // ... and each row holds hat x truth.
    for (Eigen::Index r = 0; r < m.row_count(); ++r) {
      const auto& row = m.rows[r];
      const auto& tri = s.mesh.triangles[row.triangle];
      const auto w = lfm::texel_hat_weights(lfm::texel_coords(row.texel, lf.textures[row.triangle].size)[0],
                                            lfm::texel_coords(row.texel, lf.textures[row.triangle].size)[1],
                                            lf.textures[row.triangle].size);
      const Eigen::Vector3d p = w[0] * s.mesh.vertices[tri[0]] + w[1] * s.mesh.vertices[tri[1]] +
                                w[2] * s.mesh.vertices[tri[2]];
      const Eigen::Vector3d want = row.hat * s.truth(p);
      for (int c = 0; c < 3; ++c) CHECK(std::abs(m.channel[c](r, 0) - want[c]) <= tol);
    }
  }
  CHECK(multi_column >= 20);
}

TEST_CASE("resampling is byte-identical whatever the thread count") {
  const DiffuseScene s = diffuse_scene();
  const lfm::VertexFrames frames = lfm::GenVerInfo(s.mesh);
  const lfm::Visibility vis = visibility_of(s.mesh, s.calib);
  const fs::path dir = fs::temp_directory_path() / ("lfm_resampling_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<std::string> bytes;
  for (int threads : {1, 3}) {
    for (lfm::Partition p : {lfm::Partition::vertex_centred, lfm::Partition::triangle_centred}) {
      lfm::ResampleOptions o;
      o.threads = threads;
      o.partition = p;
      o.view_resolution = 8;
      const lfm::ResampledLightField lf =
          lfm::ResampleLF(s.mesh, frames, s.calib, vis, [&](int u) { return s.images[u]; }, o);
      std::string name = "t";
      name += std::to_string(threads);
      name += ".lfr";
      const fs::path f = dir / name;
      lfm::write_resampled(lf, f);
      bytes.push_back(lfm::read_file(f));
    }
  }
  fs::remove_all(dir);
  CHECK(bytes[0] == bytes[2]);
  CHECK(bytes[1] == bytes[3]);
  CHECK(bytes[0] != bytes[1]);
}
