// The emulated scanner (capture.h), its materials (material.h) and case files (case.h).
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/pipeline/pipeline.h"
#include "ref/scanner/capture.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/material.h"
#include "ref/scene/mesh.h"

#include <doctest/doctest.h>

#include "temp_dir.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string case_path(const std::string& name) { return std::string(LFM_SOURCE_DIR) + "/cases/" + name; }

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

std::string case_error(const std::string& json) {
  TempDir d("case");
  fs::copy_file(case_path("meshes/cube.obj"), d.path / "cube.obj");
  const std::string p = (d.path / "bad.json").string();
  std::ofstream(p) << json;
  try {
    lfm::read_case(p);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// The floats of an 8-bit image as the resampling converts a held photograph's bytes.
lfm::Image byte_values(const lfm::ImageU8& q) {
  lfm::Image f{q.width, q.height, q.channels, {}};
  for (std::uint8_t k : q.pixels) f.pixels.push_back(static_cast<float>(k) * lfm::kByteValueScale);
  return f;
}

}  // namespace

TEST_CASE("capture is byte-identical across runs and thread counts - the folder is complete") {
  const lfm::Case c = lfm::read_case(case_path("cube.json"));
  TempDir a("a"), b("b"), e("e");
  lfm::capture(c, a.path.string(), 1);
  lfm::capture(c, b.path.string(), 2);
  lfm::capture(c, e.path.string(), 2);
  int files = 0;
  for (const auto& f : fs::recursive_directory_iterator(a.path)) {
    if (!f.is_regular_file()) continue;
    const fs::path rel = fs::relative(f.path(), a.path);
    INFO(rel.string());
    const std::string bytes = lfm::read_file(f.path());
    CHECK(bytes == lfm::read_file(b.path / rel));
    CHECK(bytes == lfm::read_file(e.path / rel));
    ++files;
  }
  CHECK(files == 24 + 2);
  // Readable as a real capture: the calibration names existing images of the stated size,
  // and the mesh is the case's mesh.
  const lfm::Calibration calib = lfm::ReadCalibFile((a.path / "calibration.txt").string());
  REQUIRE(calib.views.size() == 24);
  for (const auto& v : calib.views) {
    const lfm::Image img = lfm::read_image((a.path / v.image).string());
    CHECK(img.width == v.width);
    CHECK(img.height == v.height);
    CHECK(img.channels == 3);
    CHECK(std::abs((v.center() - lfm::bounds(lfm::ParseSDF(c.mesh_path)).center()).norm() - 8.0) < 1e-9);
  }
  const lfm::Mesh m0 = lfm::ParseSDF(c.mesh_path);
  const lfm::Mesh m1 = lfm::ParseSDF((a.path / "mesh.obj").string());
  CHECK(m0.vertices == m1.vertices);
  CHECK(m0.triangles == m1.triangles);
}

TEST_CASE("the photographs a capture keeps equal its PNGs read back, bit for bit") {
  // Every 8-bit value: k * kByteValueScale, the resampling's conversion of a held photograph,
  // is read_image's (OpenImageIO's k * (1/255)).
  TempDir d("keep");
  lfm::ImageU8 all{256, 1, 3, {}};
  for (int k = 0; k < 256; ++k)
    for (int c = 0; c < 3; ++c) all.pixels.push_back(static_cast<std::uint8_t>(k));
  lfm::write_image((d.path / "all.png").string(), all);
  const lfm::Image back = lfm::read_image((d.path / "all.png").string());
  const lfm::Image mine = byte_values(all);
  REQUIRE(back.pixels.size() == mine.pixels.size());
  CHECK(std::memcmp(back.pixels.data(), mine.pixels.data(), back.pixels.size() * sizeof(float)) == 0);
  // The cube's kept photographs against their files.
  const lfm::Case c = lfm::read_case(case_path("cube.json"));
  std::vector<lfm::ImageU8> kept;
  lfm::capture(lfm::make_scene(c), c, (d.path / "cap").string(), 2, false, &kept);
  const lfm::Calibration calib = lfm::ReadCalibFile((d.path / "cap/calibration.txt").string());
  REQUIRE(kept.size() == calib.views.size());
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const lfm::Image file = lfm::read_image((d.path / "cap" / calib.views[i].image).string());
    const lfm::Image held = byte_values(kept[i]);
    CHECK(file.width == held.width);
    CHECK(file.channels == held.channels);
    REQUIRE(file.pixels.size() == held.pixels.size());
    CHECK(std::memcmp(file.pixels.data(), held.pixels.data(), file.pixels.size() * sizeof(float)) == 0);
  }
  // The pipeline: a case resampled from the photographs it kept, and the same capture folder
  // read from its files, give the same samples.
  const lfm::PipelineInput in = lfm::read_input(case_path("cube.json"), d.path / "p", 2, false);
  REQUIRE(in.photographs);
  lfm::ResampleOptions o;
  o.threads = 2;
  const lfm::ResampledLightField held = lfm::resample_input(in, o);
  CHECK(in.photographs->take(0).pixels.empty());  // taken by the resampling
  const lfm::ResampledLightField read = lfm::resample_input(lfm::read_capture(d.path / "p"), o);
  REQUIRE(held.textures.size() == read.textures.size());
  for (std::size_t t = 0; t < held.textures.size(); ++t) CHECK(held.textures[t].samples == read.textures[t].samples);
  CHECK(held.value_min == read.value_min);
  CHECK(held.value_max == read.value_max);
}

TEST_CASE("the CLI capture and truth of a rig camera reproduce the captured image exactly") {
  TempDir d("cli");
  const std::string out = (d.path / "cap").string();
  const std::string exe = LFM_EXE;
  REQUIRE(std::system((exe + " capture " + case_path("single-triangle.json") + " --out " + out +
                       " --threads 2 > /dev/null").c_str()) == 0);
  const std::string truth = (d.path / "t3.png").string();
  REQUIRE(std::system((exe + " truth " + case_path("single-triangle.json") + " --camera 3 --out " +
                       truth).c_str()) == 0);
  CHECK(lfm::read_file(truth) == lfm::read_file(fs::path(out) / "images/view_0003.png"));
  // A named held-out camera renders, an unknown one is an error naming the choices.
  REQUIRE(std::system((exe + " truth " + case_path("single-triangle.json") +
                       " --camera straight --out " + (d.path / "s.exr").string()).c_str()) == 0);
  CHECK(lfm::read_image((d.path / "s.exr").string()).width == 32);
  CHECK(std::system((exe + " truth " + case_path("single-triangle.json") + " --camera nope --out " +
                     (d.path / "n.png").string() + " 2> " + (d.path / "err.txt").string()).c_str()) != 0);
  CHECK(contains(lfm::read_file(d.path / "err.txt"), "straight"));
}

TEST_CASE("rendered pixels equal the material at the exact surface point") {
  // One triangle in z = 0 seen straight on; constant albedo, Blinn-Phong, one light.
  lfm::Scene s;
  s.mesh.vertices = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  s.mesh.triangles = {{0, 1, 2}};
  s.frames = lfm::GenVerInfo(s.mesh);
  s.material.pattern = lfm::AlbedoPattern::constant;
  s.material.albedo_a = {0.5, 0.4, 0.3};
  s.material.gloss = lfm::GlossModel::blinn_phong;
  s.material.specular = {0.2, 0.2, 0.2};
  s.material.shininess = 10;
  s.material.lights = {{{0.5, 0.5, 3}, {20, 20, 20}}};
  s.background = {0.1, 0.2, 0.3};
  const lfm::CameraView v = lfm::look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40, 48, 48);
  const lfm::EncodedImage img = lfm::render_view(s, v);
  const lfm::ImageU8 q = img.to_u8();
  int inside = 0, outside = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      // Independent geometry: the ray through each sample meets z = 0 at t = -C.z / d.z.
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int hits = 0;
      for (const auto& o : lfm::kSupersamplePattern) {
        const Eigen::Vector3d d = v.ray_direction({x + o[0], y + o[1]});
        const Eigen::Vector3d P = v.center() + (-v.center().z() / d.z()) * d;
        // Inside the triangle (-1,-1) (1,-1) (0,1): y >= -1, y <= 1 - 2|x|.
        const bool in = P.y() >= -1 && P.y() <= 1 - 2 * std::abs(P.x());
        hits += in;
        sum += in ? lfm::shade(s.material, P, {0, 0, 1}, (v.center() - P).normalized(), {})
                  : s.background;
      }
      if (hits != 0 && hits != 4) continue;  // edge pixels: the coverage test is the renderer's
      const Eigen::Vector3d avg = sum / 4;
      for (int k = 0; k < 3; ++k) {
        const int expect = static_cast<int>(std::lround(lfm::srgb_encode(avg[k]) * 255));
        REQUIRE(std::abs(q.pixels[(y * 48 + x) * 3 + k] - expect) <= 1);
      }
      (hits ? inside : outside)++;
    }
  // The triangle (area 2 at distance 4, fov 40 over 48 px) covers about 2 * (fx / 4)^2 pixels.
  const double expected_area = 2 * std::pow(v.fx / 4, 2);
  CHECK(inside > 0.8 * expected_area);
  CHECK(inside < 1.1 * expected_area);
  CHECK(outside > 0);
}

TEST_CASE("materials: Lambert, Blinn-Phong and Ward against hand-computed values") {
  lfm::Material m;
  m.pattern = lfm::AlbedoPattern::constant;
  m.albedo_a = {0.6, 0.6, 0.6};
  m.lights = {{{0, 0, 2}, {8, 8, 8}}};
  const Eigen::Vector3d P(0, 0, 0), n(0, 0, 1);
  // Light straight above at distance 2: E = 8 / 4 = 2, n.l = 1.
  CHECK(lfm::shade(m, P, n, n, {})[0] == doctest::Approx(2 * 0.6 / kPi));
  // Shadowed light: nothing but ambient. A view behind the shading normal (n . v <= 0, as near
  // a silhouette where the interpolated normal turns away while the face looks at the camera)
  // is still lit: facing is the caller's (geometric) decision, the diffuse term does not
  // depend on v, so there is no dark rim (material.h).
  m.ambient = {0.1, 0.1, 0.1};
  CHECK(lfm::shade(m, P, n, n, {0})[0] == doctest::Approx(0.06));
  CHECK(lfm::shade(m, P, n, -n, {})[0] == doctest::Approx(0.06 + 2 * 0.6 / kPi));
  m.ambient = {0, 0, 0};
  // Continuous across n . v = 0 for every lobe (Ward's n . v clamped at kMinViewCosine).
  m.specular = {0.5, 0.5, 0.5};
  m.lights = {{{1, 0, 2}, {8, 8, 8}}};
  for (const lfm::GlossModel g : {lfm::GlossModel::none, lfm::GlossModel::blinn_phong, lfm::GlossModel::ward}) {
    m.gloss = g;
    const Eigen::Vector3d above = Eigen::Vector3d(-1, 0, 1e-3).normalized();
    const Eigen::Vector3d below = Eigen::Vector3d(-1, 0, -1e-3).normalized();
    const double a = lfm::shade(m, P, n, above, {})[0], b = lfm::shade(m, P, n, below, {})[0];
    CAPTURE(static_cast<int>(g));
    CHECK(std::isfinite(a));
    CHECK(std::abs(a - b) <= 1e-3 * a);
  }
  m.lights = {{{0, 0, 2}, {8, 8, 8}}};
  m.gloss = lfm::GlossModel::none;
  // Blinn-Phong, view at 60 degrees in the x-z plane: h at 30 degrees, n.h = cos 30.
  m.gloss = lfm::GlossModel::blinn_phong;
  m.specular = {0.5, 0.5, 0.5};
  m.shininess = 20;
  const Eigen::Vector3d view(std::sin(kPi / 3), 0, std::cos(kPi / 3));
  const double bp = 0.5 * (20 + 8) / (8 * kPi) * std::pow(std::cos(kPi / 6), 20);
  CHECK(lfm::shade(m, P, n, view, {})[0] == doctest::Approx(2 * (0.6 / kPi + bp)).epsilon(1e-12));
  // Ward (isotropic): tan^2(30 deg) = 1/3, sqrt(n.l n.v) = sqrt(0.5).
  m.gloss = lfm::GlossModel::ward;
  m.roughness = 0.3;
  const double ward = 0.5 * std::exp(-(1.0 / 3) / 0.09) / (4 * kPi * 0.09 * std::sqrt(0.5));
  CHECK(lfm::shade(m, P, n, view, {})[0] == doctest::Approx(2 * (0.6 / kPi + ward)).epsilon(1e-12));
  // Albedo patterns.
  m.pattern = lfm::AlbedoPattern::sines;
  m.albedo_a = {0, 0, 0};
  m.albedo_b = {1, 1, 1};
  m.pattern_scale = 4;
  CHECK(lfm::albedo_at(m, {1, 1, 1})[0] == doctest::Approx(1.0));  // sin(pi/2)^3 = 1
  CHECK(lfm::albedo_at(m, {1, 1, 3})[0] == doctest::Approx(0.0));  // one factor sin(3pi/2) = -1
  m.pattern = lfm::AlbedoPattern::checker;
  m.pattern_scale = 1;
  CHECK(lfm::albedo_at(m, {0.5, 0.5, 0.5})[0] != lfm::albedo_at(m, {1.5, 0.5, 0.5})[0]);
  CHECK(lfm::albedo_at(m, {0.5, 0.5, 0.5})[0] == lfm::albedo_at(m, {1.5, 1.5, 0.5})[0]);
}

TEST_CASE("self-shadowing: the occluder darkens the plate behind it, nothing else") {
  const lfm::Case c = lfm::read_case(case_path("occluder.json"));
  lfm::Scene lit = lfm::make_scene(c);
  REQUIRE(lit.shadows);
  lfm::Scene unlit = lit;
  unlit.shadows.reset();
  // From low on the left the plate under the occluder (x in [1, 3.4] is in its shadow for the
  // light at (-2, 1, 6)) is in view below the occluder's edge.
  const lfm::CameraView v = lfm::look_at_camera({-6, 0, 2}, {1.5, 0, 0}, {0, 1, 0}, 30, 64, 64);
  const lfm::ImageU8 a = lfm::render_view(lit, v).to_u8(), b = lfm::render_view(unlit, v).to_u8();
  auto pix = [&](const lfm::ImageU8& im, const Eigen::Vector3d& X) {
    const Eigen::Vector2d p = *v.project(X);
    REQUIRE((p.x() > 2 && p.x() < 61 && p.y() > 2 && p.y() < 61));
    return im.pixels[(static_cast<int>(std::lround(p.y())) * 64 + static_cast<int>(std::lround(p.x()))) * 3];
  };
  CHECK(pix(a, {1.5, 0.2, 0}) < pix(b, {1.5, 0.2, 0}));    // in the shadow
  CHECK(pix(a, {-1.5, 0.2, 0}) == pix(b, {-1.5, 0.2, 0}));  // in the light
}

TEST_CASE("rig: Fibonacci placement at the distance, hemisphere above, distinct cameras") {
  lfm::Case c = lfm::read_case(case_path("bunny.json"));
  const lfm::Mesh mesh = lfm::ParseSDF(c.mesh_path);
  const Eigen::Vector3d target = lfm::bounds(mesh).center();
  for (auto layout : {lfm::RigLayout::sphere, lfm::RigLayout::hemisphere}) {
    c.rig.layout = layout;
    const auto views = lfm::rig_cameras(c, mesh);
    REQUIRE(views.size() == 300);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double min_sep = 1e9;
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Eigen::Vector3d d = views[i].center() - target;
      CHECK(d.norm() == doctest::Approx(30.0));
      if (layout == lfm::RigLayout::hemisphere) CHECK(d.y() > 0);
      mean += d / 30.0;
      CHECK(views[i].project(target)->x() == doctest::Approx(255.5));
      for (std::size_t j = 0; j < i; ++j)
        min_sep = std::min(min_sep, (views[j].center() - views[i].center()).norm());
    }
    // A Fibonacci lattice is nearly uniform: no two of 300 points closer than half the mean
    // spacing sqrt(4 pi / 300) (on the unit sphere, times the distance).
    CHECK(min_sep > 0.5 * 30 * std::sqrt(4 * kPi / 300) * (layout == lfm::RigLayout::sphere ? 1 : 0.7));
    if (layout == lfm::RigLayout::sphere) CHECK(mean.norm() / 300 < 0.01);
    CHECK(views[7].image == "images/view_0007.png");
  }
}

TEST_CASE("case errors name the file and the key") {
  const std::string base = R"({"mesh": "cube.obj", "material": {}, "rig": {"count": 3, "distance": 5, "fov_deg": 40, "width": 8, "height": 8}})";
  CHECK(case_error(base).empty());
  std::string e = case_error(R"({"mesh": "cube.obj", "material": {}, "rig": {"count": "x", "distance": 5, "fov_deg": 40, "width": 8, "height": 8}})");
  CHECK(contains(e, "bad.json"));
  CHECK(contains(e, "rig.count"));
  e = case_error(R"({"mesh": "nothere.obj", "material": {}, "rig": {}})");
  CHECK(contains(e, "'mesh'"));
  CHECK(contains(e, "nothere.obj"));
  e = case_error(R"({"mesh": "cube.obj", "material": {"glos": {}}, "rig": {}})");
  CHECK(contains(e, "material.glos"));
  CHECK(contains(e, "unknown key"));
  e = case_error(R"({"mesh": "cube.obj", "material": {"gloss": {"model": "phong"}}, "rig": {}})");
  CHECK(contains(e, "material.gloss.model"));
  e = case_error(R"({"mesh": "cube.obj", "material": {"lights": [{"position": [1, 2]}]}, "rig": {}})");
  CHECK(contains(e, "material.lights[0].position"));
  e = case_error(R"({"mesh": "cube.obj", "material": {}, "rig": {"count": 3, "distance": 5, "fov_deg": 40, "width": 8, "height": 8}, "render_cameras": [{"position": [1, 2, 3]}]})");
  CHECK(contains(e, "render_cameras[0].name"));
  CHECK(contains(case_error("{ not json"), "not valid JSON"));
  // A number beyond double is nlohmann's out_of_range (406), not a parse_error (found by fuzzing).
  CHECK(contains(case_error(R"({"mesh": "cube.obj", "background": [9.99e50001, 0, 0]})"), "not valid JSON"));
  // Every shipped case reads.
  for (const char* name : {"bunny.json", "cube.json", "single-triangle.json", "occluder.json"})
    CHECK_NOTHROW(lfm::read_case(case_path(name)));
}
