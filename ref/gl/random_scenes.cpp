#include "ref/gl/random_scenes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace lfm::gl {

namespace {

using raster::ClipPosition;
using raster::DrawList;
using raster::TexCoord;

// splitmix64 (Steele, Lea, Flood 2014): decorrelates neighbouring (seed, index) pairs.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class SceneRandom {
 public:
  explicit SceneRandom(std::uint64_t seed) : engine_(seed) {}
  std::uint64_t bits() { return engine_(); }
  // [0, 1) from the top 53 bits.
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double range(double lo, double hi) { return lo + (hi - lo) * unit(); }
  // Log-uniform in [lo, hi), lo > 0: sizes and w spread over orders of magnitude.
  double log_range(double lo, double hi) { return lo * std::pow(hi / lo, unit()); }
  // Uniform integer in [lo, hi] (modulo bias below 2^-40 for these small ranges).
  int integer(int lo, int hi) {
    return lo + static_cast<int>(engine_() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return unit() < p; }
  // Index chosen with the given relative weights.
  template <std::size_t N>
  int weighted(const std::array<double, N>& w) {
    double total = 0;
    for (double x : w) total += x;
    double r = unit() * total;
    for (std::size_t i = 0; i < N; ++i) {
      if (r < w[i]) return static_cast<int>(i);
      r -= w[i];
    }
    return static_cast<int>(N - 1);
  }
  template <class T>
  void shuffle(std::vector<T>& v) {  // Fisher-Yates with our own integers
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[integer(0, static_cast<int>(i - 1))]);
  }

 private:
  std::mt19937_64 engine_;
};

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec3 normalized(Vec3 a) {
  const double n = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  return n > 0 ? (1.0 / n) * a : Vec3{0, 0, 1};
}

// A uniformly random direction (z = cos theta uniform, azimuth uniform).
Vec3 random_direction(SceneRandom& r) {
  const double z = r.range(-1, 1), a = r.range(0, 2 * std::numbers::pi);
  const double s = std::sqrt(1 - z * z);
  return {s * std::cos(a), s * std::sin(a), z};
}

// A GL perspective camera (gluPerspective's matrix) looking down -z.
struct Camera {
  double near = 0.1, far = 50, tan_half_fovy = 1, aspect = 1;

  ClipPosition project(Vec3 e) const {
    const double f = 1.0 / tan_half_fovy;
    const double zc = (far + near) / (near - far) * e.z + 2 * far * near / (near - far);
    return {static_cast<float>(f / aspect * e.x), static_cast<float>(f * e.y),
            static_cast<float>(zc), static_cast<float>(-e.z)};
  }
  // The eye-space point at depth d (distance along -z) seen at NDC (nx, ny).
  Vec3 at_ndc(double nx, double ny, double d) const {
    return {nx * d * tan_half_fovy * aspect, ny * d * tan_half_fovy, -d};
  }
};

struct Builder {
  DrawList& list;
  SceneRandom& r;
  Camera cam;
  std::vector<std::array<double, 2>> param;  // per-vertex surface parameter for texcoords
  std::vector<std::string> families;
  bool aligned = false;

  std::uint32_t vertex(ClipPosition p, double u, double v) {
    list.positions.push_back(p);
    param.push_back({u, v});
    return static_cast<std::uint32_t>(list.positions.size() - 1);
  }
  std::uint32_t eye_vertex(Vec3 e, double u, double v) { return vertex(cam.project(e), u, v); }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    // Random winding: no culling, and both orientations must rasterize the same.
    if (r.chance(0.5)) std::swap(b, c);
    list.triangles.push_back({a, b, c});
  }
  double pixel_ndc_x() const { return 2.0 / list.viewport.width; }
  double pixel_ndc_y() const { return 2.0 / list.viewport.height; }
  // Random w, spread over the perspective range.
  double random_w() { return r.log_range(0.1, 50.0); }
  ClipPosition clip_from_ndc(double nx, double ny, double nz, double w) const {
    return {static_cast<float>(nx * w), static_cast<float>(ny * w), static_cast<float>(nz * w),
            static_cast<float>(w)};
  }

  // A plane patch facing the camera, tilted by up to `tilt`.
  struct Patch {
    Vec3 centre, tu, tv;  // tu, tv: half extents along the patch's axes
  };
  Patch random_patch(double tilt, double min_d, double max_d, double size_lo, double size_hi) {
    const double d = r.log_range(min_d, max_d);
    const Vec3 centre = cam.at_ndc(r.range(-0.8, 0.8), r.range(-0.8, 0.8), d);
    const Vec3 normal = normalized(Vec3{0, 0, 1} + tilt * random_direction(r));
    Vec3 a = normalized(cross(normal, random_direction(r)));
    const Vec3 b = cross(normal, a);
    const double half = d * cam.tan_half_fovy * r.range(size_lo, size_hi);
    return {centre, half * r.range(0.4, 1.0) * a, half * r.range(0.4, 1.0) * b};
  }

  void grid() {
    families.push_back("grid");
    const Patch p = random_patch(r.range(0, 4), cam.near * 0.5, cam.far * 1.2, 0.1, 2.5);
    const int nx = r.integer(1, 24), ny = r.integer(1, 24);
    const double jitter = r.chance(0.5) ? 0.0 : r.range(0, 0.35);
    const int diagonal_mode = r.integer(0, 2);  // 0: all one way, 1: the other, 2: random
    std::vector<std::uint32_t> ids;
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        double a = static_cast<double>(i) / nx, b = static_cast<double>(j) / ny;
        if (i > 0 && i < nx) a += jitter * r.range(-0.5, 0.5) / nx;
        if (j > 0 && j < ny) b += jitter * r.range(-0.5, 0.5) / ny;
        const Vec3 e = p.centre + (2 * a - 1) * p.tu + (2 * b - 1) * p.tv;
        ids.push_back(eye_vertex(e, a, b));
      }
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::uint32_t v00 = ids[j * (nx + 1) + i], v10 = ids[j * (nx + 1) + i + 1];
        const std::uint32_t v01 = ids[(j + 1) * (nx + 1) + i], v11 = ids[(j + 1) * (nx + 1) + i + 1];
        const bool flip = diagonal_mode == 2 ? r.chance(0.5) : diagonal_mode == 1;
        if (flip) {
          triangle(v00, v10, v11);
          triangle(v00, v11, v01);
        } else {
          triangle(v00, v10, v01);
          triangle(v10, v11, v01);
        }
      }
  }

  void fan() {
    families.push_back("fan");
    const Patch p = random_patch(r.range(0, 2), cam.near * 1.5, cam.far * 0.9, 0.05, 1.2);
    const int n = r.integer(3, 32);
    const double bump = r.chance(0.5) ? 0.0 : r.range(0, 0.5);
    const Vec3 normal = normalized(cross(p.tu, p.tv));
    const double scale = std::sqrt(p.tu.x * p.tu.x + p.tu.y * p.tu.y + p.tu.z * p.tu.z);
    const std::uint32_t centre = eye_vertex(p.centre + bump * scale * normal, 0.5, 0.5);
    std::vector<std::uint32_t> ring;
    const double phase = r.range(0, 2 * std::numbers::pi);
    for (int k = 0; k < n; ++k) {
      const double a = phase + 2 * std::numbers::pi * (k + r.range(-0.3, 0.3)) / n;
      const double rad = r.range(0.6, 1.0);
      const double c = std::cos(a) * rad, s = std::sin(a) * rad;
      ring.push_back(eye_vertex(p.centre + c * p.tu + s * p.tv, 0.5 + 0.5 * c, 0.5 + 0.5 * s));
    }
    for (int k = 0; k < n; ++k) triangle(centre, ring[k], ring[(k + 1) % n]);
  }

  void huge() {
    families.push_back("huge");
    const int count = r.integer(1, 3);
    for (int t = 0; t < count; ++t) {
      const double reach = r.chance(0.1) ? r.log_range(30, 1000) : r.log_range(1.0, 30);
      std::array<std::uint32_t, 3> v{};
      for (auto& id : v)
        id = vertex(clip_from_ndc(r.range(-reach, reach), r.range(-reach, reach),
                                  r.range(-0.95, 0.95), random_w()),
                    r.unit(), r.unit());
      triangle(v[0], v[1], v[2]);
    }
  }

  void tiny() {
    families.push_back("tiny");
    const int count = r.integer(10, 200);
    for (int t = 0; t < count; ++t) {
      const double size = r.log_range(0.05, 4.0);
      const double cx = r.range(-1.05, 1.05), cy = r.range(-1.05, 1.05), cz = r.range(-0.9, 0.9);
      const double w = random_w();
      std::array<std::uint32_t, 3> v{};
      for (auto& id : v)
        id = vertex(clip_from_ndc(cx + size * pixel_ndc_x() * r.range(-1, 1),
                                  cy + size * pixel_ndc_y() * r.range(-1, 1),
                                  cz + r.range(-0.01, 0.01), w),
                    r.unit(), r.unit());
      triangle(v[0], v[1], v[2]);
    }
  }

  void sliver() {
    families.push_back("sliver");
    const int count = r.integer(3, 30);
    const bool shared_hub = r.chance(0.5);
    const double hx = r.range(-1, 1), hy = r.range(-1, 1);
    const std::uint32_t hub = vertex(clip_from_ndc(hx, hy, r.range(-0.5, 0.5), 1.0), 0.5, 0.5);
    for (int t = 0; t < count; ++t) {
      const double ax = shared_hub ? hx : r.range(-1.2, 1.2), ay = shared_hub ? hy : r.range(-1.2, 1.2);
      const double bx = r.range(-1.2, 1.2), by = r.range(-1.2, 1.2);
      const double len_px = std::hypot((bx - ax) / pixel_ndc_x(), (by - ay) / pixel_ndc_y());
      if (len_px < 1) continue;
      // The third corner: a point along the needle pushed sideways by a fraction of a pixel.
      const double f = r.range(0.1, 0.9), width_px = r.log_range(0.001, 0.7);
      const double px = -(by - ay) / pixel_ndc_y() / len_px, py = (bx - ax) / pixel_ndc_x() / len_px;
      const double cx = ax + f * (bx - ax) + width_px * px * pixel_ndc_x();
      const double cy = ay + f * (by - ay) + width_px * py * pixel_ndc_y();
      const std::uint32_t a =
          shared_hub ? hub : vertex(clip_from_ndc(ax, ay, r.range(-0.5, 0.5), random_w()), 0, 0);
      const std::uint32_t b = vertex(clip_from_ndc(bx, by, r.range(-0.5, 0.5), random_w()), 1, 0);
      const std::uint32_t c = vertex(clip_from_ndc(cx, cy, r.range(-0.5, 0.5), random_w()), f, 1);
      triangle(a, b, c);
    }
  }

  void layers() {
    families.push_back("layers");
    const int count = r.integer(2, 6);
    // Depths sorted apart so that the layers never intersect: each quad lies in a slab.
    const double d0 = r.log_range(cam.near * 1.5, cam.far * 0.3);
    for (int k = 0; k < count; ++k) {
      const double d = d0 * std::pow(1.35, k);
      const Vec3 c = cam.at_ndc(r.range(-0.3, 0.3), r.range(-0.3, 0.3), d);
      const double half = d * cam.tan_half_fovy * r.range(0.3, 1.0);
      const Vec3 a = normalized(Vec3{r.range(-1, 1), r.range(-1, 1), 0});
      const Vec3 b = Vec3{-a.y, a.x, 0};
      const auto corner = [&](double s, double t) {
        return eye_vertex(c + (s * half) * a + (t * half) * b, 0.5 + 0.5 * s, 0.5 + 0.5 * t);
      };
      if (r.chance(0.5)) {
        triangle(corner(-1, -1), corner(1, -1), corner(0, 1));
      } else {
        const std::uint32_t v00 = corner(-1, -1), v10 = corner(1, -1), v11 = corner(1, 1),
                            v01 = corner(-1, 1);
        triangle(v00, v10, v11);
        triangle(v00, v11, v01);
      }
    }
  }

  void crossing() {
    families.push_back("crossing");
    const double d = r.log_range(cam.near * 2, cam.far * 0.5);
    const Vec3 c = cam.at_ndc(r.range(-0.3, 0.3), r.range(-0.3, 0.3), d);
    for (int k = 0; k < 2; ++k) {
      const Vec3 normal = normalized(Vec3{r.range(-0.8, 0.8), r.range(-0.8, 0.8), 1});
      const Vec3 a = normalized(cross(normal, random_direction(r)));
      const Vec3 b = cross(normal, a);
      const double half = d * cam.tan_half_fovy * r.range(0.3, 0.9);
      const std::uint32_t v0 = eye_vertex(c + (-half) * a + (-half) * b, 0, 0);
      const std::uint32_t v1 = eye_vertex(c + half * a + (-half) * b, 1, 0);
      const std::uint32_t v2 = eye_vertex(c + half * a + half * b, 1, 1);
      const std::uint32_t v3 = eye_vertex(c + (-half) * a + half * b, 0, 1);
      triangle(v0, v1, v2);
      triangle(v0, v2, v3);
    }
  }

  void clip() {
    families.push_back("clip");
    const int count = r.integer(5, 60);
    for (int t = 0; t < count; ++t) {
      std::array<std::uint32_t, 3> v{};
      for (auto& id : v) {
        const double w = random_w();
        id = vertex({static_cast<float>(r.range(-1.5, 1.5) * w), static_cast<float>(r.range(-1.5, 1.5) * w),
                     static_cast<float>(r.range(-1.3, 1.3) * w), static_cast<float>(w)},
                    r.unit(), r.unit());
      }
      triangle(v[0], v[1], v[2]);
    }
  }

  void aligned_quad() {
    families.push_back("aligned");
    aligned = true;
    // A constant w other than 1 keeps the mapping affine but changes the float arithmetic.
    const double w = r.chance(0.5) ? 1.0 : r.log_range(0.5, 8.0);
    const double z = r.range(-0.5, 0.5);
    const std::uint32_t v00 = vertex(clip_from_ndc(-1, -1, z, w), 0, 0);
    const std::uint32_t v10 = vertex(clip_from_ndc(1, -1, z, w), 1, 0);
    const std::uint32_t v11 = vertex(clip_from_ndc(1, 1, z, w), 1, 1);
    const std::uint32_t v01 = vertex(clip_from_ndc(-1, 1, z, w), 0, 1);
    if (r.chance(0.5)) {
      triangle(v00, v10, v11);
      triangle(v00, v11, v01);
    } else {
      triangle(v00, v10, v01);
      triangle(v10, v11, v01);
    }
  }
};

// Texture content scaled to `amplitude` so that sums over many additive passes stay
// informative instead of saturating at 255 everywhere.
raster::Texture random_texture(SceneRandom& r, int width, int height) {
  raster::Texture t;
  t.width = width;
  t.height = height;
  t.format = r.chance(0.5) ? raster::TextureFormat::rgb8 : raster::TextureFormat::rgba8;
  t.filter = r.chance(0.5) ? raster::Filter::nearest : raster::Filter::bilinear;
  const int channels = t.channels();
  t.texels.resize(static_cast<std::size_t>(width) * height * channels);
  constexpr std::array<double, 4> kAmplitudes = {255, 160, 96, 48};
  const double amplitude = kAmplitudes[r.weighted(std::array<double, 4>{2, 2, 3, 3})];
  const int kind = r.weighted(std::array<double, 4>{4, 2, 1, 1});  // noise, gradient, checker, extremes
  constexpr std::array<std::uint8_t, 6> kExtremes = {0, 1, 127, 128, 254, 255};
  std::array<std::uint8_t, 4> check_a{}, check_b{};
  for (int c = 0; c < 4; ++c) {
    check_a[c] = static_cast<std::uint8_t>(r.integer(0, static_cast<int>(amplitude)));
    check_b[c] = static_cast<std::uint8_t>(r.integer(0, static_cast<int>(amplitude)));
  }
  std::array<double, 4> gx{}, gy{}, g0{};
  for (int c = 0; c < 4; ++c) gx[c] = r.range(-1, 1), gy[c] = r.range(-1, 1), g0[c] = r.unit();
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) {
        double v = 0;
        switch (kind) {
          case 0: v = r.unit() * (amplitude + 1); break;
          case 1: {
            const double g = g0[c] + 0.5 * (gx[c] * x / width + gy[c] * y / height);
            v = std::clamp(g, 0.0, 1.0) * amplitude + r.range(0, 8);
            break;
          }
          case 2: v = ((x + y) % 2 == 0 ? check_a : check_b)[c]; break;
          default: v = kExtremes[r.integer(0, static_cast<int>(kExtremes.size()) - 1)]; break;
        }
        t.texels[(static_cast<std::size_t>(y) * width + x) * channels + c] =
            static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
      }
  return t;
}

std::array<int, 2> random_texture_size(SceneRandom& r) {
  constexpr std::array<std::array<int, 2>, 9> kSizes = {{{1, 1}, {2, 2}, {3, 5}, {5, 3}, {16, 16},
                                                         {32, 8}, {64, 64}, {128, 128}, {257, 129}}};
  if (r.chance(0.4)) return kSizes[r.integer(0, static_cast<int>(kSizes.size()) - 1)];
  return {static_cast<int>(r.log_range(1, 301)), static_cast<int>(r.log_range(1, 301))};
}

// Texture coordinates for one unit of one pass.
std::vector<TexCoord> pass_texcoords(SceneRandom& r, const Builder& b, const raster::Pass& pass,
                                     const raster::Texture& tex) {
  std::vector<TexCoord> out;
  out.reserve(pass.triangles.size() * 3);
  const int mode = b.aligned ? 3 : r.weighted(std::array<double, 3>{55, 25, 20});
  // Affine map of the surface parameter; `span` above 1 runs into clamp-to-edge.
  const double span = r.chance(0.6) ? 1.0 : r.range(0.3, 3.0);
  const double angle = r.chance(0.5) ? 0.0 : r.range(0, 2 * std::numbers::pi);
  const double ca = std::cos(angle) * span, sa = std::sin(angle) * span;
  const double s0 = r.chance(0.5) ? 0.0 : r.range(-0.3, 0.3), t0 = r.chance(0.5) ? 0.0 : r.range(-0.3, 0.3);
  const bool to_centre = r.chance(0.5);
  for (std::uint32_t tri : pass.triangles)
    for (int c = 0; c < 3; ++c) {
      const auto& p = b.param[b.list.triangles[tri][c]];
      double s = 0, t = 0;
      switch (mode) {
        case 1:
          s = r.range(-0.25, 1.25), t = r.range(-0.25, 1.25);
          break;
        case 3:
          s = p[0], t = p[1];
          break;
        default:
          s = s0 + ca * (p[0] - 0.5) - sa * (p[1] - 0.5) + 0.5;
          t = t0 + sa * (p[0] - 0.5) + ca * (p[1] - 0.5) + 0.5;
          if (mode == 2) {  // on texel boundaries k / size, or texel centres (k + 1/2) / size
            const double off = to_centre ? 0.5 : 0.0;
            s = (std::round(s * tex.width - off) + off) / tex.width;
            t = (std::round(t * tex.height - off) + off) / tex.height;
          }
      }
      out.push_back({static_cast<float>(s), static_cast<float>(t)});
    }
  return out;
}

const char* depth_scheme_name(int scheme) {
  constexpr std::array<const char*, 4> kNames = {"lfm", "off", "less", "mixed"};
  return kNames[scheme];
}

}  // namespace

RandomScene make_random_scene(std::uint64_t seed, int index) {
  SceneRandom r(splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(index))));
  RandomScene scene;
  DrawList& list = scene.list;

  const int size_class = r.weighted(std::array<double, 3>{85, 10, 5});
  constexpr std::array<std::array<int, 2>, 3> kSides = {{{32, 200}, {200, 320}, {400, 640}}};
  list.width = r.integer(kSides[size_class][0], kSides[size_class][1]);
  list.height = r.integer(kSides[size_class][0], kSides[size_class][1]);
  const bool aligned = r.chance(0.06);
  switch (r.weighted(std::array<double, 3>{60, 30, 10})) {
    case 0: list.viewport = {0, 0, list.width, list.height}; break;
    case 1: {
      const int w = r.integer(list.width / 2, list.width), h = r.integer(list.height / 2, list.height);
      list.viewport = {r.integer(0, list.width - w), r.integer(0, list.height - h), w, h};
      break;
    }
    default: {  // partly outside the framebuffer
      const int w = r.integer(list.width / 2, list.width * 13 / 10);
      const int h = r.integer(list.height / 2, list.height * 13 / 10);
      list.viewport = {r.integer(-list.width / 4, list.width / 2),
                       r.integer(-list.height / 4, list.height / 2), w, h};
    }
  }
  if (aligned) {  // even sizes, so that half-size textures have integer sizes
    list.viewport.width = std::max(2, list.viewport.width & ~1);
    list.viewport.height = std::max(2, list.viewport.height & ~1);
  }
  if (!r.chance(0.2))
    for (int c = 0; c < 4; ++c) list.clear_color[c] = static_cast<std::uint8_t>(r.integer(0, 64));
  list.clear_depth = r.chance(0.8) ? 1.0f : static_cast<float>(r.range(0.5, 1.0));

  Builder b{list, r, {}, {}, {}, false};
  b.cam.near = r.log_range(0.1, 1.0);
  b.cam.far = r.range(20, 60);
  b.cam.tan_half_fovy = std::tan(r.range(30, 90) * std::numbers::pi / 360);
  b.cam.aspect = static_cast<double>(list.viewport.width) / list.viewport.height;
  if (aligned) {
    b.aligned_quad();
  } else {
    const int families = r.integer(1, 3);
    for (int f = 0; f < families; ++f) {
      switch (r.weighted(std::array<double, 8>{3, 2, 1, 2, 2, 2, 1, 2})) {
        case 0: b.grid(); break;
        case 1: b.fan(); break;
        case 2: b.huge(); break;
        case 3: b.tiny(); break;
        case 4: b.sliver(); break;
        case 5: b.layers(); break;
        case 6: b.crossing(); break;
        default: b.clip(); break;
      }
    }
  }

  const int texture_count = r.integer(1, 6);
  for (int i = 0; i < texture_count; ++i) {
    std::array<int, 2> size = random_texture_size(r);
    if (aligned) {
      constexpr std::array<double, 3> kRatios = {0.5, 1.0, 2.0};
      const double ratio = kRatios[r.integer(0, 2)];
      size = {static_cast<int>(list.viewport.width * ratio), static_cast<int>(list.viewport.height * ratio)};
    }
    list.textures.push_back(random_texture(r, size[0], size[1]));
  }

  const int pass_count = r.integer(1, 12);
  const int depth_scheme = r.weighted(std::array<double, 4>{65, 15, 10, 10});
  const auto all = [&] {
    std::vector<std::uint32_t> v(list.triangles.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint32_t>(i);
    return v;
  };
  for (int p = 0; p < pass_count; ++p) {
    raster::Pass pass;
    pass.triangles = all();
    const int order = p == 0 ? (r.chance(0.8) ? 0 : 1) : r.weighted(std::array<double, 3>{50, 15, 35});
    if (order >= 1) r.shuffle(pass.triangles);
    if (order == 2) {
      const double keep = r.range(0.3, 0.9);
      std::vector<std::uint32_t> subset;
      for (std::uint32_t t : pass.triangles)
        if (r.chance(keep)) subset.push_back(t);
      pass.triangles = std::move(subset);
    }
    pass.combine = r.chance(0.7) ? raster::Combine::modulate : raster::Combine::texture0;
    constexpr std::array<int, 3> kScales = {1, 2, 4};
    pass.rgb_scale = kScales[r.weighted(std::array<double, 3>{60, 25, 15})];
    if (p == 0)
      pass.blend = std::array{raster::Blend::none, raster::Blend::add,
                              raster::Blend::reverse_subtract}[r.weighted(std::array<double, 3>{30, 60, 10})];
    else
      pass.blend = r.chance(0.72) ? raster::Blend::add : raster::Blend::reverse_subtract;
    switch (depth_scheme) {
      case 0: pass.depth = p == 0 ? raster::DepthMode::less_write : raster::DepthMode::equal; break;
      case 1: pass.depth = raster::DepthMode::off; break;
      case 2: pass.depth = raster::DepthMode::less_write; break;
      default:
        pass.depth = std::array{raster::DepthMode::off, raster::DepthMode::less_write,
                                raster::DepthMode::equal}[r.integer(0, 2)];
    }
    pass.texture0 = r.integer(0, texture_count - 1);
    pass.texcoord0 = pass_texcoords(r, b, pass, list.textures[pass.texture0]);
    if (pass.combine == raster::Combine::modulate) {
      pass.texture1 = r.integer(0, texture_count - 1);
      pass.texcoord1 = pass_texcoords(r, b, pass, list.textures[pass.texture1]);
    }
    list.passes.push_back(std::move(pass));
  }

  std::string fams;
  for (const auto& f : b.families) fams += (fams.empty() ? "" : "+") + f;
  const auto& v = list.viewport;
  scene.description = std::to_string(list.width) + "x" + std::to_string(list.height) + " vp " +
                      std::to_string(v.x) + "," + std::to_string(v.y) + " " +
                      std::to_string(v.width) + "x" + std::to_string(v.height) + "; " + fams + "; " +
                      std::to_string(list.triangles.size()) + " triangles, " +
                      std::to_string(pass_count) + " passes, depth " + depth_scheme_name(depth_scheme);
  return scene;
}

raster::DrawList random_scene(std::uint64_t seed, int index) {
  return make_random_scene(seed, index).list;
}

namespace {

// One random BC1 block with channels at most `top` (of 31 / 63 / 31, the texture's amplitude).
void random_bc1_block(SceneRandom& r, const std::array<int, 3>& top, std::uint8_t* block) {
  auto colour = [&](bool extreme) {
    int v[3];
    for (int c = 0; c < 3; ++c) v[c] = extreme ? (r.chance(0.5) ? 0 : top[c]) : r.integer(0, top[c]);
    return static_cast<std::uint16_t>((v[0] << 11) | (v[1] << 5) | v[2]);
  };
  // Kinds: any two endpoints (either mode), 4-colour, 3-colour (index 3 black), equal
  // endpoints (3-colour mode with one colour), extreme channel values (0 or the top).
  const int kind = r.weighted(std::array<double, 5>{3, 2, 2, 1, 2});
  std::uint16_t c0 = colour(kind == 4), c1 = colour(kind == 4);
  if (kind == 1 && c0 < c1) std::swap(c0, c1);
  if (kind == 1 && c0 == c1) {
    if (c0 == 0) c0 = 1;
    c1 = static_cast<std::uint16_t>(c0 - 1);
  }
  if (kind == 2 && c0 > c1) std::swap(c0, c1);
  if (kind == 3) c1 = c0;
  const std::uint64_t indices = r.bits();
  block[0] = c0 & 255, block[1] = c0 >> 8, block[2] = c1 & 255, block[3] = c1 >> 8;
  for (int k = 0; k < 4; ++k) block[4 + k] = static_cast<std::uint8_t>(indices >> (8 * k));
}

}  // namespace

RandomScene make_random_bc1_scene(std::uint64_t seed, int index) {
  RandomScene scene = make_random_scene(seed, index);
  // A stream of its own, so the scene's geometry, passes and coordinates are make_random_scene's.
  constexpr std::uint64_t kBc1Stream = 0x6263315f626c6f63ull;  // "bc1_bloc"
  SceneRandom r(splitmix64(splitmix64(seed ^ kBc1Stream) + static_cast<std::uint64_t>(index)));
  int converted = 0;
  for (raster::Texture& t : scene.list.textures) {
    if (!r.chance(0.75)) continue;
    // Amplitudes as random_texture's, so that twelve additive passes do not simply saturate.
    constexpr std::array<double, 4> kAmplitudes = {255, 160, 96, 48};
    const double amplitude = kAmplitudes[r.weighted(std::array<double, 4>{2, 2, 3, 3})];
    const std::array<int, 3> top = {static_cast<int>(amplitude * 31 / 255),
                                    static_cast<int>(amplitude * 63 / 255),
                                    static_cast<int>(amplitude * 31 / 255)};
    t.format = raster::TextureFormat::bc1;
    t.texels.assign(t.texel_bytes(), 0);
    for (std::size_t b = 0; b < t.texels.size(); b += 8) random_bc1_block(r, top, &t.texels[b]);
    ++converted;
  }
  scene.description += "; " + std::to_string(converted) + " of " +
                       std::to_string(scene.list.textures.size()) + " textures bc1";
  return scene;
}

}  // namespace lfm::gl
