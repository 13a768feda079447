// Fill rule and coverage: shared edges and vertices are covered exactly once, pixel centres
// on edges follow the profile's rule, and hand-checked coverage of small triangles.
#include "raster/execute.h"
#include "raster/profile.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace lfm::raster;

namespace {

constexpr int kSize = 64;  // a power of two: window <-> clip conversions below are exact

// A draw list in window coordinates (w = 1) with one pass, depth off, adding a 1x1 texture,
// so Framebuffer::writes counts how many triangles covered each pixel.
struct WindowScene {
  DrawList list;
  WindowScene() {
    list.width = list.height = kSize;
    list.viewport = {0, 0, kSize, kSize};
    Texture t;
    t.width = t.height = 1;
    t.texels = {1, 1, 1};
    list.textures.push_back(t);
    Pass pass;
    pass.texture0 = 0;
    pass.blend = Blend::add;
    pass.depth = DepthMode::off;
    list.passes.push_back(pass);
  }
  std::uint32_t vertex(double xw, double yw) {
    const float x = static_cast<float>(xw / (kSize / 2.0) - 1.0);
    const float y = static_cast<float>(yw / (kSize / 2.0) - 1.0);
    list.positions.push_back({x, y, 0.0f, 1.0f});
    return static_cast<std::uint32_t>(list.positions.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    list.triangles.push_back({a, b, c});
    Pass& pass = list.passes[0];
    pass.triangles.push_back(static_cast<std::uint32_t>(list.triangles.size() - 1));
    pass.texcoord0.resize(pass.texcoord0.size() + 3);
  }
};

int writes_at(const Framebuffer& fb, int x, int y) { return fb.writes[y * fb.width + x]; }

}  // namespace

TEST_CASE("top-left rule on a square whose edges pass through pixel centres") {
  // Square [0.5, 4.5]^2 split along its diagonal: pixel centres (i + .5, j + .5) lie on all
  // four sides. Top-left (y up): the left side x = 0.5 and the top side y = 4.5 are in, the
  // right and bottom sides are out, the shared diagonal is covered once.
  for (FillRule rule : {FillRule::top_left, FillRule::bottom_left}) {
    WindowScene s;
    const auto a = s.vertex(0.5, 0.5), b = s.vertex(4.5, 0.5), c = s.vertex(4.5, 4.5),
               d = s.vertex(0.5, 4.5);
    s.triangle(a, b, c);
    s.triangle(a, c, d);
    Profile p = profile_exact();
    p.fill_rule = rule;
    const Framebuffer fb = execute(s.list, p);
    int covered = 0;
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        const int n = writes_at(fb, x, y);
        REQUIRE(n <= 1);
        covered += n;
        const bool expect_x = x >= 0 && x <= 3;  // left edge in, right edge out
        const bool expect_y = rule == FillRule::top_left ? (y >= 1 && y <= 4) : (y >= 0 && y <= 3);
        CHECK_MESSAGE(n == (expect_x && expect_y ? 1 : 0), "pixel " << x << "," << y);
      }
    CHECK(covered == 16);
  }
}

TEST_CASE("a closed fan covers every interior pixel exactly once") {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    WindowScene s;
    // Centre on a subpixel position (sometimes exactly on a pixel centre), 3..40 blades.
    const double cx = 32 + static_cast<double>(rng() % 512) / 256.0 - 1.0;
    const double cy = 32 + static_cast<double>(rng() % 512) / 256.0 - 1.0;
    const int blades = 3 + static_cast<int>(rng() % 38);
    const auto centre = s.vertex(cx, cy);
    std::vector<std::uint32_t> rim;
    for (int i = 0; i < blades; ++i) {
      const double angle = 2 * M_PI * i / blades;
      const double r = 20 + static_cast<double>(rng() % 2048) / 256.0;
      // Snap the rim to the subpixel grid so the blades' shared edges are exact.
      rim.push_back(s.vertex(std::round((cx + r * std::cos(angle)) * 256) / 256,
                             std::round((cy + r * std::sin(angle)) * 256) / 256));
    }
    for (int i = 0; i < blades; ++i) {
      // Alternate winding: the fill rule must not depend on orientation.
      if (i % 2) s.triangle(centre, rim[i], rim[(i + 1) % blades]);
      else s.triangle(rim[(i + 1) % blades], rim[i], centre);
    }
    const Framebuffer fb = execute(s.list, profile_exact());
    int max_writes = 0, covered = 0;
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        max_writes = std::max(max_writes, writes_at(fb, x, y));
        covered += writes_at(fb, x, y) > 0;
      }
    CHECK(max_writes == 1);
    // Every pixel within 10 px of the centre is inside the fan (r >= 20): no holes.
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x)
        if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) < 10) REQUIRE(writes_at(fb, x, y) == 1);
    CHECK(covered > 300);
  }
}

TEST_CASE("a jittered grid of triangles tiles the viewport: every pixel exactly once") {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    WindowScene s;
    const int n = 2 + static_cast<int>(rng() % 14);  // n x n cells over [0, 64]^2
    std::vector<std::uint32_t> idx((n + 1) * (n + 1));
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        double x = 64.0 * i / n, y = 64.0 * j / n;
        // Interior vertices jitter on the subpixel grid, a quarter of them onto pixel centres.
        if (i > 0 && i < n && j > 0 && j < n) {
          if (rng() % 4 == 0) {
            x = std::floor(x) + 0.5;
            y = std::floor(y) + 0.5;
          } else {
            x += static_cast<double>(static_cast<int>(rng() % 512) - 256) / 256.0;
            y += static_cast<double>(static_cast<int>(rng() % 512) - 256) / 256.0;
          }
        }
        idx[j * (n + 1) + i] = s.vertex(std::round(x * 256) / 256, std::round(y * 256) / 256);
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto a = idx[j * (n + 1) + i], b = idx[j * (n + 1) + i + 1];
        const auto c = idx[(j + 1) * (n + 1) + i + 1], d = idx[(j + 1) * (n + 1) + i];
        if ((i + j) % 2) {
          s.triangle(a, b, c);
          s.triangle(a, c, d);
        } else {
          s.triangle(a, b, d);
          s.triangle(b, c, d);
        }
      }
    for (FillRule rule : {FillRule::top_left, FillRule::bottom_left}) {
      Profile p = profile_exact();
      p.fill_rule = rule;
      const Framebuffer fb = execute(s.list, p);
      int wrong = 0;
      for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) wrong += writes_at(fb, x, y) != 1;
      CHECK_MESSAGE(wrong == 0, "grid " << n << " trial " << trial);
    }
  }
}

TEST_CASE("tiny and sliver triangles: coverage equals the sample points strictly inside") {
  // Brute force: a sample is covered iff inside by exact rational edge tests (no ties here:
  // vertices are at odd multiples of 1/512 px, sample points at multiples of 1/2).
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    WindowScene s;
    double v[3][2];
    const double scale = trial % 3 == 0 ? 1.5 : trial % 3 == 1 ? 6.0 : 40.0;
    for (auto& c : v)
      for (double& x : c) x = 32 + (static_cast<double>(rng() % 4096) / 4096.0 - 0.5) * scale;
    if (trial % 5 == 0) {  // a sliver: third vertex almost on the first edge
      v[2][0] = v[0][0] + (v[1][0] - v[0][0]) * 0.5 + 0.01;
      v[2][1] = v[0][1] + (v[1][1] - v[0][1]) * 0.5;
    }
    for (auto& c : v)
      for (double& x : c) x = (std::floor(x * 256) + 0.5) / 256;  // on the grid, off centres
    // Snapped vertices: the rasterizer rounds to 1/256, these are at half-steps; reproduce.
    double q[3][2];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 2; ++k) q[i][k] = std::nearbyint(v[i][k] * 256) / 256;
    s.triangle(s.vertex(v[0][0], v[0][1]), s.vertex(v[1][0], v[1][1]), s.vertex(v[2][0], v[2][1]));
    const Framebuffer fb = execute(s.list, profile_exact());
    const double area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        bool inside = area != 0;
        bool on_edge = false;
        for (int i = 0; i < 3 && inside; ++i) {
          const double* a = q[(i + 1) % 3];
          const double* b = q[(i + 2) % 3];
          const double e = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) * (area > 0 ? 1 : -1);
          if (e == 0) on_edge = true;
          inside = e >= 0;
        }
        if (on_edge) continue;  // the fill rule decides; tested above
        REQUIRE_MESSAGE(writes_at(fb, x, y) == (inside ? 1 : 0), "trial " << trial << " pixel " << x << "," << y);
      }
  }
}
