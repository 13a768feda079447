#include "ref/render/render.h"

#include "ref/render/bc1_faults.h"

#include "raster/decoded_textures.h"
#include "raster/parallel.h"
#include "ref/base/framebuffer_image.h"
#include "ref/bundle/tiling.h"
#include "ref/resampling/unseen_surface.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

namespace lfm {

namespace {

using raster::DrawList;
using raster::TexCoord;

constexpr std::array<std::pair<RenderFault, const char*>, 10> kFaultNames = {{
    {RenderFault::none, "none"},
    {RenderFault::drop_pass, "drop-pass"},
    {RenderFault::swap_term_textures, "swap-term-textures"},
    {RenderFault::add_for_subtract, "add-for-subtract"},
    {RenderFault::half_pixel_offset, "half-pixel-offset"},
    {RenderFault::mirror_view_map, "mirror-view-map"},
    {RenderFault::slot_rect_off_by_one, "slot-rect-off-by-one"},
    {RenderFault::bc1_thirds_rounding, "bc1-thirds-rounding"},
    {RenderFault::bc1_no_three_colour, "bc1-no-three-colour"},
    {RenderFault::bc1_blocks_transposed, "bc1-blocks-transposed"},
}};

raster::Texture texture_of(const Atlas& a, RenderFault fault) {
  raster::Texture t;
  t.width = a.width;
  t.height = a.height;
  t.filter = raster::Filter::bilinear;
  // A BC1 atlas (bc1, vq+bc1) goes in as its blocks, so each profile decodes them its own way
  // (bc1_decode); a VQ atlas as its decoded texels.
  const bool bc1 = a.format == AtlasFormat::bc1 || a.format == AtlasFormat::vq_bc1;
  const bool faulted = bc1 && is_bc1_fault(fault);  // decoded here, broken
  t.format = bc1 && !faulted ? raster::TextureFormat::bc1 : raster::TextureFormat::rgb8;
  t.texels = faulted ? faulty_bc1_texels(a.bc1.data(), a.width, a.height, bc1_fault_of(fault)) : bc1 ? a.bc1 : a.rgb;
  return t;
}

int hardware_threads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Runs body(row) for rows 0..h-1 on `threads` threads (0: all); each row writes only its own.
template <class F>
void for_rows(int h, int threads, F body) {
  parallel_for(h, hardware_threads(threads), [&](int y) { body(y); });
}

struct BuiltList {
  DrawList list;
  std::vector<const Atlas*> atlas_of_texture;  // per draw-list texture (nullptr: black)
  std::vector<int> bundle_pass;                 // per draw-list pass: index into Bundle::passes
};

// copy_texels false: the textures keep their sizes but no texels (the list is not executed:
// plan_coverage and render_float need only positions, coordinates and atlas pointers).
BuiltList build(const Bundle& b, const CameraView& cam, RenderFault fault, bool copy_texels = true) {
  BuiltList out;
  DrawList& L = out.list;
  L.width = cam.width;
  L.height = cam.height;
  L.viewport = {0, 0, cam.width, cam.height};
  L.clear_color = {b.background[0], b.background[1], b.background[2], 0};
  L.clear_depth = 1.0f;
  const DepthRange range = depth_range(b.mesh, cam);
  const double half_px_x = 1.0 / cam.width, half_px_y = 1.0 / cam.height;  // NDC of 0.5 px
  for (const auto& v : b.mesh.vertices) {
    raster::ClipPosition p = clip_position(cam, range, v);
    if (fault == RenderFault::half_pixel_offset) {
      p.x = static_cast<float>(p.x + half_px_x * p.w);
      p.y = static_cast<float>(p.y + half_px_y * p.w);
    }
    L.positions.push_back(p);
  }
  const int nt = static_cast<int>(b.mesh.triangles.size());
  for (const auto& t : b.mesh.triangles)
    L.triangles.push_back({static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]),
                           static_cast<std::uint32_t>(t[2])});

  // Textures: 0 = black 1x1; then every present atlas.
  raster::Texture black;
  black.width = black.height = 1;
  black.texels = {0, 0, 0};
  L.textures.push_back(black);
  out.atlas_of_texture.push_back(nullptr);
  std::vector<std::array<int, 2>> surface_tex(b.rank, {-1, -1}), view_tex(b.rank, {-1, -1});
  for (int k = 0; k < b.rank; ++k)
    for (int s = 0; s < 2; ++s) {
      auto add = [&](const Atlas& a) {
        if (!a.present()) return -1;
        if (copy_texels) {
          L.textures.push_back(texture_of(a, fault));
        } else {
          raster::Texture sized;
          sized.width = a.width;
          sized.height = a.height;
          L.textures.push_back(std::move(sized));
        }
        out.atlas_of_texture.push_back(&a);
        return static_cast<int>(L.textures.size()) - 1;
      };
      surface_tex[k][s] = add(b.terms[k].surface[s]);
      view_tex[k][s] = add(b.terms[k].view[s]);
    }

  if (is_bc1_fault(fault) && b.compression.mode != "bc1" && b.compression.mode != "vq+bc1")
    throw std::invalid_argument("fault " + std::string(to_string(fault)) + " needs a bundle with BC1 atlases (lfm process --compress bc1)");

  // Per slot: surface and view coordinates in texels, normalized per pass by its term's atlas
  // sizes (one size for every term at a fixed rank; adaptive terms are cut shorter, bundle.h).
  const Eigen::Vector3d C = cam.center();
  std::vector<std::vector<std::array<double, 2>>> texel0(b.slots), texel1(b.slots);
  for (int j = 0; j < b.slots; ++j) {
    texel0[j].assign(static_cast<std::size_t>(nt) * 3, {0.5, 0.5});
    texel1[j].assign(static_cast<std::size_t>(nt) * 3, {0.5, 0.5});
    for (int t = 0; t < nt; ++t) {
      const int owner = b.slot_owner(t, j);
      if (b.owner_rank(owner) == 0) continue;  // never drawn: no block, no tile
      const double S = b.triangle_size[t];
      double bx = b.surface_blocks[t][j][0], by = b.surface_blocks[t][j][1];
      if (fault == RenderFault::slot_rect_off_by_one && j == 0) bx += 1;
      const double corner[3][2] = {{0.5, 0.5}, {S - 0.5, 0.5}, {0.5, S - 0.5}};
      const auto& tri = b.mesh.triangles[t];
      const OwnerFrame& fr = b.frames[owner];
      const double tx = b.view_tiles[owner][0], ty = b.view_tiles[owner][1];
      const double N = b.owner_view_resolution(owner);
      for (int c = 0; c < 3; ++c) {
        texel0[j][t * 3 + c] = {bx + corner[c][0], by + corner[c][1]};
        const Eigen::Vector3d d = (C - b.mesh.vertices[tri[c]]).normalized();
        double x = d.dot(fr.x);
        const double y = d.dot(fr.y);
        if (fault == RenderFault::mirror_view_map) x = -x;
        texel1[j][t * 3 + c] = {tx + 1 + (x + 1) * N / 2, ty + 1 + (y + 1) * N / 2};
      }
    }
  }
  // Normalized coordinates of every triangle, made once per (slot, atlas size); a pass over a
  // subset of the triangles takes its triangles' entries, in its order.
  std::map<std::array<int, 3>, std::vector<TexCoord>> normalized;
  auto coords = [&](const std::vector<std::vector<std::array<double, 2>>>& texel, int slot, int surface,
                    std::array<int, 2> size, const std::vector<std::uint32_t>& tris) {
    auto [it, fresh] = normalized.try_emplace({slot * 2 + surface, size[0], size[1]});
    if (fresh) {
      const double W = size[0], H = size[1];
      it->second.resize(texel[slot].size());
      for (std::size_t i = 0; i < texel[slot].size(); ++i)
        it->second[i] = {static_cast<float>(texel[slot][i][0] / W), static_cast<float>(texel[slot][i][1] / H)};
    }
    if (tris.size() == static_cast<std::size_t>(nt)) return it->second;
    std::vector<TexCoord> picked;
    picked.reserve(tris.size() * 3);
    for (std::uint32_t t : tris)
      for (int c = 0; c < 3; ++c) picked.push_back(it->second[t * 3 + c]);
    return picked;
  };
  std::vector<std::uint32_t> all(nt);
  for (int t = 0; t < nt; ++t) all[t] = static_cast<std::uint32_t>(t);

  for (std::size_t pi = 0; pi < b.passes.size(); ++pi) {
    const BundlePass& bp = b.passes[pi];
    raster::Pass p;
    if (bp.kind == BundlePass::Kind::depth) {
      p.triangles = all;
      p.texture0 = 0;
      p.combine = raster::Combine::texture0;
      p.blend = raster::Blend::none;
      p.depth = raster::DepthMode::less_write;
      p.texcoord0.assign(static_cast<std::size_t>(nt) * 3, TexCoord{0.5f, 0.5f});
    } else {
      const BundleTerm& term = b.terms[bp.term];
      p.triangles = b.adaptive() ? pass_triangles(b, bp.term, bp.slot) : all;
      p.texture0 = surface_tex[bp.term][static_cast<int>(bp.surface_sign)];
      p.texture1 = view_tex[bp.term][static_cast<int>(bp.view_sign)];
      p.texcoord0 = coords(texel0, bp.slot, 1, b.surface_size(bp.term), p.triangles);
      p.texcoord1 = coords(texel1, bp.slot, 0, b.view_size(bp.term), p.triangles);
      p.combine = raster::Combine::modulate;
      p.rgb_scale = term.rgb_scale;
      p.blend = bp.blend;
      p.depth = raster::DepthMode::equal;
    }
    L.passes.push_back(std::move(p));
    out.bundle_pass.push_back(static_cast<int>(pi));
  }

  auto first_term_pass = [&](int term) {
    for (std::size_t i = 0; i < b.passes.size(); ++i)
      if (b.passes[i].kind == BundlePass::Kind::term && b.passes[i].term == term)
        return static_cast<int>(i);
    return -1;
  };
  switch (fault) {
    case RenderFault::drop_pass: {
      const int i = first_term_pass(0);
      if (i < 0) throw std::invalid_argument("fault drop-pass: the bundle has no term pass");
      L.passes.erase(L.passes.begin() + i);
      out.bundle_pass.erase(out.bundle_pass.begin() + i);
      break;
    }
    case RenderFault::swap_term_textures: {
      const int i = first_term_pass(0), j = first_term_pass(1);
      if (i < 0 || j < 0)
        throw std::invalid_argument("fault swap-term-textures needs a bundle with two terms");
      std::swap(L.passes[i].texture1, L.passes[j].texture1);
      break;
    }
    case RenderFault::add_for_subtract: {
      int changed = 0;
      for (raster::Pass& p : L.passes)
        if (p.blend == raster::Blend::reverse_subtract) {
          p.blend = raster::Blend::add;
          ++changed;
        }
      if (changed == 0)
        throw std::invalid_argument(
            "fault add-for-subtract needs a bundle with a subtractive pass (method svd or power)");
      break;
    }
    default: break;
  }
  return out;
}

// Draw list that writes each pixel's visible triangle + 1 as a 24-bit colour.
constexpr int kIdTextureWidth = 4096;

std::vector<std::int32_t> triangle_ids(const DrawList& frame, int threads,
                                       const raster::Profile& profile = raster::profile_exact()) {
  DrawList L;
  L.width = frame.width;
  L.height = frame.height;
  L.viewport = frame.viewport;
  L.clear_color = {0, 0, 0, 0};
  L.positions = frame.positions;
  L.triangles = frame.triangles;
  const int nt = static_cast<int>(frame.triangles.size());
  if (nt + 1 >= (1 << 24)) throw std::runtime_error("plan_coverage: more than 2^24 - 2 triangles");
  raster::Texture id;
  id.width = std::min(kIdTextureWidth, nt + 1);
  id.height = (nt + 1 + id.width - 1) / id.width;
  id.filter = raster::Filter::nearest;
  id.texels.assign(static_cast<std::size_t>(id.width) * id.height * 3, 0);
  raster::Pass p;
  p.texture0 = 0;
  p.combine = raster::Combine::texture0;
  p.blend = raster::Blend::none;
  p.depth = raster::DepthMode::less_write;
  for (int t = 0; t < nt; ++t) {
    const int k = t + 1, x = k % id.width, y = k / id.width;
    id.texels[(static_cast<std::size_t>(y) * id.width + x) * 3 + 0] = k & 255;
    id.texels[(static_cast<std::size_t>(y) * id.width + x) * 3 + 1] = (k >> 8) & 255;
    id.texels[(static_cast<std::size_t>(y) * id.width + x) * 3 + 2] = (k >> 16) & 255;
    p.triangles.push_back(static_cast<std::uint32_t>(t));
    const TexCoord c{static_cast<float>((x + 0.5) / id.width), static_cast<float>((y + 0.5) / id.height)};
    p.texcoord0.insert(p.texcoord0.end(), {c, c, c});
  }
  L.textures.push_back(std::move(id));
  L.passes.push_back(std::move(p));
  raster::ExecuteOptions eo;
  eo.threads = threads;
  const raster::Framebuffer fb = raster::execute(L, profile, eo);
  std::vector<std::int32_t> ids(static_cast<std::size_t>(L.width) * L.height, -1);
  for (int y = 0; y < L.height; ++y)
    for (int x = 0; x < L.width; ++x) {
      const std::uint8_t* px = fb.pixel(x, y);
      const int k = px[0] | (px[1] << 8) | (px[2] << 16);
      ids[static_cast<std::size_t>(L.height - 1 - y) * L.width + x] = k - 1;
    }
  return ids;
}

struct Window {
  double x = 0, y = 0, w = 0;
};
Window window_of(const raster::ClipPosition& p, int W, int H) {
  return {(static_cast<double>(p.x) / p.w + 1) * W / 2, (static_cast<double>(p.y) / p.w + 1) * H / 2,
          static_cast<double>(p.w)};
}

// Perspective-correct barycentrics of the pixel centre (px, py) (GL window coordinates) in
// triangle t of the list; false when the triangle is degenerate there.
bool pixel_barycentrics(const DrawList& L, int t, double px, double py, double l[3]) {
  const auto& tri = L.triangles[t];
  Window v[3];
  for (int k = 0; k < 3; ++k) v[k] = window_of(L.positions[tri[k]], L.width, L.height);
  auto edge = [&](const Window& a, const Window& b) {
    return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
  };
  l[0] = edge(v[1], v[2]);
  l[1] = edge(v[2], v[0]);
  l[2] = edge(v[0], v[1]);
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    l[k] /= v[k].w;
    sum += l[k];
  }
  if (sum == 0) return false;
  for (int k = 0; k < 3; ++k) l[k] /= sum;
  return true;
}

// The ideal renderers' pixel walk (render_float, render_light_field): an RGB float image of
// the list's size, background where no triangle is visible, otherwise shade(t, l, out) with
// the visible triangle and the pixel centre's perspective-correct barycentrics.
template <class Shade>
Image shade_visible_pixels(const DrawList& L, const std::array<std::uint8_t, 3>& background,
                           int threads, Shade shade) {
  const std::vector<std::int32_t> ids = triangle_ids(L, threads);
  const int W = L.width, H = L.height;
  Image img;
  img.width = W;
  img.height = H;
  img.channels = 3;
  img.pixels.assign(static_cast<std::size_t>(W) * H * 3, 0.0f);
  for_rows(H, threads, [&](int row) {
    const double py = H - 1 - row + 0.5;  // GL window y of this image row's centres
    for (int x = 0; x < W; ++x) {
      float* out = &img.pixels[(static_cast<std::size_t>(row) * W + x) * 3];
      const int t = ids[static_cast<std::size_t>(row) * W + x];
      if (t < 0) {
        for (int c = 0; c < 3; ++c) out[c] = background[c] / 255.0f;
        continue;
      }
      double l[3];
      if (pixel_barycentrics(L, t, x + 0.5, py, l)) shade(t, l, out);
    }
  });
  return img;
}

}  // namespace

bool is_bc1_fault(RenderFault f) { return bc1_fault_of(f) != Bc1Fault::none; }
Bc1Fault bc1_fault_of(RenderFault f) {
  return f == RenderFault::bc1_thirds_rounding ? Bc1Fault::thirds_rounding : f == RenderFault::bc1_no_three_colour
         ? Bc1Fault::no_three_colour : f == RenderFault::bc1_blocks_transposed ? Bc1Fault::blocks_transposed : Bc1Fault::none;
}
std::string_view to_string(RenderFault f) {
  for (const auto& [v, n] : kFaultNames)
    if (v == f) return n;
  return "none";
}

RenderFault parse_fault(std::string_view s) {
  std::string names;
  for (const auto& [v, n] : kFaultNames) {
    if (s == n) return v;
    names += (names.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("unknown fault '" + std::string(s) + "' (expected one of: " + names + ")");
}

const std::vector<RenderFault>& all_faults() {
  static const std::vector<RenderFault> v = {
      RenderFault::drop_pass,         RenderFault::swap_term_textures, RenderFault::add_for_subtract,
      RenderFault::half_pixel_offset, RenderFault::mirror_view_map,    RenderFault::slot_rect_off_by_one,
      RenderFault::bc1_thirds_rounding, RenderFault::bc1_no_three_colour, RenderFault::bc1_blocks_transposed};
  return v;
}

DepthRange depth_range(const Mesh& mesh, const CameraView& camera) {
  double zmin = INFINITY, zmax = -INFINITY;
  for (const auto& v : mesh.vertices) {
    const double z = camera.to_camera(v).z();
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  DepthRange r;
  if (!(zmax > 0)) return {1, 2};  // nothing in front of the camera: any valid range
  r.far = zmax * (1 + kDepthMargin);
  r.near = zmin > 0 ? zmin * (1 - kDepthMargin) : 0;
  r.near = std::max(r.near, kMinNearFraction * r.far);
  return r;
}

raster::ClipPosition clip_position(const CameraView& cam, const DepthRange& r,
                                   const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = cam.to_camera(world);
  const double X = p.x(), Y = p.y(), Z = p.z();
  const double W = cam.width, H = cam.height, n = r.near, f = r.far;
  raster::ClipPosition c;
  c.x = static_cast<float>((2 / W) * (cam.fx * X + cam.skew * Y + (cam.cx + 0.5) * Z) - Z);
  c.y = static_cast<float>(Z - (2 / H) * (cam.fy * Y + (cam.cy + 0.5) * Z));
  c.z = static_cast<float>(((f + n) * Z - 2 * f * n) / (f - n));
  c.w = static_cast<float>(Z);
  return c;
}

raster::DrawList build_draw_list(const Bundle& bundle, const CameraView& camera, RenderFault fault) {
  return build(bundle, camera, fault).list;
}

CameraView resize_camera(const CameraView& c, int width, int height) {
  CameraView r = c;
  const double sx = static_cast<double>(width) / c.width, sy = static_cast<double>(height) / c.height;
  r.fx = c.fx * sx;
  r.skew = c.skew * sx;
  r.cx = (c.cx + 0.5) * sx - 0.5;
  r.fy = c.fy * sy;
  r.cy = (c.cy + 0.5) * sy - 0.5;
  r.width = width;
  r.height = height;
  return r;
}

ImageU8 render_frame(const Bundle& bundle, const CameraView& camera, const raster::Profile& profile,
                     RenderFault fault, int threads, std::vector<ImageU8>* after_each_pass) {
  BuiltList built = build(bundle, camera, fault);
  raster::DecodedTextures decoded;  // BC1 decoded once for every pass-by-pass frame
  raster::ExecuteOptions eo{.threads = threads, .decoded = &decoded};
  if (after_each_pass) {
    after_each_pass->clear();
    DrawList partial = built.list;
    for (std::size_t n = 1; n <= built.list.passes.size(); ++n) {
      partial.passes.assign(built.list.passes.begin(), built.list.passes.begin() + n);
      after_each_pass->push_back(framebuffer_to_image(raster::execute(partial, profile, eo), true));
    }
  }
  return framebuffer_to_image(raster::execute(built.list, profile, eo), true);
}

namespace {

float bilinear(const Atlas& a, double s, double t, int c) {
  const double u = s * a.width - 0.5, v = t * a.height - 0.5;
  const double fu = std::floor(u), fv = std::floor(v);
  const double au = u - fu, av = v - fv;
  auto texel = [&](double x, double y) {
    const int xi = std::clamp(static_cast<int>(x), 0, a.width - 1);
    const int yi = std::clamp(static_cast<int>(y), 0, a.height - 1);
    return static_cast<double>(a.values[(static_cast<std::size_t>(yi) * a.width + xi) * 3 + c]);
  };
  // Clamp before converting: a coordinate far outside the atlas must not overflow int.
  const double x0 = std::clamp(fu, -1.0, static_cast<double>(a.width));
  const double y0 = std::clamp(fv, -1.0, static_cast<double>(a.height));
  const double v00 = texel(x0, y0), v10 = texel(x0 + 1, y0), v01 = texel(x0, y0 + 1),
               v11 = texel(x0 + 1, y0 + 1);
  return static_cast<float>((1 - av) * ((1 - au) * v00 + au * v10) + av * ((1 - au) * v01 + au * v11));
}

}  // namespace

Image render_float(const Bundle& bundle, const CameraView& camera, int threads) {
  for (const BundleTerm& t : bundle.terms)
    for (int s = 0; s < 2; ++s)
      for (const Atlas* a : {&t.surface[s], &t.view[s]})
        if (a->present() && a->values.empty())
          throw std::invalid_argument(
              "render --float needs the float atlases (read the bundle with them; written by "
              "lfm process unless --no-float-atlases)");
  const BuiltList built = build(bundle, camera, RenderFault::none, false);
  const DrawList& L = built.list;
  // Each triangle's entry in each pass, -1 where the pass does not draw it (an adaptive
  // bundle's passes draw subsets, bundle.h).
  std::vector<std::vector<std::int32_t>> entry(L.passes.size());
  for (std::size_t pi = 1; pi < L.passes.size(); ++pi) {
    entry[pi].assign(L.triangles.size(), -1);
    for (std::size_t e = 0; e < L.passes[pi].triangles.size(); ++e)
      entry[pi][L.passes[pi].triangles[e]] = static_cast<std::int32_t>(e);
  }
  return shade_visible_pixels(L, bundle.background, threads, [&](int t, const double* l, float* out) {
    double acc[3] = {0, 0, 0};
    for (std::size_t pi = 1; pi < L.passes.size(); ++pi) {
      const raster::Pass& p = L.passes[pi];
      const int e = entry[pi][t];
      if (e < 0) continue;
      const Atlas* sa = built.atlas_of_texture[p.texture0];
      const Atlas* va = built.atlas_of_texture[p.texture1];
      double s0 = 0, t0 = 0, s1 = 0, t1 = 0;
      for (int k = 0; k < 3; ++k) {
        s0 += l[k] * p.texcoord0[e * 3 + k].s;
        t0 += l[k] * p.texcoord0[e * 3 + k].t;
        s1 += l[k] * p.texcoord1[e * 3 + k].s;
        t1 += l[k] * p.texcoord1[e * 3 + k].t;
      }
      const double sign = p.blend == raster::Blend::reverse_subtract ? -1 : 1;
      for (int c = 0; c < 3; ++c)
        acc[c] += sign * p.rgb_scale * static_cast<double>(bilinear(*sa, s0, t0, c)) *
                  static_cast<double>(bilinear(*va, s1, t1, c));
    }
    for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(acc[c]);
  });
}

Image render_light_field(const Bundle& geometry, const ResampledLightField& lf,
                         const CameraView& camera, int threads) {
  const int nt = static_cast<int>(geometry.mesh.triangles.size());
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  // (Each owner's view resolution is checked against the bundle's below.)
  if (static_cast<int>(lf.textures.size()) != nt || geometry.slots != (by_vertex ? 3 : 1) ||
      static_cast<int>(lf.view_maps.size()) != static_cast<int>(geometry.frames.size()))
    throw std::invalid_argument("render_light_field: the bundle was not made from this light field");
  for (int t = 0; t < nt; ++t)
    if (lf.textures[t].size != geometry.triangle_size[t] ||
        (!lf.textures[t].views.empty() && lf.textures[t].samples.empty()))
      throw std::invalid_argument("render_light_field: triangle " + std::to_string(t) +
                                  " has no samples or another size class than the bundle's");
  const BuiltList built = build(geometry, camera, RenderFault::none, false);
  const DrawList& L = built.list;
  std::map<int, std::vector<int>> tile_sources;  // per N (one N unless `--view-res auto`)
  for (std::size_t o = 0; o < lf.view_maps.size(); ++o) {
    const ViewMap& m = lf.view_maps[o];
    if (m.resolution != geometry.owner_view_resolution(static_cast<int>(o)))
      throw std::invalid_argument("render_light_field: owner " + std::to_string(o) +
                                  "'s view resolution differs from the bundle's");
    if (!m.cells.empty() && m.cells.size() != used_view_cells(m.resolution).size())
      throw std::logic_error("render_light_field: view map of owner " + std::to_string(o) +
                             " does not use every cell of the disk");
    if (!tile_sources.count(m.resolution)) tile_sources[m.resolution] = view_tile_sources(m.resolution);
  }
  // Per triangle, slot and corner: the view-map point of the direction to the camera in the
  // slot owner's frame (render.h), interpolated per pixel below.
  const Eigen::Vector3d C = camera.center();
  const int slots = geometry.slots;
  std::vector<std::array<double, 2>> corner_point(static_cast<std::size_t>(nt) * slots * 3);
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < slots; ++j) {
      const auto& tri = geometry.mesh.triangles[t];
      const OwnerFrame& fr = geometry.frames[by_vertex ? tri[j] : t];
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3d d = (C - geometry.mesh.vertices[tri[c]]).normalized();
        corner_point[(static_cast<std::size_t>(t) * slots + j) * 3 + c] = {d.dot(fr.x), d.dot(fr.y)};
      }
    }
  const std::vector<std::vector<float>> fill = unseen_textures(lf);  // per triangle and slot
  return shade_visible_pixels(L, geometry.background, threads, [&](int t, const double* l, float* out) {
    const auto& tri = geometry.mesh.triangles[t];
    const TriangleTexture& tex = lf.textures[t];
    const int S = tex.size;
    // The block texel coordinates of the pixel (corner c at its texel centre: render.h).
    const double u = l[1] * (S - 1), v = l[2] * (S - 1);
    const int i0 = static_cast<int>(std::floor(u)), j0 = static_cast<int>(std::floor(v));
    const double au = u - i0, av = v - j0;
    double acc[3] = {0, 0, 0};
    for (int j = 0; j < geometry.slots; ++j) {
      const int owner = by_vertex ? tri[j] : t;
      const ViewMap& map = lf.view_maps[owner];
      if (map.cells.empty()) continue;  // no views: a zero tile
      const int N = map.resolution, tile = N + 2;
      const std::vector<int>& tile_src = tile_sources.at(N);
      // View-map coordinate, interpolated from the corners' directions (render.h).
      double vx = 0, vy = 0;
      for (int c = 0; c < 3; ++c) {
        const auto& p = corner_point[(static_cast<std::size_t>(t) * slots + j) * 3 + c];
        vx += l[c] * p[0];
        vy += l[c] * p[1];
      }
      const double tu = (vx + 1) * N / 2 + 0.5, tv = (vy + 1) * N / 2 + 0.5;  // tile texels
      const double fu = std::floor(tu), fv = std::floor(tv);
      const double bu = tu - fu, bv = tv - fv;
      struct Tap { const CellBlend* blend; double w; };
      std::array<Tap, 4> taps;
      for (int q = 0; q < 4; ++q) {
        const int uu = std::clamp(static_cast<int>(fu) + (q & 1), 0, tile - 1);
        const int vv = std::clamp(static_cast<int>(fv) + (q >> 1), 0, tile - 1);
        taps[q] = {&map.blends[tile_src[static_cast<std::size_t>(vv) * tile + uu]],
                   ((q & 1) ? bu : 1 - bu) * ((q >> 1) ? bv : 1 - bv)};
      }
      // The texture slots of the blended views (the map's views all see a seen triangle).
      for (int q = 0; q < 4; ++q) {
        const int ii = std::clamp(i0 + (q & 1), -1, S), jj = std::clamp(j0 + (q >> 1), -1, S);
        const double ws = ((q & 1) ? au : 1 - au) * ((q >> 1) ? av : 1 - av);
        if (ws == 0) continue;
        const BlockTexelSource src = block_texel_source(ii, jj, S);
        for (int r = 0; r < src.count; ++r) {
          const int k = src.texel[r];
          const std::array<int, 2> ij = texel_coords(k, S);
          const double hat = by_vertex ? texel_hat_weights(ij[0], ij[1], S)[j] : 1.0;
          const double w = ws * src.weight[r] * hat;
          if (w == 0) continue;
          for (const Tap& tp : taps) {
            if (tp.w == 0) continue;
            for (int b = 0; b < tp.blend->size(); ++b) {
              if (tp.blend->weight[b] == 0) continue;
              const std::vector<float>& fj = fill[3 * static_cast<std::size_t>(t) + j];
              const float* T = (fj.empty() ? tex.texture(tex.slot_of(map.views[tp.blend->slot[b]]))
                                          : fj.data() + std::size_t{1} * tp.blend->slot[b] * tex.texels() * 3) +
                               static_cast<std::size_t>(k) * kLightFieldChannels;
              const double f = w * tp.w * tp.blend->weight[b];
              for (int c = 0; c < 3; ++c) acc[c] += f * static_cast<double>(T[c]);
            }
          }
        }
      }
    }
    for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(acc[c]);
  });
}

std::vector<raster::Profile> coarser_rasterizations(int subpixel_bits) {
  std::vector<raster::Profile> out;
  const raster::Profile& exact = raster::profile_exact();
  if (subpixel_bits >= exact.subpixel_bits) return out;
  for (raster::FillRule rule : {raster::FillRule::top_left, raster::FillRule::bottom_left}) {
    raster::Profile p = exact;
    p.name = "exact:subpixel_bits=" + std::to_string(subpixel_bits) +
             (rule == raster::FillRule::top_left ? ",fill_rule=top_left" : ",fill_rule=bottom_left");
    p.subpixel_bits = std::max(subpixel_bits, kMinSubpixelBits);
    p.fill_rule = rule;
    out.push_back(std::move(p));
  }
  return out;
}

PlanCoverage plan_coverage(const Bundle& bundle, const CameraView& camera, int threads,
                           int subpixel_bits) {
  const BuiltList built = build(bundle, camera, RenderFault::none, false);
  const DrawList& L = built.list;
  PlanCoverage pc;
  pc.width = L.width;
  pc.height = L.height;
  pc.triangle = triangle_ids(L, threads);
  const std::size_t n = static_cast<std::size_t>(L.width) * L.height;
  std::uint16_t term_passes = 0;
  for (const BundlePass& p : bundle.passes)
    if (p.kind == BundlePass::Kind::term) ++term_passes;
  pc.passes.assign(n, 0);
  pc.ambiguous.assign(n, 0);
  std::vector<std::uint8_t> visible(L.triangles.size(), 0);
  for (std::size_t i = 0; i < n; ++i)
    if (pc.triangle[i] >= 0) {
      pc.passes[i] = term_passes;
      visible[pc.triangle[i]] = 1;
    }
  // An implementation that snaps more coarsely than we do may resolve coverage and depth
  // (its depth planes go through the snapped vertices) differently: where our rasterization at
  // its declared precision, under either fill rule, sees another triangle or none, the pixel is
  // ambiguous, may be drawn with all passes, and that triangle's edges count as visible.
  for (const raster::Profile& p : coarser_rasterizations(subpixel_bits)) {
    const std::vector<std::int32_t> other = triangle_ids(L, threads, p);
    for (std::size_t i = 0; i < n; ++i) {
      if (other[i] == pc.triangle[i]) continue;
      pc.ambiguous[i] = 1;
      if (other[i] < 0) continue;
      pc.passes[i] = term_passes;
      visible[other[i]] = 1;
    }
  }
  const int W = L.width, H = L.height;
  const double eps = coverage_ambiguity_px(subpixel_bits);
  auto mark = [&](int x, int gl_y) {
    if (x >= 0 && x < W && gl_y >= 0 && gl_y < H) pc.ambiguous[static_cast<std::size_t>(H - 1 - gl_y) * W + x] = 1;
  };
  for (std::size_t t = 0; t < L.triangles.size(); ++t) {
    if (!visible[t]) continue;
    Window v[3];
    bool behind = false;
    for (int k = 0; k < 3; ++k) {
      v[k] = window_of(L.positions[L.triangles[t][k]], W, H);
      behind |= !(v[k].w > 0);
    }
    if (behind) {  // clipped by the near plane: its edges are not the drawn edges
      for (std::size_t i = 0; i < n; ++i)
        if (pc.triangle[i] == static_cast<std::int32_t>(t)) pc.ambiguous[i] = 1;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const Window& a = v[k];
      const Window& b = v[(k + 1) % 3];
      const int x0 = static_cast<int>(std::floor(std::min(a.x, b.x) - eps - 0.5));
      const int x1 = static_cast<int>(std::ceil(std::max(a.x, b.x) + eps - 0.5));
      const int y0 = static_cast<int>(std::floor(std::min(a.y, b.y) - eps - 0.5));
      const int y1 = static_cast<int>(std::ceil(std::max(a.y, b.y) + eps - 0.5));
      const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
      for (int y = std::max(y0, 0); y <= std::min(y1, H - 1); ++y)
        for (int x = std::max(x0, 0); x <= std::min(x1, W - 1); ++x) {
          const double cx = x + 0.5, cy = y + 0.5;
          double u = len2 > 0 ? ((cx - a.x) * dx + (cy - a.y) * dy) / len2 : 0;
          u = std::clamp(u, 0.0, 1.0);
          const double ex = a.x + u * dx - cx, ey = a.y + u * dy - cy;
          if (ex * ex + ey * ey <= eps * eps) mark(x, y);
        }
    }
  }
  return pc;
}

void write_pass_images(const std::filesystem::path& dir, const std::vector<ImageU8>& passes) {
  std::filesystem::create_directories(dir);
  for (std::size_t i = 0; i < passes.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "pass_%03zu.png", i);
    write_image((dir / name).string(), passes[i]);
  }
}

}  // namespace lfm
