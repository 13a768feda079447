#include "ref/conform/conform_run.h"

#include "raster/decoded_textures.h"
#include "raster/execute.h"
#include "ref/base/files.h"
#include "ref/base/framebuffer_image.h"
#include "ref/bundle/bundle.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

constexpr std::array<std::pair<KitVariant, const char*>, 8> kVariantNames = {{
    {KitVariant::none, "none"},
    {KitVariant::float_matrices, "float-matrices"},
    {KitVariant::double_matrix, "double-matrix"},
    {KitVariant::float_view_coords, "float-view-coords"},
    {KitVariant::depth_pass_no_color, "depth-pass-no-color"},
    {KitVariant::window_framebuffer, "window-framebuffer"},
    {KitVariant::rgb_scale_on_unit0, "rgb-scale-on-unit0"},
    {KitVariant::half_float_target, "half-float-target"},
}};

// GL's fixed-function transform in float: glLoadMatrixf of the two matrices, the vertex as
// glVertex3f, eye = M v then clip = P eye, each row summed left to right (no FMA: the build
// uses -ffp-contract=off).
void float_matrix_positions(const Bundle& b, const CameraView& cam, raster::DrawList& L) {
  const KitGlMatrices m = kit_gl_matrices(cam, depth_range(b.mesh, cam));
  float M[4][4], P[4][4];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      M[r][c] = static_cast<float>(m.modelview(r, c));
      P[r][c] = static_cast<float>(m.projection(r, c));
    }
  for (std::size_t i = 0; i < b.mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& X = b.mesh.vertices[i];
    const float v[4] = {static_cast<float>(X.x()), static_cast<float>(X.y()), static_cast<float>(X.z()), 1.0f};
    float e[4], c[4];
    for (int r = 0; r < 4; ++r) e[r] = M[r][0] * v[0] + M[r][1] * v[1] + M[r][2] * v[2] + M[r][3] * v[3];
    for (int r = 0; r < 4; ++r) c[r] = P[r][0] * e[0] + P[r][1] * e[1] + P[r][2] * e[2] + P[r][3] * e[3];
    L.positions[i] = {c[0], c[1], c[2], c[3]};
  }
}

// One double matrix P M, applied in double and rounded once to float.
void double_matrix_positions(const Bundle& b, const CameraView& cam, raster::DrawList& L) {
  const KitGlMatrices m = kit_gl_matrices(cam, depth_range(b.mesh, cam));
  const Eigen::Matrix4d PM = m.projection * m.modelview;
  for (std::size_t i = 0; i < b.mesh.vertices.size(); ++i) {
    const Eigen::Vector4d c = PM * b.mesh.vertices[i].homogeneous();
    L.positions[i] = {static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()),
                      static_cast<float>(c.w())};
  }
}

// render.h's view-map coordinates with every operation in float.
void float_view_coords(const Bundle& b, const CameraView& cam, raster::DrawList& L) {
  const Eigen::Vector3f C = cam.center().cast<float>();
  for (std::size_t pi = 0; pi < b.passes.size(); ++pi) {
    const BundlePass& bp = b.passes[pi];
    if (bp.kind != BundlePass::Kind::term) continue;
    // The term's own view atlas size (an adaptive bundle cuts later terms shorter).
    const float Wv = static_cast<float>(b.view_size(bp.term)[0]);
    const float Hv = static_cast<float>(b.view_size(bp.term)[1]);
    raster::Pass& p = L.passes[pi];
    for (std::size_t e = 0; e < p.triangles.size(); ++e) {
      const int t = static_cast<int>(p.triangles[e]);
      const auto& tri = b.mesh.triangles[t];
      const int owner = b.slots == 3 ? tri[bp.slot] : t;
      const Eigen::Vector3f fx = b.frames[owner].x.cast<float>(), fy = b.frames[owner].y.cast<float>();
      const float tx = static_cast<float>(b.view_tiles[owner][0]), ty = static_cast<float>(b.view_tiles[owner][1]);
      const float N = static_cast<float>(b.owner_view_resolution(owner));
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3f d = C - b.mesh.vertices[tri[c]].cast<float>();
        const float len = std::sqrt(d.x() * d.x() + d.y() * d.y() + d.z() * d.z());
        const float dx = d.x() / len, dy = d.y() / len, dz = d.z() / len;
        const float x = dx * fx.x() + dy * fx.y() + dz * fx.z();
        const float y = dx * fy.x() + dy * fy.y() + dz * fy.z();
        p.texcoord1[e * 3 + c] = {(tx + 1 + (x + 1) * N / 2) / Wv, (ty + 1 + (y + 1) * N / 2) / Hv};
      }
    }
  }
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n') c = ' ';
  return s;
}

}  // namespace

std::string_view to_string(KitVariant v) {
  for (const auto& [k, n] : kVariantNames)
    if (k == v) return n;
  return "none";
}

KitVariant parse_variant(std::string_view s) {
  std::string names;
  for (const auto& [k, n] : kVariantNames) {
    if (s == n) return k;
    names += (names.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("unknown variant '" + std::string(s) + "' (expected one of: " + names + ")");
}

const std::vector<KitVariant>& all_variants() {
  static const std::vector<KitVariant> v = {KitVariant::float_matrices,      KitVariant::double_matrix,
                                            KitVariant::float_view_coords,   KitVariant::depth_pass_no_color,
                                            KitVariant::window_framebuffer, KitVariant::rgb_scale_on_unit0,
                                            KitVariant::half_float_target};
  return v;
}

bool variant_needs_gl(KitVariant v) {
  return v == KitVariant::window_framebuffer || v == KitVariant::rgb_scale_on_unit0 ||
         v == KitVariant::half_float_target;
}

raster::DrawList kit_draw_list(const Bundle& b, const CameraView& cam, RenderFault fault, KitVariant variant) {
  raster::DrawList L = build_draw_list(b, cam, fault);
  if (variant != KitVariant::none && fault != RenderFault::none)
    throw std::invalid_argument("a fault and a variant cannot be combined");
  switch (variant) {
    case KitVariant::float_matrices: float_matrix_positions(b, cam, L); break;
    case KitVariant::double_matrix: double_matrix_positions(b, cam, L); break;
    case KitVariant::float_view_coords: float_view_coords(b, cam, L); break;
    case KitVariant::depth_pass_no_color:
      // The black pre-pass added instead of written: the colour stays the clear colour, as
      // with glColorMask(GL_FALSE, ...) (the depth test and writes are unchanged).
      L.passes.front().blend = raster::Blend::add;
      break;
    default: break;
  }
  return L;
}

KitRenderer reference_renderer(const raster::Profile& profile, int threads) {
  // A kit's tests draw each bundle from several cameras: its BC1 textures are decoded once
  // for all of them (raster/decoded_textures.h; the cache is thread-safe and found by content).
  auto decoded = std::make_shared<raster::DecodedTextures>();
  return [&profile, threads, decoded](const raster::DrawList& list) {
    raster::ExecuteOptions eo;
    eo.threads = threads;
    eo.decoded = decoded.get();
    return framebuffer_to_image(raster::execute(list, profile, eo), true);
  };
}

KitRunResult run_kit(const Kit& kit, const KitRunOptions& o, const KitRenderer& render) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path actual = o.actual.empty() ? kit.dir / kKitActualDir : o.actual;
  KitRunResult result;
  std::map<std::string, Bundle> bundles;
  const std::vector<const KitTest*> selected = select_tests(kit, o.cases);
  for (std::size_t k = 0; k < selected.size(); ++k) {
    if (!o.shard.holds(k)) continue;
    const KitTest* t = selected[k];
    auto it = bundles.find(t->bundle);
    if (it == bundles.end()) {
      bundles.clear();  // one bundle in memory at a time (the kit lists a case's tests together)
      it = bundles.emplace(t->bundle, read_bundle(kit.dir / t->bundle)).first;
    }
    const Bundle& b = it->second;
    // The path rule (ref/base/files.h): no link out of the actual folder is written through.
    const fs::path file = path_inside(actual, t->case_name + "/" + t->camera + ".png", "test " + t->name);
    raster::DrawList list;
    try {
      list = kit_draw_list(b, bundle_camera(b, t->camera), o.fault, o.variant);
    } catch (const std::invalid_argument& e) {
      if (o.fault == RenderFault::none) throw;
      result.skipped.push_back(t->name + ": " + one_line(e.what()));
      std::error_code ec;
      fs::remove(file, ec);
      continue;
    }
    const ImageU8 img = render(list);
    if (img.width != t->width || img.height != t->height || img.channels != 3)
      throw std::runtime_error(t->name + ": the renderer returned a " + std::to_string(img.width) + "x" +
                               std::to_string(img.height) + " image, expected " + std::to_string(t->width) +
                               "x" + std::to_string(t->height) + " RGB");
    fs::create_directories(file.parent_path());
    write_image(file.string(), img);
    ++result.images;
    if (o.progress) std::fprintf(stderr, "conform run: %s\n", t->name.c_str());
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace lfm
