#include "raster/setup.h"

#include "raster/interpolate.h"

#include <algorithm>
#include <cmath>

namespace lfm::raster {

namespace {

// A polygon vertex during clipping: its clip position (in the precision of the clip model),
// its weights relative to the draw-list triangle's corners, and its vertex number (0..2 the
// corners, 3.. recipes).
struct PolyVertex {
  double p[4];
  float pf[4];
  double bary[3];
  std::uint16_t id;
};

// --- ClipModel::guard_band_double -----------------------------------------------------------

// Signed distance to each plane, >= 0 inside: GL's -w <= z <= w (spec 13.7) and the guard band
// |x|, |y| <= g w that stands in for x/y clipping.
double guard_band_distance(int plane, const double* p, double g) {
  switch (plane) {
    case 0: return p[2] + p[3];
    case 1: return p[3] - p[2];
    case 2: return p[0] + g * p[3];
    case 3: return g * p[3] - p[0];
    case 4: return p[1] + g * p[3];
    default: return g * p[3] - p[1];
  }
}

// Sutherland-Hodgman against one plane. The parameter runs from the inside vertex toward the
// outside one, so an edge clips identically whichever triangle it belongs to.
void clip_guard_band(std::vector<PolyVertex>& poly, std::vector<PolyVertex>& scratch, int plane,
                     double g, std::vector<ClipRecipe>& recipes, std::uint32_t recipe_base) {
  scratch.clear();
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const PolyVertex& a = poly[i];
    const PolyVertex& b = poly[(i + 1) % n];
    const double da = guard_band_distance(plane, a.p, g);
    const double db = guard_band_distance(plane, b.p, g);
    if (da >= 0) scratch.push_back(a);
    if ((da >= 0) != (db >= 0)) {
      const PolyVertex& in = da >= 0 ? a : b;
      const PolyVertex& out = da >= 0 ? b : a;
      const double din = da >= 0 ? da : db;
      const double dout = da >= 0 ? db : da;
      const double t = din / (din - dout);
      PolyVertex v;
      for (int k = 0; k < 4; ++k) v.p[k] = in.p[k] + t * (out.p[k] - in.p[k]);
      for (int k = 0; k < 4; ++k) v.pf[k] = static_cast<float>(v.p[k]);
      for (int k = 0; k < 3; ++k) v.bary[k] = in.bary[k] + t * (out.bary[k] - in.bary[k]);
      v.id = static_cast<std::uint16_t>(3 + recipes.size() - recipe_base);
      recipes.push_back({in.id, out.id, static_cast<float>(t), t});
      scratch.push_back(v);
    }
  }
  poly.swap(scratch);
}

// --- ClipModel::mesa_float (draw_pipe_clip.c) ------------------------------------------------

// The frustum planes in Mesa's clip-mask bit order, as (px, py, pz, pw) dotted with the clip
// position: bit 0 x <= w, 1 x >= -w, 2 y <= w, 3 y >= -w, 4 z >= -w, 5 z <= w.
constexpr float kMesaPlanes[6][4] = {{-1, 0, 0, 1}, {1, 0, 0, 1}, {0, -1, 0, 1},
                                     {0, 1, 0, 1},  {0, 0, 1, 1}, {0, 0, -1, 1}};

float mesa_dot4(const float* p, const float* plane) {
  return p[0] * plane[0] + p[1] * plane[1] + p[2] * plane[2] + p[3] * plane[3];
}

// draw_cliptest: a vertex is outside plane i when the comparison fails (NaN counts as outside).
unsigned mesa_clipmask(const float* p) {
  unsigned mask = 0;
  if (!(p[0] <= p[3])) mask |= 1u << 0;
  if (!(p[0] + p[3] >= 0)) mask |= 1u << 1;
  if (!(p[1] <= p[3])) mask |= 1u << 2;
  if (!(p[1] + p[3] >= 0)) mask |= 1u << 3;
  if (!(p[2] + p[3] >= 0)) mask |= 1u << 4;
  if (!(p[2] <= p[3])) mask |= 1u << 5;
  return mask;
}

bool mesa_different_signs(float x, float y) { return x * y <= 0.0f && x - y != 0.0f; }

// One plane of do_clip_tri. Returns false if a plane distance is not finite (Mesa discards).
bool clip_mesa(std::vector<PolyVertex>& poly, std::vector<PolyVertex>& scratch, int plane,
               std::vector<ClipRecipe>& recipes, std::uint32_t recipe_base) {
  scratch.clear();
  const std::size_t n = poly.size();
  const PolyVertex* prev = &poly[0];
  float dp_prev = mesa_dot4(prev->pf, kMesaPlanes[plane]);
  if (!std::isfinite(dp_prev)) return false;
  for (std::size_t i = 1; i <= n; ++i) {
    const PolyVertex* vert = &poly[i % n];
    const float dp = mesa_dot4(vert->pf, kMesaPlanes[plane]);
    if (!std::isfinite(dp)) return false;
    if (dp_prev >= 0.0f) scratch.push_back(*prev);
    if (mesa_different_signs(dp, dp_prev)) {
      const float denom = dp - dp_prev;
      const PolyVertex* out;
      const PolyVertex* in;
      float t;
      // The base ("out") vertex is the one nearer the plane, so t <= 1/2.
      if (dp < 0.0f) {
        if (-dp < dp_prev) { t = dp / denom; out = vert; in = prev; }
        else { t = -dp_prev / denom; out = prev; in = vert; }
      } else {
        if (-dp_prev < dp) { t = -dp_prev / denom; out = prev; in = vert; }
        else { t = dp / denom; out = vert; in = prev; }
      }
      PolyVertex v;
      for (int k = 0; k < 4; ++k) {
        v.pf[k] = out->pf[k] + t * (in->pf[k] - out->pf[k]);
        v.p[k] = v.pf[k];
      }
      for (int k = 0; k < 3; ++k) v.bary[k] = out->bary[k] + t * (in->bary[k] - out->bary[k]);
      v.id = static_cast<std::uint16_t>(3 + recipes.size() - recipe_base);
      recipes.push_back({out->id, in->id, t, static_cast<double>(t)});
      scratch.push_back(v);
    }
    prev = vert;
    dp_prev = dp;
  }
  poly.swap(scratch);
  return true;
}

// --- Window coordinates, snapping, coverage setup ------------------------------------------

struct WindowVertex {
  float x, y, z, oow;
  double bary[3];
  std::uint16_t id;
};

WindowVertex to_window(const Profile& profile, const Viewport& vp, const PolyVertex& v,
                       bool created_by_clipping) {
  // Spec 13.8.1 in float, in the order Mesa computes it (_mesa_get_viewport_xform, draw's
  // viewport stage): oow = 1 / w; window = (ndc) * (size / 2) + (origin + size / 2).
  const float sx = static_cast<float>(vp.width) * 0.5f;
  const float sy = static_cast<float>(vp.height) * 0.5f;
  const float tx = sx + static_cast<float>(vp.x);
  const float ty = sy + static_cast<float>(vp.y);
  WindowVertex w;
  w.oow = 1.0f / v.pf[3];
  const float nx = v.pf[0] * w.oow, ny = v.pf[1] * w.oow, nz = v.pf[2] * w.oow;
  if (profile.viewport == ViewportArithmetic::fused_mul_add && !created_by_clipping) {
    w.x = std::fma(nx, sx, tx);
    w.y = std::fma(ny, sy, ty);
    w.z = std::fma(nz, 0.5f, 0.5f);
  } else {
    w.x = nx * sx + tx;
    w.y = ny * sy + ty;
    w.z = nz * 0.5f + 0.5f;
  }
  for (int k = 0; k < 3; ++k) w.bary[k] = v.bary[k];
  w.id = v.id;
  return w;
}

std::int64_t snap(const Profile& profile, float coord) {
  const float scaled = std::ldexp(coord, profile.subpixel_bits);  // exact: a power of two
  return profile.snap == SnapRounding::nearest_even ? std::llrint(scaled) : std::llround(scaled);
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

bool edge_inclusive(FillRule rule, std::int64_t dx, std::int64_t dy) {
  // Counter-clockwise in y-up window space: left edges run downward (dy < 0); the top edge
  // runs toward -x, the bottom edge toward +x.
  if (dy < 0) return true;
  if (dy > 0) return false;
  return rule == FillRule::top_left ? dx < 0 : dx > 0;
}

bool setup_edge_functions(const Profile& profile, Primitive& out) {
  for (int i = 0; i < 3; ++i) {
    out.X[i] = snap(profile, out.xw[i]);
    out.Y[i] = snap(profile, out.yw[i]);
  }
  std::int64_t area2 = (out.X[1] - out.X[0]) * (out.Y[2] - out.Y[0]) -
                       (out.X[2] - out.X[0]) * (out.Y[1] - out.Y[0]);
  if (area2 == 0) return false;
  if (profile.vertex_order == VertexOrder::llvmpipe && area2 > 0) {
    // llvmpipe's triangle_both swaps the first two vertices of a triangle that is clockwise
    // in its y-down raster (counter-clockwise here); coefficient setup sees the swapped order.
    std::swap(out.vertex[0], out.vertex[1]);
    std::swap(out.xw[0], out.xw[1]);
    std::swap(out.yw[0], out.yw[1]);
    std::swap(out.zw[0], out.zw[1]);
    std::swap(out.oow[0], out.oow[1]);
    std::swap(out.X[0], out.X[1]);
    std::swap(out.Y[0], out.Y[1]);
    std::swap(out.corner_weight[0], out.corner_weight[1]);
    area2 = -area2;
  }
  // Edge functions positive inside whatever the vertex order: for a clockwise order, negate.
  const std::int64_t sign = area2 > 0 ? 1 : -1;
  out.area2 = area2 * sign;
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3, b = (i + 2) % 3;
    const std::int64_t dx = out.X[b] - out.X[a];
    const std::int64_t dy = out.Y[b] - out.Y[a];
    EdgeFunction& e = out.edge[i];
    e.a = -dy * sign;
    e.b = dx * sign;
    e.c = (dy * out.X[a] - dx * out.Y[a]) * sign;
    // The rule speaks of the counter-clockwise traversal of the edge.
    e.bias = edge_inclusive(profile.fill_rule, dx * sign, dy * sign) ? 0 : 1;
  }
  const std::int64_t one = std::int64_t{1} << profile.subpixel_bits;
  const std::int64_t h = sample_point(profile, 0);
  const std::int64_t minX = std::min({out.X[0], out.X[1], out.X[2]});
  const std::int64_t maxX = std::max({out.X[0], out.X[1], out.X[2]});
  const std::int64_t minY = std::min({out.Y[0], out.Y[1], out.Y[2]});
  const std::int64_t maxY = std::max({out.Y[0], out.Y[1], out.Y[2]});
  out.x0 = static_cast<int>(std::clamp<std::int64_t>(-floor_div(h - minX, one), -(1 << 30), 1 << 30));
  out.x1 = static_cast<int>(std::clamp<std::int64_t>(floor_div(maxX - h, one), -(1 << 30), 1 << 30));
  out.y0 = static_cast<int>(std::clamp<std::int64_t>(-floor_div(h - minY, one), -(1 << 30), 1 << 30));
  out.y1 = static_cast<int>(std::clamp<std::int64_t>(floor_div(maxY - h, one), -(1 << 30), 1 << 30));
  return true;
}

// softpipe's sp_setup.c: setup_sort_vertices and setup_tri_edges, literally.
bool setup_scanline(Primitive& out) {
  const float y0 = out.yw[0], y1 = out.yw[1], y2 = out.yw[2];
  std::uint8_t mn, md, mx;
  if (y0 <= y1) {
    if (y1 <= y2) { mn = 0; md = 1; mx = 2; }
    else if (y2 <= y0) { mn = 2; md = 0; mx = 1; }
    else { mn = 0; md = 2; mx = 1; }
  } else {
    if (y0 <= y2) { mn = 1; md = 0; mx = 2; }
    else if (y2 <= y1) { mn = 2; md = 1; mx = 0; }
    else { mn = 1; md = 2; mx = 0; }
  }
  out.sorted = {mn, md, mx};
  out.ebot.dx = out.xw[md] - out.xw[mn];
  out.ebot.dy = out.yw[md] - out.yw[mn];
  out.emaj.dx = out.xw[mx] - out.xw[mn];
  out.emaj.dy = out.yw[mx] - out.yw[mn];
  out.etop.dx = out.xw[mx] - out.xw[md];
  out.etop.dy = out.yw[mx] - out.yw[md];
  const float area = out.emaj.dx * out.ebot.dy - out.ebot.dx * out.emaj.dy;
  const float oneoverarea = 1.0f / area;
  if (!std::isfinite(oneoverarea)) return false;
  const float vmin_x = out.xw[mn] + 0.5f, vmid_x = out.xw[md] + 0.5f;
  const float vmin_y = out.yw[mn] - 0.5f, vmid_y = out.yw[md] - 0.5f, vmax_y = out.yw[mx] - 0.5f;
  auto finish = [](ScanEdge& e, float start_x, float start_y, float end_y) {
    e.sy = std::ceil(start_y);
    e.lines = static_cast<int>(std::ceil(end_y - e.sy));
    e.dxdy = e.dy != 0.0f ? e.dx / e.dy : 0.0f;
    e.sx = start_x + (e.sy - start_y) * e.dxdy;
  };
  finish(out.emaj, vmin_x, vmin_y, vmax_y);
  finish(out.etop, vmid_x, vmid_y, vmax_y);
  finish(out.ebot, vmin_x, vmin_y, vmid_y);
  out.emaj_left = oneoverarea < 0.0f;
  // Constants of the coefficient setup (sp_setup.c tri_linear_coeff / tri_persp_coeff).
  out.k[0] = out.ebot.dx;
  out.k[1] = out.ebot.dy;
  out.k[2] = out.emaj.dx;
  out.k[3] = out.emaj.dy;
  out.k[4] = oneoverarea;
  out.k[5] = out.xw[mn] - 0.5f;
  out.k[6] = out.yw[mn] - 0.5f;
  // Rows and a conservative column range; spans decide the rest.
  out.y0 = static_cast<int>(out.emaj.sy);
  out.y1 = out.y0 + out.emaj.lines - 1;
  const float minx = std::min({out.xw[0], out.xw[1], out.xw[2]});
  const float maxx = std::max({out.xw[0], out.xw[1], out.xw[2]});
  out.x0 = static_cast<int>(std::clamp(std::floor(minx) - 1.0f, -1e9f, 1e9f));
  out.x1 = static_cast<int>(std::clamp(std::ceil(maxx) + 1.0f, -1e9f, 1e9f));
  return true;
}

// llvmpipe's lp_state_setup.c constants for coefficient setup (vertices in setup order).
void setup_llvmpipe_constants(Primitive& out) {
  const float x0c = out.xw[0] - 0.5f, y0c = out.yw[0] - 0.5f;
  const float dx01 = out.xw[0] - out.xw[1], dy01 = out.yw[0] - out.yw[1];
  const float dx20 = out.xw[2] - out.xw[0], dy20 = out.yw[2] - out.yw[0];
  const float e = dx01 * dy20, f = dy01 * dx20;
  const float ooa = 1.0f / (e - f);
  out.k[0] = x0c;
  out.k[1] = y0c;
  out.k[2] = dx20 * ooa;
  out.k[3] = dy20 * ooa;
  out.k[4] = dx01 * ooa;
  out.k[5] = dy01 * ooa;
}

bool make_primitive(const DrawList& list, const Profile& profile, std::uint32_t tri,
                    std::uint32_t recipe_base, const WindowVertex* const v[3], Primitive& out,
                    SetupResult& stats) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i]->x) || !std::isfinite(v[i]->y) || !std::isfinite(v[i]->z) ||
        !std::isfinite(v[i]->oow) || !(v[i]->oow > 0.0f)) {
      ++stats.dropped_nonfinite;
      return false;
    }
    out.xw[i] = v[i]->x;
    out.yw[i] = v[i]->y;
    out.zw[i] = v[i]->z;
    out.oow[i] = v[i]->oow;
    out.vertex[i] = v[i]->id;
    for (int k = 0; k < 3; ++k) out.corner_weight[i][k] = v[i]->bary[k];
  }
  out.triangle = tri;
  out.recipe_base = recipe_base;
  const bool covered = profile.coverage == Coverage::edge_functions ? setup_edge_functions(profile, out)
                                                                    : setup_scanline(out);
  if (!covered) {
    ++stats.dropped_zero_area;
    return false;
  }
  // Scissor: the framebuffer always; the viewport too where x/y clipping was left to it.
  const Viewport& vp = list.viewport;
  out.x0 = std::max(out.x0, 0);
  out.y0 = std::max(out.y0, 0);
  out.x1 = std::min(out.x1, list.width - 1);
  out.y1 = std::min(out.y1, list.height - 1);
  if (profile.clip == ClipModel::guard_band_double) {
    out.x0 = std::max(out.x0, vp.x);
    out.y0 = std::max(out.y0, vp.y);
    out.x1 = std::min(out.x1, vp.x + vp.width - 1);
    out.y1 = std::min(out.y1, vp.y + vp.height - 1);
  }
  if (out.x0 > out.x1 || out.y0 > out.y1) {
    ++stats.dropped_clipped;
    return false;
  }
  if (profile.interpolation == Interpolation::plane_llvmpipe) setup_llvmpipe_constants(out);
  if (profile.interpolation != Interpolation::exact_double) {
    out.z_plane = attribute_plane(profile, out, out.zw.data());
    out.w_plane = attribute_plane(profile, out, out.oow.data());
  }
  return true;
}

}  // namespace

SetupResult setup_triangles(const DrawList& list, const Profile& profile) {
  SetupResult result;
  result.first.reserve(list.triangles.size() + 1);
  result.primitives.reserve(list.triangles.size());
  std::vector<PolyVertex> poly, scratch;
  std::vector<WindowVertex> window;
  const double g = profile.guard_band;
  for (std::uint32_t t = 0; t < list.triangles.size(); ++t) {
    result.first.push_back(static_cast<std::uint32_t>(result.primitives.size()));
    const std::uint32_t recipe_base = static_cast<std::uint32_t>(result.recipes.size());
    poly.clear();
    bool finite = true;
    for (int c = 0; c < 3; ++c) {
      const ClipPosition& p = list.positions[list.triangles[t][c]];
      PolyVertex v{{p.x, p.y, p.z, p.w}, {p.x, p.y, p.z, p.w}, {0, 0, 0}, static_cast<std::uint16_t>(c)};
      v.bary[c] = 1.0;
      finite = finite && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
               std::isfinite(p.w);
      poly.push_back(v);
    }
    if (!finite) {
      ++result.dropped_nonfinite;
      continue;
    }
    bool clipped = false;
    if (profile.clip == ClipModel::guard_band_double) {
      bool inside = true;
      for (int plane = 0; plane < 6 && inside; ++plane)
        for (const PolyVertex& v : poly) inside = inside && guard_band_distance(plane, v.p, g) >= 0;
      if (!inside) {
        clipped = true;
        for (int plane = 0; plane < 6 && poly.size() >= 3; ++plane)
          clip_guard_band(poly, scratch, plane, g, result.recipes, recipe_base);
      }
    } else {
      const unsigned m0 = mesa_clipmask(poly[0].pf), m1 = mesa_clipmask(poly[1].pf),
                     m2 = mesa_clipmask(poly[2].pf);
      if (m0 & m1 & m2) {
        ++result.dropped_clipped;
        continue;
      }
      unsigned mask = m0 | m1 | m2;
      if (mask) {
        clipped = true;
        bool ok = true;
        while (mask && poly.size() >= 3 && ok) {
          const int plane = __builtin_ctz(mask);
          mask &= ~(1u << plane);
          ok = clip_mesa(poly, scratch, plane, result.recipes, recipe_base);
        }
        if (!ok) {
          ++result.dropped_nonfinite;
          continue;
        }
      }
    }
    if (poly.size() < 3) {
      ++result.dropped_clipped;
      continue;
    }
    window.clear();
    for (const PolyVertex& v : poly) window.push_back(to_window(profile, list.viewport, v, v.id >= 3));
    if (!clipped) {
      const WindowVertex* corner[3] = {&window[0], &window[1], &window[2]};
      Primitive prim;
      if (make_primitive(list, profile, t, recipe_base, corner, prim, result))
        result.primitives.push_back(prim);
      continue;
    }
    // The clipped polygon as a fan (draw_pipe_clip.c emit_poly, last-vertex convention).
    for (std::size_t i = 2; i < window.size(); ++i) {
      const WindowVertex* corner[3] = {&window[i - 1], &window[i], &window[0]};
      Primitive prim;
      if (make_primitive(list, profile, t, recipe_base, corner, prim, result))
        result.primitives.push_back(prim);
    }
  }
  result.first.push_back(static_cast<std::uint32_t>(result.primitives.size()));
  return result;
}

}  // namespace lfm::raster
