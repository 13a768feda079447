// The OpenGL cross-check in the test suite: the GL harness itself (hand-computed images, driver
// switching, determinism, FACTS.md's measured llvmpipe/softpipe disagreement), the random
// scene generator, the comparator, and raster/ against llvmpipe and softpipe on a modest
// random suite.
#ifdef LFM_WITH_GL  // the whole file needs the GL harness (LFM_WITH_GL=ON)

#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/gl/compare.h"
#include "ref/gl/cross_check.h"
#include "ref/gl/gl_render.h"
#include "ref/gl/gl_wire.h"
#include "ref/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace lfm;

// Suite size for the raster-vs-GL comparison: enough scenes to meet every family (see
// random_scenes.h) while the whole file stays within a few seconds per driver.
constexpr int kSuiteScenes = 40;
constexpr std::uint64_t kSuiteSeed = 1;

// The identical fraction each matching profile must reach on that suite. Both reach 1.0 today
// (`lfm glcheck --scenes random:40 --profile P --driver P`); the bar is 0.9999 on 300
// scenes. Lower one only with a README entry explaining the difference class.
constexpr double kMinIdenticalLlvmpipe = 1.0;
constexpr double kMinIdenticalSoftpipe = 1.0;

// A w = 1 quad covering the whole framebuffer, texture coordinates 0..1 across it.
raster::DrawList quad_list(int size) {
  raster::DrawList l;
  l.width = l.height = size;
  l.viewport = {0, 0, size, size};
  l.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  l.triangles = {{0, 1, 2}, {0, 2, 3}};
  return l;
}

raster::Pass quad_pass(int texture0, int texture1, raster::Combine combine, raster::Blend blend,
                       raster::DepthMode depth) {
  raster::Pass p;
  p.triangles = {0, 1};
  p.texture0 = texture0;
  p.texture1 = texture1;
  p.combine = combine;
  p.blend = blend;
  p.depth = depth;
  const std::vector<raster::TexCoord> tc = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
  p.texcoord0 = tc;
  if (combine == raster::Combine::modulate) p.texcoord1 = tc;
  return p;
}

// 8x8 quad over a 4x4 RGBA texture, nearest: pixel (x, y) samples texel (x/2, y/2), whose
// centre-free sample point (s*4 = (x + 0.5)/2) is never on a texel boundary. Then pass 1
// subtracts texture0 x texture1 where texture0 is 255 (so the product is texture1 exactly in
// every rounding model) and pass 2 adds texture1 scaled by 2 under depth EQUAL.
TEST_CASE("GL renders a textured multi-pass quad to hand-computed bytes") {
  raster::DrawList l = quad_list(8);
  raster::Texture a;  // texel i, channel c holds 100 + 2 (4i + c)
  a.width = a.height = 4;
  a.format = raster::TextureFormat::rgba8;
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 4; ++c) a.texels.push_back(static_cast<std::uint8_t>(2 * (4 * i + c) + 100));
  raster::Texture white;
  white.width = white.height = 1;
  white.format = raster::TextureFormat::rgba8;
  white.texels = {255, 255, 255, 255};
  raster::Texture b;  // small values, so subtracting never saturates
  b.width = b.height = 4;
  b.format = raster::TextureFormat::rgb8;
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 3; ++c) b.texels.push_back(static_cast<std::uint8_t>(i + 10 * c));
  l.textures = {a, white, b};
  l.clear_color = {1, 2, 3, 4};
  l.passes.push_back(quad_pass(0, -1, raster::Combine::texture0, raster::Blend::none,
                               raster::DepthMode::less_write));
  l.passes.push_back(quad_pass(1, 2, raster::Combine::modulate, raster::Blend::reverse_subtract,
                               raster::DepthMode::equal));
  raster::Pass add = quad_pass(2, -1, raster::Combine::texture0, raster::Blend::add,
                               raster::DepthMode::equal);
  add.rgb_scale = 2;
  l.passes.push_back(add);

  for (gl::Driver d : {gl::Driver::llvmpipe, gl::Driver::softpipe, gl::Driver::egl}) {
    CAPTURE(gl::driver_name(d));
    std::optional<gl::GlSession> maybe;
    try {
      maybe.emplace(d);
    } catch (const std::runtime_error& e) {
      // OSMesa is a hard dependency (build.sh installs it); EGL may be absent.
      REQUIRE(d == gl::Driver::egl);
      MESSAGE("EGL not available, its check skipped: " << e.what());
      continue;
    }
    gl::GlSession& session = *maybe;
    const gl::GlImage img = session.render(l);
    REQUIRE(img.width == 8);
    REQUIRE(img.height == 8);
    CHECK(!img.renderer.empty());
    int wrong = 0;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        const int texel = (y / 2) * 4 + x / 2;
        for (int c = 0; c < 4; ++c) {
          const int base = a.texels[texel * 4 + c];
          // RGB8 texture: alpha is 1. Pass 1 alpha: 255 * 1 -> subtract 255; pass 2 adds 255.
          const int sub = c < 3 ? b.texels[texel * 3 + c] : 255;
          const int plus = c < 3 ? 2 * b.texels[texel * 3 + c] : 255;
          const int expected = std::min(255, std::max(0, base - sub) + plus);
          wrong += img.color[(y * 8 + x) * 4 + c] != expected;
        }
        wrong += img.writes[y * 8 + x] != 3;
      }
    CHECK(wrong == 0);
  }
}

// A float colour buffer is not clamped: a subtraction below zero is kept and a later addition
// brings it back (100 - 200 + 150 = 50), where an RGBA8 buffer saturates (0 + 150 = 150).
TEST_CASE("GL and raster: an RGBA16F target keeps negative partial sums, RGBA8 saturates") {
  raster::DrawList l = quad_list(4);
  auto flat = [](std::uint8_t v) {
    raster::Texture t;
    t.width = t.height = 1;
    t.format = raster::TextureFormat::rgba8;
    t.texels = {v, v, v, 255};
    return t;
  };
  l.textures = {flat(100), flat(200), flat(150)};
  l.clear_color = {0, 0, 0, 0};
  l.passes.push_back(quad_pass(0, -1, raster::Combine::texture0, raster::Blend::none,
                               raster::DepthMode::less_write));
  l.passes.push_back(quad_pass(1, -1, raster::Combine::texture0, raster::Blend::reverse_subtract,
                               raster::DepthMode::equal));
  l.passes.push_back(quad_pass(2, -1, raster::Combine::texture0, raster::Blend::add,
                               raster::DepthMode::equal));
  gl::GlSession session(gl::Driver::llvmpipe);
  gl::GlVariant half;
  half.half_float_target = true;
  const gl::GlImage gl16 = session.render(l, half), gl8 = session.render(l);
  const raster::Framebuffer wide = raster::execute(l, raster::profile_wide());
  const raster::Framebuffer exact = raster::execute(l, raster::profile_exact());
  const raster::Framebuffer llvm16 =
      raster::execute(l, raster::parse_profile("llvmpipe:blend=half_float,to_half=toward_zero"));
  for (int i = 0; i < 16; ++i) {
    CAPTURE(i);
    // 50/255 as a half is 0.196045 (nearest) or 0.195923 (toward zero): 50 either way.
    CHECK(int{gl16.color[i * 4]} == 50);
    CHECK(int{wide.color[i * 4]} == 50);
    CHECK(int{llvm16.color[i * 4]} == 50);
    CHECK(int{gl8.color[i * 4]} == 150);
    CHECK(int{exact.color[i * 4]} == 150);
    CHECK(int{gl16.color[i * 4 + 3]} == 255);
    CHECK(int{gl16.writes[i]} == 3);
  }
  // The GL worker refuses a half-float target on the window-system framebuffer.
  half.window_framebuffer = true;
  CHECK_THROWS_AS(session.render(l, half), std::runtime_error);
}

TEST_CASE("GL sessions switch drivers within one process: llvmpipe, softpipe, llvmpipe") {
  const raster::DrawList list = gl::random_scene(kSuiteSeed, 7);
  gl::GlImage first, second, third;
  {
    gl::GlSession s(gl::Driver::llvmpipe);
    CHECK(s.renderer().find("llvmpipe") != std::string::npos);
    first = s.render(list);
  }
  {
    gl::GlSession s(gl::Driver::softpipe);
    CHECK(s.renderer().find("softpipe") != std::string::npos);
    second = s.render(list);
  }
  gl::GlSession s(gl::Driver::llvmpipe);
  CHECK(s.renderer().find("llvmpipe") != std::string::npos);
  third = s.render(list);
  CHECK(first.color == third.color);
  CHECK(first.writes == third.writes);
  // The two drivers round differently (FACTS.md), so a multi-pass scene tells them apart.
  CHECK(first.color != second.color);
}

TEST_CASE("GL rendering is deterministic: the same list twice gives the same bytes") {
  for (gl::Driver d : {gl::Driver::llvmpipe, gl::Driver::softpipe}) {
    CAPTURE(gl::driver_name(d));
    gl::GlSession s(d);
    for (int index : {2, 9, 13}) {  // small scenes, 1 to 9 passes
      CAPTURE(index);
      const raster::DrawList list = gl::random_scene(kSuiteSeed, index);
      const gl::GlImage a = s.render(list), b = s.render(list);
      CHECK(a.color == b.color);
      CHECK(a.writes == b.writes);
    }
  }
}

TEST_CASE("GL session reports invalid lists and stays usable") {
  gl::GlSession s(gl::Driver::llvmpipe);
  raster::DrawList bad = quad_list(4);
  bad.triangles.push_back({0, 1, 99});
  CHECK_THROWS_AS(s.render(bad), std::invalid_argument);
  raster::DrawList good = quad_list(4);
  raster::Texture t;
  t.width = t.height = 1;
  t.texels = {9, 8, 7};
  good.textures = {t};
  good.passes.push_back(quad_pass(0, -1, raster::Combine::texture0, raster::Blend::none,
                                  raster::DepthMode::off));
  const gl::GlImage img = s.render(good);
  CHECK(img.color[0] == 9);
  CHECK(img.color[3] == 255);
  CHECK(img.writes[0] == 1);
  const std::vector<double> times = s.time_frames(good, 3);
  CHECK(times.size() == 3);
  for (double t : times) CHECK(t >= 0.0);
}

// FACTS.md "Two real OpenGL implementations disagree": one large perspective triangle, two
// random RGB8 64x64 textures modulated, ONE/ONE blending, 512x512.
raster::DrawList facts_scene(int passes) {
  raster::DrawList l;
  l.width = l.height = 512;
  l.viewport = {0, 0, 512, 512};
  l.positions = {{-0.9f, -0.9f, 0.0f, 1.0f}, {3.6f, -2.8f, 1.2f, 4.0f}, {0.2f, 1.8f, -0.4f, 2.0f}};
  l.triangles = {{0, 1, 2}};
  std::mt19937_64 rng(7);
  for (int k = 0; k < 2; ++k) {
    raster::Texture t;
    t.width = t.height = 64;
    for (int i = 0; i < 64 * 64 * 3; ++i) t.texels.push_back(static_cast<std::uint8_t>(rng() >> 56));
    l.textures.push_back(t);
  }
  for (int p = 0; p < passes; ++p) {
    raster::Pass q;
    q.triangles = {0};
    q.texture0 = 0;
    q.texture1 = 1;
    q.combine = raster::Combine::modulate;
    q.blend = raster::Blend::add;
    q.depth = p == 0 ? raster::DepthMode::less_write : raster::DepthMode::equal;
    const float o = 0.01f * p;
    q.texcoord0 = {{o, o}, {1, o}, {o, 1}};
    q.texcoord1 = {{1 - o, 0}, {0, o}, {1, 1}};
    l.passes.push_back(q);
  }
  return l;
}

TEST_CASE("FACTS.md reproduced: llvmpipe and softpipe agree after one pass, not after two") {
  gl::GlSession lp(gl::Driver::llvmpipe), sp(gl::Driver::softpipe);
  // One pass, nearest: the same texel products; the only differences measured (9 of 99,706
  // pixels) are pixels whose centre maps exactly onto a texel boundary, where the drivers'
  // float interpolation falls on different sides.
  const raster::DrawList one = facts_scene(1);
  const gl::ImageComparison c1 = gl::compare_images(gl::view(lp.render(one)), gl::view(sp.render(one)));
  CHECK(c1.pixels > 90000);
  CHECK(c1.differing() * 10000 <= c1.pixels * 5);  // at most 0.05%
  CHECK(c1.max_diff_counts[1] == 0);                // no rounding differences
  CHECK(c1.coverage_mismatch <= 2);
  // Two passes: the per-pass product and the blend round differently, so a large share of
  // pixels differ by exactly 1 (measured: 49,326 of 99,706).
  const raster::DrawList two = facts_scene(2);
  const gl::ImageComparison c2 = gl::compare_images(gl::view(lp.render(two)), gl::view(sp.render(two)));
  CHECK(c2.max_diff_counts[1] * 4 >= c2.pixels);
  std::int64_t beyond_one = 0;
  for (std::size_t d = 2; d < c2.max_diff_counts.size(); ++d) beyond_one += c2.max_diff_counts[d];
  CHECK(beyond_one * 10000 <= c2.pixels * 5);  // only the texel-boundary pixels
}

TEST_CASE("random scenes are deterministic, valid and cover the required families") {
  std::set<std::string> seen;
  std::set<int> pass_counts, scales;
  std::set<raster::Blend> blends;
  std::set<raster::DepthMode> depths;
  std::set<raster::Filter> filters;
  std::set<std::pair<int, int>> texture_sizes;
  bool partial_viewport = false, near_crossing = false, beyond_unit_texcoord = false;
  for (int i = 0; i < 300; ++i) {
    CAPTURE(i);
    const gl::RandomScene s = gl::make_random_scene(kSuiteSeed, i);
    REQUIRE(raster::validate(s.list).empty());
    if (i < 20) {  // same (seed, index): the same bytes
      gl::wire::Writer a, b;
      gl::wire::put_draw_list(a, s.list);
      gl::wire::put_draw_list(b, gl::random_scene(kSuiteSeed, i));
      CHECK(a.bytes() == b.bytes());
    }
    for (const char* f : {"grid", "fan", "huge", "tiny", "sliver", "layers", "crossing", "clip",
                          "aligned"})
      if (s.description.find(f) != std::string::npos) seen.insert(f);
    pass_counts.insert(static_cast<int>(s.list.passes.size()));
    for (const auto& p : s.list.passes) {
      scales.insert(p.rgb_scale);
      blends.insert(p.blend);
      depths.insert(p.depth);
      for (const auto& tc : p.texcoord0) beyond_unit_texcoord |= tc.s < 0 || tc.s > 1;
    }
    for (const auto& t : s.list.textures) {
      filters.insert(t.filter);
      texture_sizes.insert({t.width, t.height});
    }
    const auto& v = s.list.viewport;
    partial_viewport |= v.x != 0 || v.y != 0 || v.width != s.list.width;
    for (const auto& p : s.list.positions) near_crossing |= p.z < -p.w;
  }
  CHECK(seen.size() == 9);
  CHECK(*pass_counts.begin() == 1);
  CHECK(*pass_counts.rbegin() == 12);
  CHECK(scales == std::set<int>{1, 2, 4});
  CHECK(blends.size() == 3);
  CHECK(depths.size() == 3);
  CHECK(filters.size() == 2);
  for (std::pair<int, int> size : {std::pair{1, 1}, std::pair{3, 5}, std::pair{257, 129}})
    CHECK(texture_sizes.count(size) == 1);
  CHECK(partial_viewport);
  CHECK(near_crossing);
  CHECK(beyond_unit_texcoord);
  gl::wire::Writer a, b;
  gl::wire::put_draw_list(a, gl::random_scene(kSuiteSeed, 0));
  gl::wire::put_draw_list(b, gl::random_scene(kSuiteSeed + 1, 0));
  CHECK(a.bytes() != b.bytes());
}

TEST_CASE("compare_images counts covered pixels, coverage and percentiles") {
  // 4 pixels: background in both; identical; differ by 3; covered only by b.
  const std::array<std::uint8_t, 16> ca = {0, 0, 0, 0, 10, 20, 30, 40, 10, 20, 30, 40, 5, 5, 5, 5};
  const std::array<std::uint8_t, 16> cb = {9, 9, 9, 9, 10, 20, 30, 40, 10, 23, 30, 40, 7, 5, 5, 5};
  const std::array<std::uint8_t, 4> wa = {0, 1, 2, 0}, wb = {0, 1, 1, 1};
  const gl::ImageView a{2, 2, ca.data(), wa.data()}, b{2, 2, cb.data(), wb.data()};
  const gl::ImageComparison c = gl::compare_images(a, b);
  CHECK(c.pixels == 3);
  CHECK(c.identical == 1);
  CHECK(c.coverage_mismatch == 1);
  CHECK(c.writes_mismatch == 2);
  CHECK(c.max_diff == 3);
  REQUIRE(c.has_first_diff);
  CHECK(c.first_diff.x == 0);
  CHECK(c.first_diff.y == 1);
  CHECK(c.first_diff.b[1] == 23);
  gl::SuiteComparison s;
  s.add(c);
  CHECK(s.percentile(0.33) == 0);
  CHECK(s.percentile(0.5) == 2);
  CHECK(s.percentile(1.0) == 3);
  const auto h = s.histogram();
  CHECK(h[0] == 1);
  CHECK(h[2] == 1);
  CHECK(h[3] == 1);
  const gl::ImageView other{2, 1, ca.data(), wa.data()};
  CHECK_THROWS_AS(gl::compare_images(a, other), std::invalid_argument);
}

void check_suite(gl::Driver driver, const char* profile, double min_identical,
                 const gl::GlVariant& variant = {}, bool bc1 = false) {
  gl::GlSession session(driver);
  gl::CrossCheckOptions options;
  options.seed = kSuiteSeed;
  options.count = kSuiteScenes;
  options.variant = variant;
  options.bc1 = bc1;
  const gl::CrossCheckReport r = gl::cross_check(session, raster::parse_profile(profile), options);
  MESSAGE(std::string(profile) << " vs " << session.renderer() << ": identical "
                  << r.totals.identical << "/" << r.totals.pixels << " = "
                  << r.totals.identical_fraction() << ", max diff " << r.totals.max_diff
                  << ", coverage mismatches " << r.totals.coverage_mismatch);
  CHECK(r.totals.scenes == kSuiteScenes);
  CHECK(r.totals.pixels > 0);
  CHECK(r.totals.identical_fraction() >= min_identical);
}

TEST_CASE("raster llvmpipe profile against OSMesa llvmpipe on random scenes") {
  check_suite(gl::Driver::llvmpipe, "llvmpipe", kMinIdenticalLlvmpipe);
}

TEST_CASE("raster softpipe profile against OSMesa softpipe on random scenes") {
  check_suite(gl::Driver::softpipe, "softpipe", kMinIdenticalSoftpipe);
}

// The same scenes with bc1 textures (glCompressedTexImage2D), each driver's bc1_decode.
TEST_CASE("raster llvmpipe profile against OSMesa llvmpipe on random bc1 scenes") {
  check_suite(gl::Driver::llvmpipe, "llvmpipe", 1.0, {}, true);
}

TEST_CASE("raster softpipe profile against OSMesa softpipe on random bc1 scenes") {
  check_suite(gl::Driver::softpipe, "softpipe", 1.0, {}, true);
}

// llvmpipe into an RGBA16F renderbuffer stores each blend result rounded toward zero
// (raster's to_half=toward_zero; nearest_even leaves ~14% of the pixels one step off).
TEST_CASE("raster half-float target against OSMesa llvmpipe into RGBA16F on random scenes") {
  gl::GlVariant half;
  half.half_float_target = true;
  check_suite(gl::Driver::llvmpipe, "llvmpipe:blend=half_float,to_half=toward_zero",
              kMinIdenticalLlvmpipe, half);
}

}  // namespace

TEST_CASE("edges through pixel centres: each profile's fill rule matches its driver") {
  // The random scenes almost never put a pixel centre exactly on a horizontal edge, so the fill
  // rule is checked here: the square [0.5, 4.5]^2 has pixel centres on all four sides. Measured:
  // llvmpipe takes the bottom and left sides (bottom-left in GL window coordinates), softpipe
  // the bottom and right sides.
  const int size = 16;
  raster::DrawList l;
  l.width = l.height = size;
  l.viewport = {0, 0, size, size};
  auto vertex = [&](double x, double y) {
    l.positions.push_back({static_cast<float>(x / (size / 2.0) - 1), static_cast<float>(y / (size / 2.0) - 1), 0, 1});
    return static_cast<std::uint32_t>(l.positions.size() - 1);
  };
  const auto a = vertex(0.5, 0.5), b = vertex(4.5, 0.5), c = vertex(4.5, 4.5), d = vertex(0.5, 4.5);
  l.triangles = {{a, b, c}, {a, c, d}};
  raster::Texture t;
  t.width = t.height = 1;
  t.texels = {200, 200, 200};
  l.textures.push_back(t);
  raster::Pass p;
  p.triangles = {0, 1};
  p.texture0 = 0;
  p.texcoord0.resize(6);
  p.depth = raster::DepthMode::off;
  l.passes.push_back(p);
  for (const char* name : {"llvmpipe", "softpipe"}) {
    std::optional<gl::GlSession> session;
    try {
      session.emplace(gl::driver_by_name(name));
    } catch (const std::exception& e) {
      MESSAGE("skipped ", name, ": ", e.what());
      continue;
    }
    const gl::GlImage g = session->render(l);
    const raster::Framebuffer ours = raster::execute(l, raster::profile_by_name(name));
    CHECK_MESSAGE(std::vector<std::uint8_t>(g.writes) == ours.writes, name);
    int covered = 0;
    for (auto w : g.writes) covered += w > 0;
    CHECK(covered == 16);
    CHECK(g.writes[0] == (std::string(name) == "llvmpipe" ? 1 : 0));  // pixel (0, 0)
  }
}

#endif  // LFM_WITH_GL
