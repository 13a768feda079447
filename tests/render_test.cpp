// The viewer (render.h): clip-space positions against the calibration's pinhole, the depth
// range, resized cameras, the draw list of a frame (pass per plan pass, the texture-coordinate
// formulas on a hand-computed triangle), the faults, determinism across threads and executors,
// the float ideal against the exact profile, and plan_coverage against what the rasterizer
// actually wrote. The cube case (captured and processed in ~0.2 s) gives a real bundle.
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/base/framebuffer_image.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/bc1_faults.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"

#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using lfm::raster::Blend;

double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }
double uniform(std::mt19937_64& g, double lo, double hi) { return lo + (hi - lo) * unit(g); }

// Window coordinates of a clip position (GL 13.8.1 with glViewport(0, 0, W, H)), in double.
Eigen::Vector2d window_of(const lfm::raster::ClipPosition& p, int W, int H) {
  return {(static_cast<double>(p.x) / p.w + 1) * W / 2, (static_cast<double>(p.y) / p.w + 1) * H / 2};
}

// A random camera: look_at from a random eye, anisotropic focal lengths, skew and a principal
// point away from the centre.
lfm::CameraView random_camera(std::mt19937_64& g) {
  const Eigen::Vector3d eye(uniform(g, -8, 8), uniform(g, -8, 8), uniform(g, 3, 9));
  const Eigen::Vector3d target(uniform(g, -1, 1), uniform(g, -1, 1), uniform(g, -1, 1));
  const Eigen::Vector3d up = Eigen::Vector3d(uniform(g, -1, 1), uniform(g, -1, 1), uniform(g, -1, 1)).normalized();
  const int W = 16 + static_cast<int>(g() % 1000), H = 16 + static_cast<int>(g() % 1000);
  lfm::CameraView c = lfm::look_at_camera(eye, target, up, uniform(g, 20, 90), W, H);
  c.fy *= uniform(g, 0.8, 1.25);
  c.skew = uniform(g, -0.05, 0.05) * c.fx;
  c.cx += uniform(g, -0.25, 0.25) * W;
  c.cy += uniform(g, -0.25, 0.25) * H;
  return c;
}

// A world point that the camera sees at pixel (u, v) and depth z (inverse of the pinhole).
Eigen::Vector3d point_at(const lfm::CameraView& c, double u, double v, double z) {
  const double y = (v - c.cy) / c.fy, x = (u - c.cx - c.skew * y) / c.fx;
  return c.R.transpose() * (Eigen::Vector3d(x * z, y * z, z) - c.t);
}

// Clip-space positions are rounded once to float: a window coordinate of magnitude up to
// ~2 W carries ~2 W 2^-24 of rounding (1.2e-4 px at W = 1000); the issue asks for 1e-3 px.
constexpr double kWindowTolPx = 1e-3;

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("lfm_render_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The cube case through the pipeline (capture, resample, factorize, tile), svd K = 2: negative
// parts, subtractive passes, two terms for swap-term-textures. Size classes {4, 8, 16} and an
// 8 x 8 view map keep it at ~0.2 s. A visible background colour so that background pixels show.
lfm::Bundle cube_bundle(lfm::factor::Method method = lfm::factor::Method::svd) {
  const fs::path dir = temp_dir("cube");
  lfm::ProcessOptions po;
  po.resample.sizes = {4, 8, 16};
  po.resample.view_resolution = 8;
  po.resample.threads = 2;
  po.factor.method = method;
  po.factor.rank = 2;
  const lfm::PipelineInput in =
      lfm::read_input(std::string(LFM_SOURCE_DIR) + "/cases/cube.json", dir / "capture", 2, false);
  lfm::ResampledLightField lf = lfm::resample_input(in, po.resample);
  lfm::Bundle b = lfm::bundle_light_field(lf, in, po);
  fs::remove_all(dir);
  b.background = {10, 20, 30};
  return b;
}

// A hand-made one-triangle bundle whose texture coordinates are computed by hand below.
// Triangle-centred (one slot); the owner's frame is rotated a quarter turn about z: x = +y
// world, y = -x world.
lfm::Bundle hand_bundle() {
  lfm::Bundle b;
  b.name = "hand";
  b.method = "svd";
  b.rank = 1;
  b.partition = "triangle-centred";
  b.slots = 1;
  b.mesh.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
  b.mesh.triangles = {{0, 1, 2}};
  lfm::OwnerFrame f;
  f.x = {0, 1, 0};
  f.y = {-1, 0, 0};
  f.z = {0, 0, 1};
  b.frames = {f};
  b.view_resolution = 8;
  b.view_tiles = {{10, 0}};
  b.view_atlas_width = 20;
  b.view_atlas_height = 10;
  b.sizes = {4};
  b.triangle_size = {4};
  b.surface_blocks = {{{{5, 3}, {0, 0}, {0, 0}}}};
  b.surface_atlas_width = 12;
  b.surface_atlas_height = 10;
  lfm::BundleTerm t;
  t.rgb_scale = 2;
  auto atlas = [](int w, int h, const char* file) {
    lfm::Atlas a;
    a.file = file;
    a.width = w;
    a.height = h;
    a.rgb.assign(static_cast<std::size_t>(w) * h * 3, 0);
    for (std::size_t i = 0; i < a.rgb.size(); ++i) a.rgb[i] = static_cast<std::uint8_t>(i * 37 % 251);
    a.values.assign(a.rgb.begin(), a.rgb.end());
    for (float& v : a.values) v /= 255.0f;
    return a;
  };
  t.surface[0] = atlas(12, 10, "surface_0_pos.png");
  t.view[0] = atlas(20, 10, "view_0_pos.png");
  b.terms = {t};
  b.passes = {{lfm::BundlePass::Kind::depth, 0, 0, lfm::Sign::pos, lfm::Sign::pos, Blend::none},
              {lfm::BundlePass::Kind::term, 0, 0, lfm::Sign::pos, lfm::Sign::pos, Blend::add}};
  return b;
}

int first_term_pass(const lfm::Bundle& b, int term) {
  for (std::size_t i = 0; i < b.passes.size(); ++i)
    if (b.passes[i].kind == lfm::BundlePass::Kind::term && b.passes[i].term == term) return static_cast<int>(i);
  return -1;
}

bool same_coords(const std::vector<lfm::raster::TexCoord>& a, const std::vector<lfm::raster::TexCoord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].s != b[i].s || a[i].t != b[i].t) return false;
  return true;
}

bool same_pass(const lfm::raster::Pass& a, const lfm::raster::Pass& b) {
  return a.triangles == b.triangles && a.texture0 == b.texture0 && a.texture1 == b.texture1 &&
         same_coords(a.texcoord0, b.texcoord0) && same_coords(a.texcoord1, b.texcoord1) &&
         a.combine == b.combine && a.rgb_scale == b.rgb_scale && a.blend == b.blend && a.depth == b.depth;
}

bool same_positions(const lfm::raster::DrawList& a, const lfm::raster::DrawList& b) {
  if (a.positions.size() != b.positions.size()) return false;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    if (a.positions[i].x != b.positions[i].x || a.positions[i].y != b.positions[i].y ||
        a.positions[i].z != b.positions[i].z || a.positions[i].w != b.positions[i].w)
      return false;
  return true;
}

}  // namespace

TEST_CASE("clip_position lands where CameraView::project puts the point, depth_range brackets it") {
  std::mt19937_64 g(8080);
  double worst = 0;
  for (int cam = 0; cam < 50; ++cam) {
    const lfm::CameraView c = random_camera(g);
    lfm::Mesh m;
    for (int k = 0; k < 40; ++k)  // in the image and around it, at depths 0.5 .. 20
      m.vertices.push_back(point_at(c, uniform(g, -0.5, 1.5) * c.width, uniform(g, -0.5, 1.5) * c.height,
                                    uniform(g, 0.5, 20)));
    const lfm::DepthRange r = lfm::depth_range(m, c);
    for (const Eigen::Vector3d& X : m.vertices) {
      const auto uv = c.project(X);
      REQUIRE(uv);
      const double Z = c.to_camera(X).z();
      CHECK(r.near < Z);
      CHECK(Z < r.far);
      const lfm::raster::ClipPosition p = lfm::clip_position(c, r, X);
      CHECK(p.w == static_cast<float>(Z));
      const Eigen::Vector2d w = window_of(p, c.width, c.height);
      const double ex = std::abs(w.x() - (uv->x() + 0.5)), ey = std::abs(w.y() - (c.height - 0.5 - uv->y()));
      worst = std::max({worst, ex, ey});
      INFO("camera " << cam << " " << c.width << "x" << c.height);
      CHECK(ex <= kWindowTolPx);
      CHECK(ey <= kWindowTolPx);
      // Inside the depth range: -w < z < w (not clipped by the near or far plane).
      CHECK(std::abs(p.z) < p.w);
    }
    // The margins of render.h.
    double zmin = INFINITY, zmax = -INFINITY;
    for (const Eigen::Vector3d& X : m.vertices) {
      zmin = std::min(zmin, c.to_camera(X).z());
      zmax = std::max(zmax, c.to_camera(X).z());
    }
    CHECK(r.near == doctest::Approx(zmin * (1 - lfm::kDepthMargin)));
    CHECK(r.far == doctest::Approx(zmax * (1 + lfm::kDepthMargin)));
    // A vertex behind the camera: n is raised to kMinNearFraction f.
    m.vertices.push_back(point_at(c, 0, 0, -1));
    const lfm::DepthRange rb = lfm::depth_range(m, c);
    CHECK(rb.far == doctest::Approx(zmax * (1 + lfm::kDepthMargin)));
    CHECK(rb.near == doctest::Approx(lfm::kMinNearFraction * rb.far));
  }
  MESSAGE("worst window error " << worst << " px");
}

TEST_CASE("resize_camera keeps the field of view: a point keeps its relative image position") {
  std::mt19937_64 g(99);
  for (int n = 0; n < 100; ++n) {
    const lfm::CameraView c = random_camera(g);
    const int W = 8 + static_cast<int>(g() % 2000), H = 8 + static_cast<int>(g() % 2000);
    const lfm::CameraView r = lfm::resize_camera(c, W, H);
    CHECK(r.width == W);
    CHECK(r.height == H);
    CHECK(r.R == c.R);
    CHECK(r.t == c.t);
    const Eigen::Vector3d X = point_at(c, uniform(g, -0.5, c.width - 0.5), uniform(g, -0.5, c.height - 0.5), uniform(g, 1, 10));
    const Eigen::Vector2d a = *c.project(X), b = *r.project(X);
    // Relative position across the image, edges at -0.5 and W - 0.5.
    CHECK((b.x() + 0.5) / W == doctest::Approx((a.x() + 0.5) / c.width).epsilon(1e-12));
    CHECK((b.y() + 0.5) / H == doctest::Approx((a.y() + 0.5) / c.height).epsilon(1e-12));
  }
}

TEST_CASE("build_draw_list: texture coordinates of a hand-computed triangle") {
  const lfm::Bundle b = hand_bundle();
  // Camera on the +z axis, 4 above the triangle's corner 0.
  const lfm::CameraView cam = lfm::look_at_camera({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 60, 32, 24);
  const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
  REQUIRE(L.passes.size() == 2);
  CHECK(L.width == 32);
  CHECK(L.height == 24);
  CHECK(L.clear_color == std::array<std::uint8_t, 4>{0, 0, 0, 0});
  const lfm::raster::Pass& p = L.passes[1];
  REQUIRE(p.texcoord0.size() == 3);
  REQUIRE(p.texcoord1.size() == 3);
  CHECK(p.rgb_scale == 2);
  // Unit 0: block origin (5, 3), S = 4, atlas 12 x 10: texel centres (0, 0), (3, 0), (0, 3).
  const float s0[3][2] = {{5.5f / 12, 3.5f / 10}, {8.5f / 12, 3.5f / 10}, {5.5f / 12, 6.5f / 10}};
  // Unit 1: tile (10, 0), N = 8, atlas 20 x 10; frame x = +y world, y = -x world.
  //  corner 0 (0, 0, 0): d = (0, 0, 1), (x, y) = (0, 0): ((10 + 1 + 4) / 20, (0 + 1 + 4) / 10)
  //  corner 1 (2, 0, 0): d = (-2, 0, 4) / sqrt 20, (x, y) = (0, 2 / sqrt 20 = 0.4472136):
  //    (15 / 20, (1 + 1.4472136 * 4) / 10 = 0.67888544)
  //  corner 2 (0, 2, 0): d = (0, -2, 4) / sqrt 20, (x, y) = (-0.4472136, 0):
  //    ((11 + 0.5527864 * 4) / 20 = 0.66055728, 0.5)
  const double s1[3][2] = {{0.75, 0.5}, {0.75, 0.67888544}, {0.66055728, 0.5}};
  for (int c = 0; c < 3; ++c) {
    INFO("corner " << c);
    CHECK(p.texcoord0[c].s == doctest::Approx(s0[c][0]).epsilon(1e-7));
    CHECK(p.texcoord0[c].t == doctest::Approx(s0[c][1]).epsilon(1e-7));
    CHECK(p.texcoord1[c].s == doctest::Approx(s1[c][0]).epsilon(1e-7));
    CHECK(p.texcoord1[c].t == doctest::Approx(s1[c][1]).epsilon(1e-7));
  }
  // The mirror fault reflects x about the tile centre: corner 2's s becomes (11 + 1.447 * 4) / 20.
  const lfm::raster::DrawList M = lfm::build_draw_list(b, cam, lfm::RenderFault::mirror_view_map);
  CHECK(M.passes[1].texcoord1[2].s == doctest::Approx((11 + 1.4472136 * 4) / 20).epsilon(1e-7));
  // Faults that need what this bundle lacks are refused.
  CHECK_THROWS_AS(lfm::build_draw_list(b, cam, lfm::RenderFault::swap_term_textures), std::invalid_argument);
  CHECK_THROWS_AS(lfm::build_draw_list(b, cam, lfm::RenderFault::add_for_subtract), std::invalid_argument);
  // render_float needs float atlases.
  lfm::Bundle nf = b;
  nf.terms[0].surface[0].values.clear();
  CHECK_THROWS_AS(lfm::render_float(nf, cam, 1), std::invalid_argument);
}

TEST_CASE("build_draw_list on the cube: one pass per plan pass, the states of render.h") {
  const lfm::Bundle b = cube_bundle();
  const lfm::CameraView cam = lfm::resize_camera(lfm::bundle_camera(b, "corner"), 40, 32);
  const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
  CHECK(lfm::raster::validate(L).empty());
  REQUIRE(L.passes.size() == b.passes.size());
  CHECK(L.width == 40);
  CHECK(L.height == 32);
  CHECK(L.clear_color == std::array<std::uint8_t, 4>{10, 20, 30, 0});
  CHECK(L.clear_depth == 1.0f);
  const lfm::DepthRange r = lfm::depth_range(b.mesh, cam);
  REQUIRE(L.positions.size() == b.mesh.vertices.size());
  for (std::size_t v = 0; v < L.positions.size(); ++v) {
    const lfm::raster::ClipPosition want = lfm::clip_position(cam, r, b.mesh.vertices[v]);
    CHECK(L.positions[v].x == want.x);
    CHECK(L.positions[v].w == want.w);
  }
  const int nt = static_cast<int>(b.mesh.triangles.size());
  REQUIRE(L.triangles.size() == static_cast<std::size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c) CHECK(L.triangles[t][c] == static_cast<std::uint32_t>(b.mesh.triangles[t][c]));
  const int N = b.view_resolution;
  for (std::size_t i = 0; i < L.passes.size(); ++i) {
    const lfm::raster::Pass& p = L.passes[i];
    const lfm::BundlePass& bp = b.passes[i];
    INFO("pass " << i);
    REQUIRE(p.triangles.size() == static_cast<std::size_t>(nt));
    for (int t = 0; t < nt; ++t) CHECK(p.triangles[t] == static_cast<std::uint32_t>(t));  // mesh order
    if (bp.kind == lfm::BundlePass::Kind::depth) {
      CHECK(i == 0);
      CHECK(p.depth == lfm::raster::DepthMode::less_write);
      CHECK(p.blend == Blend::none);
      CHECK(p.combine == lfm::raster::Combine::texture0);
      const lfm::raster::Texture& black = L.textures[p.texture0];
      CHECK(black.width == 1);
      CHECK(black.height == 1);
      CHECK(black.texels == std::vector<std::uint8_t>{0, 0, 0});
      continue;
    }
    CHECK(p.depth == lfm::raster::DepthMode::equal);
    CHECK(p.blend == bp.blend);
    CHECK(p.combine == lfm::raster::Combine::modulate);
    CHECK(p.rgb_scale == b.terms[bp.term].rgb_scale);
    const lfm::Atlas& sa = b.terms[bp.term].surface[static_cast<int>(bp.surface_sign)];
    const lfm::Atlas& va = b.terms[bp.term].view[static_cast<int>(bp.view_sign)];
    const lfm::raster::Texture& t0 = L.textures[p.texture0];
    const lfm::raster::Texture& t1 = L.textures[p.texture1];
    CHECK(t0.texels == sa.rgb);
    CHECK(t1.texels == va.rgb);
    CHECK(t0.width == sa.width);
    CHECK(t1.height == va.height);
    CHECK(t0.filter == lfm::raster::Filter::bilinear);
    CHECK(t1.filter == lfm::raster::Filter::bilinear);
    for (int t = 0; t < nt; ++t) {
      const int S = b.triangle_size[t];
      const auto [bx, by] = b.surface_blocks[t][bp.slot];
      const int owner = b.mesh.triangles[t][bp.slot];
      const auto [tx, ty] = b.view_tiles[owner];
      // Unit 0 spans the block's texel centres (0, 0), (S - 1, 0), (0, S - 1).
      CHECK(p.texcoord0[t * 3 + 0].s * b.surface_atlas_width == doctest::Approx(bx + 0.5));
      CHECK(p.texcoord0[t * 3 + 1].s * b.surface_atlas_width == doctest::Approx(bx + S - 0.5));
      CHECK(p.texcoord0[t * 3 + 2].t * b.surface_atlas_height == doctest::Approx(by + S - 0.5));
      // Unit 1 stays inside the slot owner's tile, within the disk part [1, 1 + N].
      for (int c = 0; c < 3; ++c) {
        const double u = p.texcoord1[t * 3 + c].s * b.view_atlas_width - tx;
        const double v = p.texcoord1[t * 3 + c].t * b.view_atlas_height - ty;
        CHECK(u >= 1 - 1e-4);
        CHECK(u <= 1 + N + 1e-4);
        CHECK(v >= 1 - 1e-4);
        CHECK(v <= 1 + N + 1e-4);
        CHECK((u - 1 - N / 2.0) * (u - 1 - N / 2.0) + (v - 1 - N / 2.0) * (v - 1 - N / 2.0) <=
              N * N / 4.0 * (1 + 1e-4));
      }
    }
  }
}

TEST_CASE("faults change exactly what they claim") {
  const lfm::Bundle b = cube_bundle();
  const lfm::CameraView cam = lfm::resize_camera(lfm::bundle_camera(b, "corner"), 32, 24);
  const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
  const int W = L.width, H = L.height;
  CHECK(lfm::all_faults().size() == 9);
  CHECK(std::find(lfm::all_faults().begin(), lfm::all_faults().end(), lfm::RenderFault::none) ==
        lfm::all_faults().end());
  for (lfm::RenderFault f : lfm::all_faults()) {
    const std::string name(lfm::to_string(f));
    INFO("fault " << name);
    CHECK(lfm::parse_fault(name) == f);
    // The BC1 decode faults need BC1 atlases: a bundle without them is refused (below), and
    // their effect is tested on compressed bundles (tests/bundle_compress_test.cpp).
    if (lfm::is_bc1_fault(f)) {
      CHECK_THROWS_WITH(lfm::build_draw_list(b, cam, f), doctest::Contains("--compress bc1"));
      continue;
    }
    const lfm::raster::DrawList F = lfm::build_draw_list(b, cam, f);
    CHECK(lfm::raster::validate(F).empty());
    CHECK(F.textures.size() == L.textures.size());
    const bool moves = f == lfm::RenderFault::half_pixel_offset;
    CHECK(same_positions(F, L) == !moves);
    switch (f) {
      case lfm::RenderFault::drop_pass: {
        REQUIRE(F.passes.size() == L.passes.size() - 1);
        const int k = first_term_pass(b, 0);
        for (std::size_t i = 0, j = 0; i < L.passes.size(); ++i) {
          if (static_cast<int>(i) == k) continue;
          CHECK(same_pass(F.passes[j++], L.passes[i]));
        }
        break;
      }
      case lfm::RenderFault::swap_term_textures: {
        REQUIRE(F.passes.size() == L.passes.size());
        const int i0 = first_term_pass(b, 0), i1 = first_term_pass(b, 1);
        REQUIRE(i0 > 0);
        REQUIRE(i1 > 0);
        CHECK(L.passes[i0].texture1 != L.passes[i1].texture1);
        CHECK(F.passes[i0].texture1 == L.passes[i1].texture1);
        CHECK(F.passes[i1].texture1 == L.passes[i0].texture1);
        for (int i : {i0, i1}) {
          lfm::raster::Pass back = F.passes[i];
          back.texture1 = L.passes[i].texture1;
          CHECK(same_pass(back, L.passes[i]));
        }
        for (std::size_t i = 0; i < L.passes.size(); ++i)
          if (static_cast<int>(i) != i0 && static_cast<int>(i) != i1) CHECK(same_pass(F.passes[i], L.passes[i]));
        break;
      }
      case lfm::RenderFault::add_for_subtract: {
        REQUIRE(F.passes.size() == L.passes.size());
        int changed = 0;
        for (std::size_t i = 0; i < L.passes.size(); ++i) {
          CHECK(F.passes[i].blend != Blend::reverse_subtract);
          lfm::raster::Pass back = F.passes[i];
          if (L.passes[i].blend == Blend::reverse_subtract) {
            CHECK(F.passes[i].blend == Blend::add);
            back.blend = Blend::reverse_subtract;
            ++changed;
          }
          CHECK(same_pass(back, L.passes[i]));
        }
        CHECK(changed > 0);
        break;
      }
      case lfm::RenderFault::half_pixel_offset: {
        for (std::size_t i = 0; i < L.passes.size(); ++i) CHECK(same_pass(F.passes[i], L.passes[i]));
        for (std::size_t v = 0; v < L.positions.size(); ++v) {
          const auto &a = L.positions[v], &q = F.positions[v];
          // Clip x, y move by w / W and w / H (half a pixel in window coordinates), rounded
          // once more to float.
          CHECK(q.x == doctest::Approx(a.x + a.w / W).epsilon(1e-6));
          CHECK(q.y == doctest::Approx(a.y + a.w / H).epsilon(1e-6));
          CHECK(q.z == a.z);
          CHECK(q.w == a.w);
          const Eigen::Vector2d d = window_of(q, W, H) - window_of(a, W, H);
          CHECK(d.x() == doctest::Approx(0.5).epsilon(1e-3));
          CHECK(d.y() == doctest::Approx(0.5).epsilon(1e-3));
        }
        break;
      }
      case lfm::RenderFault::mirror_view_map: {
        const double Wv = b.view_atlas_width, N = b.view_resolution;
        for (std::size_t i = 0; i < L.passes.size(); ++i) {
          lfm::raster::Pass back = F.passes[i];
          back.texcoord1 = L.passes[i].texcoord1;
          CHECK(same_pass(back, L.passes[i]));
          if (b.passes[i].kind != lfm::BundlePass::Kind::term) continue;
          for (std::size_t k = 0; k < L.passes[i].texcoord1.size(); ++k) {
            const int t = static_cast<int>(k / 3), owner = b.mesh.triangles[t][b.passes[i].slot];
            const double centre = (b.view_tiles[owner][0] + 1 + N / 2) / Wv;
            CHECK(F.passes[i].texcoord1[k].s - centre ==
                  doctest::Approx(-(L.passes[i].texcoord1[k].s - centre)).scale(1).epsilon(1e-6));
            CHECK(F.passes[i].texcoord1[k].t == L.passes[i].texcoord1[k].t);
          }
        }
        break;
      }
      case lfm::RenderFault::slot_rect_off_by_one: {
        const double Ws = b.surface_atlas_width;
        for (std::size_t i = 0; i < L.passes.size(); ++i) {
          lfm::raster::Pass back = F.passes[i];
          back.texcoord0 = L.passes[i].texcoord0;
          CHECK(same_pass(back, L.passes[i]));
          const bool slot0 = b.passes[i].kind == lfm::BundlePass::Kind::term && b.passes[i].slot == 0;
          if (!slot0) {
            CHECK(same_coords(F.passes[i].texcoord0, L.passes[i].texcoord0));
            continue;
          }
          for (std::size_t k = 0; k < L.passes[i].texcoord0.size(); ++k) {
            CHECK(F.passes[i].texcoord0[k].s == doctest::Approx(L.passes[i].texcoord0[k].s + 1 / Ws).epsilon(1e-6));
            CHECK(F.passes[i].texcoord0[k].t == L.passes[i].texcoord0[k].t);
          }
        }
        break;
      }
      case lfm::RenderFault::none: break;
    }
  }
  CHECK(lfm::parse_fault("none") == lfm::RenderFault::none);
  try {
    lfm::parse_fault("drop");
    FAIL("no error");
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    CHECK(msg.find("'drop'") != std::string::npos);
    for (lfm::RenderFault f : lfm::all_faults()) CHECK(msg.find(std::string(lfm::to_string(f))) != std::string::npos);
  }
}

TEST_CASE("render_frame: the same bytes for 1 and 2 threads and for the plain and fused executors") {
  const lfm::Bundle b = cube_bundle();
  const lfm::CameraView cam = lfm::bundle_camera(b, "corner");  // 64 x 64
  for (const lfm::raster::Profile* prof : lfm::raster::all_profiles()) {
    INFO("profile " << prof->name);
    const lfm::ImageU8 one = lfm::render_frame(b, cam, *prof, lfm::RenderFault::none, 1);
    const lfm::ImageU8 two = lfm::render_frame(b, cam, *prof, lfm::RenderFault::none, 2);
    CHECK(one.width == 64);
    CHECK(one.channels == 3);
    CHECK(one.pixels == two.pixels);
    const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
    for (lfm::raster::Executor ex : {lfm::raster::Executor::plain, lfm::raster::Executor::fused})
      for (int threads : {1, 2}) {
        lfm::raster::ExecuteOptions eo;
        eo.executor = ex;
        eo.threads = threads;
        CHECK(lfm::framebuffer_to_image(lfm::raster::execute(L, *prof, eo), true).pixels == one.pixels);
      }
    // The pass-by-pass images end with the frame.
    std::vector<lfm::ImageU8> steps;
    const lfm::ImageU8 last = lfm::render_frame(b, cam, *prof, lfm::RenderFault::none, 2, &steps);
    REQUIRE(steps.size() == b.passes.size());
    CHECK(steps.back().pixels == last.pixels);
    CHECK(last.pixels == one.pixels);
  }
  // The frame is not trivially constant: the object covers a part of it, the background the rest.
  const lfm::ImageU8 img = lfm::render_frame(b, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 1);
  int background = 0;
  for (std::size_t p = 0; p < img.pixels.size(); p += 3)
    background += img.pixels[p] == 10 && img.pixels[p + 1] == 20 && img.pixels[p + 2] == 30;
  CHECK(background > 64 * 64 / 10);
  CHECK(background < 64 * 64 * 9 / 10);
}

namespace {

// Measured on the cube (svd and nmf, K = 2, sizes {4, 8, 16}, N = 8; the three cameras of the
// test below), clamp(float) * 255 against the exact profile over covered, unambiguous pixels:
// max 2.8 to 3.4 LSB, mean 0.65 to 0.70 LSB (the test prints them). Per term pass the exact
// profile's 8-bit chain (both factors rounded to bytes, each bilinear result rounded, the
// product rounded, the framebuffer clamped) is off the ideal by up to ~1 LSB; over the 6 to 18
// passes of a pixel these errors mostly cancel (a random walk of ~0.3 LSB steps reaches ~3 LSB
// at the tail of a few thousand samples). 5 LSB is dEQP's threshold for RGBA8 blending and
// 1.5x the worst measured value; a mean of 1 LSB catches a systematic bias (a wrong RGB_SCALE
// or a missing pass moves it by tens of LSB).
constexpr double kFloatVsExactMaxLsb = 5;
constexpr double kFloatVsExactMeanLsb = 1;

}  // namespace

TEST_CASE("render_float agrees with the exact profile on covered pixels, plan_coverage matches the raster") {
  for (lfm::factor::Method method : {lfm::factor::Method::svd, lfm::factor::Method::nmf}) {
    const lfm::Bundle b = cube_bundle(method);
    std::vector<lfm::CameraView> cams = {lfm::bundle_camera(b, "corner"),
                                         lfm::look_at_camera({-4, 3, 5}, {0, 0, 0}, {0, 1, 0}, 35, 48, 40),
                                         lfm::resize_camera(lfm::bundle_camera(b, "corner"), 96, 80)};
    for (std::size_t ci = 0; ci < cams.size(); ++ci) {
      const lfm::CameraView& cam = cams[ci];
      INFO(b.method << " camera " << ci);
      const int W = cam.width, H = cam.height;
      const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
      lfm::raster::ExecuteOptions eo;
      eo.executor = lfm::raster::Executor::plain;
      eo.threads = 1;
      const lfm::raster::Framebuffer fb = lfm::raster::execute(L, lfm::raster::profile_exact(), eo);
      const lfm::ImageU8 exact = lfm::framebuffer_to_image(fb, true);
      const lfm::Image ideal = lfm::render_float(b, cam, 2);
      const lfm::PlanCoverage pc = lfm::plan_coverage(b, cam, 2);
      REQUIRE(ideal.width == W);
      REQUIRE(ideal.height == H);
      REQUIRE(pc.triangle.size() == static_cast<std::size_t>(W) * H);
      CHECK(lfm::render_float(b, cam, 1).pixels == ideal.pixels);  // thread count does not matter
      int term_passes = 0;
      for (const lfm::BundlePass& p : b.passes) term_passes += p.kind == lfm::BundlePass::Kind::term;

      // Window-space edges of the visible triangles, for the ambiguity check.
      std::vector<std::uint8_t> visible(b.mesh.triangles.size(), 0);
      for (std::int32_t t : pc.triangle)
        if (t >= 0) visible[t] = 1;
      auto edge_distance = [&](double px, double py) {
        double best = INFINITY;
        for (std::size_t t = 0; t < L.triangles.size(); ++t) {
          if (!visible[t]) continue;
          for (int k = 0; k < 3; ++k) {
            const Eigen::Vector2d a = window_of(L.positions[L.triangles[t][k]], W, H);
            const Eigen::Vector2d q = window_of(L.positions[L.triangles[t][(k + 1) % 3]], W, H);
            const Eigen::Vector2d d = q - a, p(px, py);
            const double u = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
            best = std::min(best, (a + u * d - p).norm());
          }
        }
        return best;
      };

      int covered = 0, ambiguous = 0, compared = 0;
      double worst = 0, sum = 0;
      for (int row = 0; row < H; ++row)
        for (int x = 0; x < W; ++x) {
          const int gl_y = H - 1 - row;
          const std::size_t i = static_cast<std::size_t>(row) * W + x;
          const bool wrote = fb.writes[static_cast<std::size_t>(gl_y) * W + x] > 0;
          // Coverage: the plan's visible triangle exactly where the rasterizer wrote.
          CHECK((pc.triangle[i] >= 0) == wrote);
          CHECK(pc.passes[i] == (wrote ? term_passes : 0));
          const double dist = edge_distance(x + 0.5, gl_y + 0.5);
          if (pc.ambiguous[i]) {
            ++ambiguous;
            CHECK(dist <= lfm::kCoverageAmbiguityPx * (1 + 1e-9));
          } else {
            CHECK(dist >= lfm::kCoverageAmbiguityPx * (1 - 1e-9));
          }
          if (!wrote) {  // background: the clear colour in both
            for (int c = 0; c < 3; ++c) {
              CHECK(exact.pixels[i * 3 + c] == b.background[c]);
              CHECK(ideal.pixels[i * 3 + c] == b.background[c] / 255.0f);
            }
            continue;
          }
          ++covered;
          if (pc.ambiguous[i]) continue;
          ++compared;
          for (int c = 0; c < 3; ++c) {
            const double f = std::clamp(static_cast<double>(ideal.pixels[i * 3 + c]), 0.0, 1.0) * 255;
            const double d = std::abs(f - exact.pixels[i * 3 + c]);
            worst = std::max(worst, d);
            sum += d;
          }
        }
      MESSAGE(b.method << " camera " << ci << " (" << W << "x" << H << "): " << covered << " covered, "
                       << ambiguous << " ambiguous; float vs exact max " << worst << " LSB, mean "
                       << sum / (3.0 * compared) << " LSB");
      CHECK(covered > W * H / 10);
      CHECK(ambiguous <= covered / 20);  // a small fraction: only centres within 1/64 px of an edge
      CHECK(worst <= kFloatVsExactMaxLsb);
      CHECK(sum / (3.0 * compared) <= kFloatVsExactMeanLsb);
    }
  }
}

TEST_CASE("a capture folder's bundle carries the capture's cameras, and with --case the case's "
          "held-out cameras, render_light_field is the full-rank float render") {
  const fs::path dir = temp_dir("capture_cameras");
  const std::string cube = std::string(LFM_SOURCE_DIR) + "/cases/cube.json";
  lfm::read_input(cube, dir / "capture", 2, false);  // captures the case
  lfm::ProcessOptions po;
  po.resample.sizes = {4, 8, 16};
  po.resample.view_resolution = 8;
  po.resample.threads = 2;
  po.factor.rank = 3;  // the cube's matrices have rank <= 3: reproduced exactly
  const lfm::PipelineInput in = lfm::read_capture(dir / "capture");
  CHECK(!in.scene_case);
  lfm::ResampledLightField lf = lfm::resample_input(in, po.resample);
  const lfm::Bundle plain = lfm::bundle_light_field(lf, in, po);
  CHECK(plain.name == "capture");
  REQUIRE(plain.cameras.size() == in.calibration.views.size());
  CHECK(plain.cameras[7].name == "view_0007");
  CHECK(plain.cameras[7].view.center().isApprox(in.calibration.views[7].center()));
  CHECK_THROWS(lfm::bundle_camera(plain, "corner"));

  po.capture_case = cube;
  const lfm::Bundle named = lfm::bundle_light_field(lf, in, po);
  CHECK(named.name == "cube");
  REQUIRE(named.cameras.size() == in.calibration.views.size() + 1);
  CHECK(named.cameras[0].name == "corner");
  CHECK(named.cameras[1].name == "view_0000");
  // The case's own cameras, as a bundle made from the case has them.
  const lfm::Case c = lfm::read_case(cube);
  CHECK(lfm::bundle_camera(named, "corner").center().isApprox(
      lfm::find_camera(c, lf.mesh, "corner").center()));

  // The ceiling: at an exact rank the float render of the factors and the unfactorized light
  // field agree to float rounding on every covered pixel; at K = 1 they do not.
  const lfm::CameraView& cam = lfm::bundle_camera(named, "corner");
  const lfm::Image ceiling = lfm::render_light_field(named, lf, cam, 2);
  const lfm::Image full = lfm::render_float(named, cam, 2);
  po.factor.rank = 1;
  const lfm::Image one = lfm::render_float(lfm::bundle_light_field(lf, in, po), cam, 2);
  const lfm::PlanCoverage pc = lfm::plan_coverage(named, cam, 2);
  double max_full = 0, max_one = 0;
  int covered = 0;
  for (std::size_t i = 0; i < pc.triangle.size(); ++i) {
    if (pc.triangle[i] < 0) continue;
    ++covered;
    for (int ch = 0; ch < 3; ++ch) {
      max_full = std::max(max_full, std::abs(double(ceiling.pixels[i * 3 + ch]) - full.pixels[i * 3 + ch]));
      max_one = std::max(max_one, std::abs(double(ceiling.pixels[i * 3 + ch]) - one.pixels[i * 3 + ch]));
    }
  }
  CHECK(covered > 500);
  CHECK(max_full < 1e-4);
  CHECK(max_one > 1e-2);
  // Released samples are refused, not rendered as zeros.
  for (lfm::TriangleTexture& t : lf.textures) std::vector<float>().swap(t.samples);
  CHECK_THROWS_AS(lfm::render_light_field(named, lf, cam, 2), std::invalid_argument);
  fs::remove_all(dir);
}
