// The plain and fused executors agree byte for byte on every glcheck scene (uncompressed and
// bc1), under every profile and thread count; invalid draw lists are refused with a message, degenerate
// geometry is dropped, never a crash.
#include "raster/execute.h"
#include "ref/gl/random_scenes.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

using namespace lfm::raster;

namespace {

// The glcheck suite's seed and size (ref/gl/README.md).
constexpr std::uint64_t kSeed = 1;
constexpr int kScenes = 300;

bool same(const Framebuffer& a, const Framebuffer& b) {
  return a.width == b.width && a.height == b.height && a.color == b.color && a.depth == b.depth &&
         a.writes == b.writes;
}

DrawList one_triangle() {
  DrawList list;
  list.width = list.height = 16;
  list.viewport = {0, 0, 16, 16};
  list.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {0, 1, 0, 1}};
  list.triangles = {{0, 1, 2}};
  Texture t;
  t.width = t.height = 1;
  t.texels = {200, 100, 50};
  list.textures.push_back(t);
  Pass p;
  p.triangles = {0};
  p.texture0 = 0;
  p.texcoord0.resize(3);
  list.passes.push_back(p);
  return list;
}

int covered(const Framebuffer& fb) {
  int n = 0;
  for (auto w : fb.writes) n += w > 0;
  return n;
}

}  // namespace

TEST_CASE("fused == plain on every glcheck scene, every profile, 1 and 2 threads") {
  for (const Profile* profile : all_profiles()) {
    int mismatches = 0, threads_mismatches = 0, fused_used = 0;
    for (int i = 0; i < kScenes; ++i) {
      const DrawList list = lfm::gl::random_scene(kSeed, i);
      const Framebuffer plain = execute(list, *profile, {Executor::plain, 1});
      const Framebuffer fused1 = execute(list, *profile, {Executor::fused, 1});
      const Framebuffer fused2 = execute(list, *profile, {Executor::fused, 2});
      const Framebuffer plain2 = execute(list, *profile, {Executor::plain, 2});
      mismatches += !same(plain, fused1);
      threads_mismatches += !same(fused1, fused2) + !same(plain, plain2);
      fused_used += !list.passes.empty() && list.passes[0].depth == DepthMode::less_write;
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
    CHECK_MESSAGE(threads_mismatches == 0, profile->name);
    CHECK(fused_used > kScenes / 2);  // the suite exercises the shortcut, not only the fallback
  }
}

TEST_CASE("fused == plain on the bc1 glcheck scenes, every profile, 1 and 2 threads") {
  // make_random_bc1_scene: the same scenes with bc1 textures, decoded by each profile's rule.
  constexpr int kBc1Scenes = 100;
  for (const Profile* profile : all_profiles()) {
    int mismatches = 0, threads_mismatches = 0;
    for (int i = 0; i < kBc1Scenes; ++i) {
      const DrawList list = lfm::gl::make_random_bc1_scene(kSeed, i).list;
      const Framebuffer plain = execute(list, *profile, {Executor::plain, 1});
      const Framebuffer fused1 = execute(list, *profile, {Executor::fused, 1});
      const Framebuffer fused2 = execute(list, *profile, {Executor::fused, 2});
      mismatches += !same(plain, fused1);
      threads_mismatches += !same(fused1, fused2);
    }
    CHECK_MESSAGE(mismatches == 0, profile->name);
    CHECK_MESSAGE(threads_mismatches == 0, profile->name);
  }
}

TEST_CASE("execution is deterministic: the same list twice gives the same bytes") {
  const DrawList list = lfm::gl::random_scene(kSeed, 7);
  CHECK(same(execute(list, profile_exact()), execute(list, profile_exact())));
}

TEST_CASE("invalid draw lists are refused with a message naming the element") {
  auto refused = [](const DrawList& list, const std::string& fragment) {
    try {
      execute(list, profile_exact());
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      CHECK_MESSAGE(what.find(fragment) != std::string::npos, what);
      return true;
    }
    return false;
  };
  DrawList l = one_triangle();
  l.triangles[0][2] = 7;
  CHECK(refused(l, "triangle 0 corner 2"));
  l = one_triangle();
  l.passes[0].triangles = {3};
  CHECK(refused(l, "pass 0"));
  l = one_triangle();
  l.textures[0].width = 0;
  CHECK(refused(l, "texture 0"));
  l = one_triangle();
  l.textures[0].texels.clear();
  CHECK(refused(l, "texture 0"));
  l = one_triangle();
  l.passes[0].texture0 = 5;
  CHECK(refused(l, "texture0 index 5"));
  l = one_triangle();
  l.passes[0].texcoord0.resize(2);
  CHECK(refused(l, "texcoord0"));
  l = one_triangle();
  l.passes[0].texcoord0[1].s = std::numeric_limits<float>::quiet_NaN();
  CHECK(refused(l, "not finite"));
  l = one_triangle();
  l.passes[0].rgb_scale = 3;
  CHECK(refused(l, "rgb_scale"));
  l = one_triangle();
  l.width = 100000;
  CHECK(refused(l, "framebuffer size"));
  l = one_triangle();
  l.viewport.width = 0;
  CHECK(refused(l, "viewport"));
  l = one_triangle();
  l.viewport.x = -2000000000;
  CHECK(refused(l, "viewport"));
}

TEST_CASE("degenerate geometry is dropped, never a crash, in every profile") {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const Profile* profile : all_profiles()) {
    for (ClipPosition bad : {ClipPosition{nan, 0, 0, 1}, ClipPosition{inf, 0, 0, 1},
                             ClipPosition{0, 0, 0, 0}, ClipPosition{0, 0, 0, -1},
                             ClipPosition{1e30f, 1e30f, 0, 1e-30f}, ClipPosition{0, 0, nan, 1}}) {
      DrawList l = one_triangle();
      l.positions[2] = bad;
      const Framebuffer fb = execute(l, *profile);
      for (auto c : fb.color) REQUIRE(c <= 255);
      CHECK(covered(fb) <= 16 * 16);
    }
    DrawList zero = one_triangle();
    zero.positions[2] = zero.positions[0];  // zero area
    CHECK(covered(execute(zero, *profile)) == 0);
    DrawList line = one_triangle();
    line.positions[2] = {0, -1, 0, 1};  // collinear
    CHECK(covered(execute(line, *profile)) == 0);
    DrawList ok = one_triangle();
    CHECK(covered(execute(ok, *profile)) > 50);
  }
}
