// ReadCalibFile / WriteCalibFile (calibration.h), the camera model, and image IO (image_io.h).
#include "ref/base/image_io.h"
#include "ref/scene/calibration.h"

#include <doctest/doctest.h>

#include "temp_dir.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using lfm::Calibration;
using lfm::CameraView;

namespace {

double rand01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string parse_error(const std::string& text) {
  try {
    lfm::parse_calibration(text, "cams.txt");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

const std::string kGood =
    "lfm-calibration 1\n"
    "camera a.png\n"
    "size 640 480\n"
    "intrinsics 800 820 320 240 0.5\n"
    "distortion 0.1 0.01 0.001 0.002 0.001\n"
    "rotation 1 0 0 0 1 0 0 0 1\n"
    "translation 0.1 0.2 0\n";

}  // namespace

TEST_CASE("write -> read is exact, bit for bit, and write(read(write)) is the same text") {
  std::mt19937_64 g(2024);
  Calibration c;
  for (int i = 0; i < 20; ++i) {
    CameraView v;
    v.image = "images/view " + std::to_string(i) + ".png";  // a space in the name is kept
    v.width = 100 + i;
    v.height = 50 + 3 * i;
    v.fx = 300 + 500 * rand01(g);
    v.fy = 300 + 500 * rand01(g);
    v.cx = 100 * rand01(g);
    v.cy = 100 * rand01(g);
    v.skew = rand01(g) - 0.5;
    v.k1 = rand01(g) - 0.5, v.k2 = 0.1 * rand01(g), v.p1 = 1e-3 * rand01(g);
    v.p2 = -1e-3 * rand01(g), v.k3 = 1e-5 * rand01(g);
    Eigen::Quaterniond q(rand01(g) - 0.5, rand01(g) - 0.5, rand01(g) - 0.5, rand01(g) - 0.5);
    v.R = q.normalized().toRotationMatrix();
    v.t = Eigen::Vector3d(rand01(g) * 20 - 10, rand01(g) * 1e-8, rand01(g) * 1e6);
    c.views.push_back(v);
  }
  TempDir d;
  const std::string path = (d.path / "calibration.txt").string();
  lfm::WriteCalibFile(c, path);
  const Calibration back = lfm::ReadCalibFile(path);
  REQUIRE(back.views.size() == c.views.size());
  for (std::size_t i = 0; i < c.views.size(); ++i) {
    const CameraView &a = c.views[i], &b = back.views[i];
    CHECK(a.image == b.image);
    CHECK(a.width == b.width);
    CHECK(a.height == b.height);
    const double va[] = {a.fx, a.fy, a.cx, a.cy, a.skew, a.k1, a.k2, a.p1, a.p2, a.k3};
    const double vb[] = {b.fx, b.fy, b.cx, b.cy, b.skew, b.k1, b.k2, b.p1, b.p2, b.k3};
    for (int k = 0; k < 10; ++k) CHECK(same_bits(va[k], vb[k]));
    for (int k = 0; k < 9; ++k) CHECK(same_bits(a.R(k / 3, k % 3), b.R(k / 3, k % 3)));
    for (int k = 0; k < 3; ++k) CHECK(same_bits(a.t[k], b.t[k]));
  }
  CHECK(lfm::format_calibration(back) == lfm::format_calibration(c));
}

TEST_CASE("projection with distortion equals the hand-computed value") {
  const Calibration c = lfm::parse_calibration(kGood, "cams.txt");
  REQUIRE(c.views.size() == 1);
  const CameraView& v = c.views[0];
  // X_cam = (0.3, 0.1, 2): x = 0.15, y = 0.05, r^2 = 0.025,
  // radial = 1 + 0.1 r^2 + 0.01 r^4 + 0.001 r^6 = 1.002506265625
  // xd = 0.15 radial + 2 (0.001)(0.15)(0.05) + 0.002 (0.025 + 2 (0.0225)) = 0.15053093984375
  // yd = 0.05 radial + 0.001 (0.025 + 2 (0.0025)) + 2 (0.002)(0.15)(0.05) = 0.05018531328125
  // u = 800 xd + 0.5 yd + 320 = 440.449844531640625,  v = 820 yd + 240 = 281.151956890625
  const auto p = v.project(Eigen::Vector3d(0.2, -0.1, 2));
  REQUIRE(p.has_value());
  CHECK(p->x() == doctest::Approx(440.449844531640625).epsilon(1e-14));
  CHECK(p->y() == doctest::Approx(281.151956890625).epsilon(1e-14));
  const Eigen::Vector2d d = v.distort({0.15, 0.05});
  CHECK(d.x() == doctest::Approx(0.15053093984375).epsilon(1e-14));
  CHECK(d.y() == doctest::Approx(0.05018531328125).epsilon(1e-14));
  // Behind the camera: no projection.
  CHECK(!v.project(Eigen::Vector3d(0, 0, -1)).has_value());
  // Without distortion: the plain pinhole u = fx x + skew y + cx.
  CameraView pin = v;
  pin.k1 = pin.k2 = pin.p1 = pin.p2 = pin.k3 = 0;
  const auto q = pin.project(Eigen::Vector3d(0.2, -0.1, 2));
  CHECK(q->x() == doctest::Approx(800 * 0.15 + 0.5 * 0.05 + 320).epsilon(1e-15));
  CHECK(q->y() == doctest::Approx(820 * 0.05 + 240).epsilon(1e-15));
}

TEST_CASE("undistortion inverts distortion - rays go through their pixels") {
  const CameraView v = lfm::parse_calibration(kGood, "cams.txt").views[0];
  std::mt19937_64 g(99);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d uv(640 * rand01(g), 480 * rand01(g));
    const Eigen::Vector2d xy = v.normalized_from_pixel(uv);
    CHECK((v.pixel_from_normalized(xy) - uv).norm() < 1e-9);
    const Eigen::Vector3d X = v.center() + 3.7 * v.ray_direction(uv);
    CHECK((*v.project(X) - uv).norm() < 1e-8);
  }
}

TEST_CASE("look_at_camera: the convention (x right, y down, z forward)") {
  const CameraView v = lfm::look_at_camera({0, 0, 10}, {0, 0, 0}, {0, 1, 0}, 90, 101, 51);
  CHECK((v.center() - Eigen::Vector3d(0, 0, 10)).norm() < 1e-12);
  CHECK(std::abs(v.R.determinant() - 1) < 1e-12);
  const auto c = v.project({0, 0, 0});
  CHECK(c->x() == doctest::Approx(50.0));  // (W - 1) / 2: pixel centres at integers
  CHECK(c->y() == doctest::Approx(25.0));
  CHECK(v.project({1, 0, 0})->x() > 50);   // world +x is to the right
  CHECK(v.project({0, 1, 0})->y() < 25);   // world up is up in the image (smaller v)
  // 90 degrees over the width: a point at 45 degrees lands on the image's edge (u = W/2 + cx).
  CHECK(v.project({10, 0, 0})->x() == doctest::Approx(50.0 + 50.5));
}

TEST_CASE("calibration errors name the file, the line and what is wrong") {
  std::string e = parse_error("lfm-calibration 2\n");
  CHECK(contains(e, "cams.txt:1:"));
  CHECK(contains(e, "header"));
  std::string t = kGood;
  t.replace(t.find("820"), 3, "8x0");
  e = parse_error(t);
  CHECK(contains(e, "cams.txt:4:"));
  CHECK(contains(e, "'8x0'"));
  t = kGood;
  t.replace(t.find("translation 0.1 0.2 0\n"), 22, "");
  e = parse_error(t);
  CHECK(contains(e, "cams.txt:2:"));
  CHECK(contains(e, "translation"));
  e = parse_error(kGood + "size 3 3\n");
  CHECK(contains(e, "cams.txt:8:"));
  CHECK(contains(e, "second 'size'"));
  t = kGood;
  t.replace(t.find("rotation 1 0 0"), 14, "rotation 2 0 0");
  e = parse_error(t);
  CHECK(contains(e, "cams.txt:6:"));
  CHECK(contains(e, "orthonormal"));
  e = parse_error(kGood + "fov 3\n");
  CHECK(contains(e, "unknown keyword 'fov'"));
  e = parse_error(kGood + "intrinsics 1 2 3\n");
  CHECK(contains(e, "cams.txt:8:"));
  t = kGood;
  t.replace(t.find("0.002"), 5, "nan");
  CHECK(contains(parse_error(t), "not a finite number"));
  CHECK(contains(parse_error("# only a comment\n"), "empty file"));
  try {
    lfm::ReadCalibFile("/nonexistent/cams.txt");
    CHECK(false);
  } catch (const std::exception& ex) {
    CHECK(contains(ex.what(), "/nonexistent/cams.txt"));
  }
}

TEST_CASE("images: 8-bit PNG and BMP exact, EXR floats exact, errors name the file") {
  TempDir d;
  std::mt19937_64 g(5);
  lfm::ImageU8 img{17, 9, 3, {}};
  for (int i = 0; i < 17 * 9 * 3; ++i) img.pixels.push_back(static_cast<std::uint8_t>(g() & 255));
  for (const char* name : {"a.png", "a.bmp"}) {
    const std::string p = (d.path / name).string();
    lfm::write_image(p, img);
    const lfm::Image back = lfm::read_image(p);
    REQUIRE(back.width == 17);
    REQUIRE(back.height == 9);
    REQUIRE(back.channels == 3);
    // OpenImageIO scales by 1/255 in float: k / 255 within a float rounding, and the byte
    // comes back exactly.
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
      REQUIRE(std::abs(back.pixels[i] - img.pixels[i] / 255.0) < 1e-7);
      REQUIRE(std::lround(back.pixels[i] * 255.0) == img.pixels[i]);
    }
  }
  lfm::Image f{5, 4, 3, {}};
  for (int i = 0; i < 60; ++i) f.pixels.push_back(static_cast<float>(rand01(g)));
  const std::string exr = (d.path / "f.exr").string();
  lfm::write_image(exr, f);
  const lfm::Image fb = lfm::read_image(exr);
  CHECK(fb.pixels == f.pixels);
  // Atomic writes leave no temporary file behind.
  int files = 0;
  for (const auto& e : fs::directory_iterator(d.path)) files += e.is_regular_file();
  CHECK(files == 3);
  try {
    lfm::read_image((d.path / "missing.png").string());
    CHECK(false);
  } catch (const std::exception& e) {
    CHECK(contains(e.what(), "missing.png"));
  }
  std::ofstream((d.path / "junk.png").string()) << "not a png";
  try {
    lfm::read_image((d.path / "junk.png").string());
    CHECK(false);
  } catch (const std::exception& e) {
    CHECK(contains(e.what(), "junk.png"));
  }
}

TEST_CASE("sRGB transfer function: known values and inverse") {
  CHECK(lfm::srgb_encode(0.0) == 0.0);
  CHECK(lfm::srgb_encode(1.0) == 1.0);
  CHECK(lfm::srgb_encode(0.002) == doctest::Approx(12.92 * 0.002));
  CHECK(lfm::srgb_encode(0.5) == doctest::Approx(0.735356983).epsilon(1e-8));
  CHECK(lfm::linear_to_srgb8(0.5) == 188);
  CHECK(lfm::linear_to_srgb8(-1.0) == 0);
  CHECK(lfm::linear_to_srgb8(7.0) == 255);
  for (int k = 0; k <= 255; ++k) CHECK(lfm::linear_to_srgb8(lfm::srgb_decode(k / 255.0)) == k);
}
