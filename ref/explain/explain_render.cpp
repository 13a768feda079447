// `lfm explain`, steps 7 and 9: the page camera's frames through raster/, pass by pass, the
// seed's formula beside ours, and the two partitions side by side with their seams measured.
#include "ref/base/framebuffer_image.h"
#include "ref/render/render.h"
#include "ref/scene/surface_ids.h"
#include "ref/explain/explain_steps.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfm {

namespace {

using raster::DrawList;
using raster::Pass;

// The plan's draw list from the page camera. For a region bundle, term passes shade only the
// neighbourhood D (their matrices are complete), and the rest of the whole mesh joins the depth
// pre-pass, so the frame shows D occluded exactly as in the photograph.
DrawList page_list(const ExplainData& d, const Bundle& b, bool region_bundle, const CameraView& cam) {
  DrawList L = build_draw_list(b, cam);
  L.clear_color = {d.bundle.background[0], d.bundle.background[1], d.bundle.background[2], 0};
  if (L.passes.size() != b.passes.size() || L.passes.empty() || L.passes[0].depth != raster::DepthMode::less_write)
    throw std::logic_error("explain: the draw list does not follow the bundle's pass plan");
  if (!region_bundle) return L;
  std::vector<char> shaded(d.region.size(), 0);
  for (int t : d.neighbourhood) shaded[d.sub_of(t)] = 1;
  for (std::size_t p = 1; p < L.passes.size(); ++p) {
    Pass& P = L.passes[p];
    Pass kept = P;
    kept.triangles.clear();
    kept.texcoord0.clear();
    kept.texcoord1.clear();
    for (std::size_t e = 0; e < P.triangles.size(); ++e) {
      if (!shaded[P.triangles[e]]) continue;  // draw-list triangle t is the bundle's triangle t
      kept.triangles.push_back(P.triangles[e]);
      for (int c = 0; c < 3; ++c) {
        kept.texcoord0.push_back(P.texcoord0[3 * e + c]);
        if (!P.texcoord1.empty()) kept.texcoord1.push_back(P.texcoord1[3 * e + c]);
      }
    }
    P = std::move(kept);
  }
  Pass& depth = L.passes[0];
  const raster::TexCoord tc = depth.texcoord0.empty() ? raster::TexCoord{} : depth.texcoord0[0];
  const int nt = static_cast<int>(d.in.mesh.triangles.size());
  for (int t = 0; t < nt; ++t) {
    if (d.sub_of(t) >= 0) continue;
    const auto& tri = d.in.mesh.triangles[t];
    L.triangles.push_back({static_cast<std::uint32_t>(tri[0]), static_cast<std::uint32_t>(tri[1]),
                           static_cast<std::uint32_t>(tri[2])});
    depth.triangles.push_back(static_cast<std::uint32_t>(L.triangles.size() - 1));
    for (int c = 0; c < 3; ++c) depth.texcoord0.push_back(tc);
  }
  return L;
}

// The seed's formula g1 + g1 h1 + ... + gK hK: the plan, then term 1's surface atlas alone
// (texture 0, no view map) added for its positive part and subtracted for its negative part,
// slot by slot, as a viewer that draws g1 by itself would.
DrawList seed_list(const Bundle& b, const DrawList& plan) {
  DrawList L = plan;
  for (std::size_t p = 1; p < b.passes.size(); ++p) {
    const BundlePass& bp = b.passes[p];
    if (bp.kind != BundlePass::Kind::term || bp.term != 0 || bp.view_sign != Sign::pos) continue;
    Pass g = plan.passes[p];
    g.combine = raster::Combine::texture0;
    g.texture1 = -1;
    g.texcoord1.clear();
    g.rgb_scale = 1;
    g.blend = bp.surface_sign == Sign::pos ? raster::Blend::add : raster::Blend::reverse_subtract;
    L.passes.push_back(std::move(g));
  }
  return L;
}

DrawList page_list(const ExplainData& d, const Bundle& b, bool region_bundle) {
  return page_list(d, b, region_bundle, d.in.calibration.views[d.camera]);
}

struct Run {
  ImageU8 image;
  std::vector<std::uint8_t> writes;  // row 0 = top
};
Run execute(const DrawList& L, int threads) {
  raster::ExecuteOptions eo;
  eo.threads = threads;
  const raster::Framebuffer fb = raster::execute(L, raster::parse_profile("exact"), eo);
  Run r{framebuffer_to_image(fb, true), std::vector<std::uint8_t>(fb.writes.size())};
  for (int y = 0; y < fb.height; ++y)
    std::copy_n(fb.writes.begin() + static_cast<std::size_t>(fb.height - 1 - y) * fb.width, fb.width,
                r.writes.begin() + static_cast<std::size_t>(y) * fb.width);
  return r;
}

double psnr_over(const ImageU8& a, const ImageU8& b, const std::vector<std::uint8_t>& mask) {
  double sse = 0, n = 0;
  for (std::size_t p = 0; p < mask.size(); ++p)
    if (mask[p])
      for (int c = 0; c < 3; ++c) {
        const double e = double(a.pixels[3 * p + c]) - double(b.pixels[3 * p + c]);
        sse += e * e;
        n += 1;
      }
  if (n == 0) return 0;
  return sse == 0 ? 999 : 10 * std::log10(255.0 * 255.0 / (sse / n));
}

// eval.h's seam rule on D's pixels: for 4-adjacent pairs of D pixels, the jump in our image
// minus the jump in the photograph, RMSE over pairs across a triangle edge and inside one.
void seams(PartitionRender& pr, const ImageU8& truth, const std::vector<std::uint8_t>& mask,
           const std::vector<std::int32_t>& ids) {
  const int W = truth.width, H = truth.height;
  double sse[2] = {0, 0}, n[2] = {0, 0};
  auto pair = [&](std::size_t p, std::size_t q) {
    if (!mask[p] || !mask[q]) return;
    const int k = ids[p] != ids[q] ? 0 : 1;
    for (int c = 0; c < 3; ++c) {
      const double e = (double(pr.image.pixels[3 * p + c]) - double(pr.image.pixels[3 * q + c])) -
                       (double(truth.pixels[3 * p + c]) - double(truth.pixels[3 * q + c]));
      sse[k] += e * e;
      n[k] += 1;
    }
    (k == 0 ? pr.seam_pairs : pr.interior_pairs) += 1;
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * W + x;
      if (x + 1 < W) pair(p, p + 1);
      if (y + 1 < H) pair(p, p + W);
    }
  pr.seam_rmse = n[0] > 0 ? std::sqrt(sse[0] / n[0]) : 0;
  pr.interior_rmse = n[1] > 0 ? std::sqrt(sse[1] / n[1]) : 0;
}

}  // namespace

std::string pass_label(const Bundle& b, int p) {
  const BundlePass& bp = b.passes[p];
  if (bp.kind == BundlePass::Kind::depth) return "depth pre-pass (every triangle, depth LESS, writes depth)";
  return "term " + std::to_string(bp.term + 1) + ", slot " + std::to_string(bp.slot) + ": surface " +
         std::string(to_string(bp.surface_sign)) + " \xc3\x97 view " + std::string(to_string(bp.view_sign)) +
         (bp.blend == raster::Blend::add ? ", add" : ", subtract");
}

void explain_render(ExplainData& d, const ExplainBundles& bundles, int threads) {
  const CameraView& cam = d.in.calibration.views[d.camera];
  const int W = cam.width, H = cam.height;
  d.truth = photograph_u8(d, d.camera);

  // Which triangle each pixel centre sees (the scanner's z-buffer): D's pixels, edges.
  static constexpr std::array<std::array<double, 2>, 1> centre = {{{0.0, 0.0}}};
  const SurfaceIdBuffer sid = render_surface_ids(d.in.mesh, cam, centre);
  std::vector<char> in_d(d.in.mesh.triangles.size(), 0);
  for (int t : d.neighbourhood) in_d[t] = 1;

  // Step 9: the plan, prefix by prefix.
  const bool region = !d.bundle_is_input;
  const DrawList plan = page_list(d, d.bundle, region);
  d.passes.clear();
  DrawList prefix = plan;
  std::vector<std::uint8_t> writes_depth;
  Run last;
  for (std::size_t n = 1; n <= plan.passes.size(); ++n) {
    prefix.passes.assign(plan.passes.begin(), plan.passes.begin() + n);
    last = execute(prefix, threads);
    if (n == 1) writes_depth = last.writes;
    d.passes.push_back({pass_label(d.bundle, static_cast<int>(n - 1)), last.image});
  }
  d.mask.assign(static_cast<std::size_t>(W) * H, 0);
  for (std::size_t p = 0; p < d.mask.size(); ++p) {
    const std::int32_t t = sid.triangle[p];
    d.mask[p] = last.writes[p] > writes_depth[p] && t >= 0 && in_d[t];
  }
  const ImageU8& final_image = d.passes.back().image;
  d.psnr_final = psnr_over(final_image, d.truth, d.mask);
  d.seed_form = execute(seed_list(d.bundle, plan), threads).image;
  d.psnr_seed = psnr_over(d.seed_form, d.truth, d.mask);
  long long diff_sum = 0, counted = 0;
  d.max_seed_diff = 0;
  for (std::size_t p = 0; p < d.mask.size(); ++p)
    if (d.mask[p])
      for (int c = 0; c < 3; ++c) {
        const int e = std::abs(int(d.seed_form.pixels[3 * p + c]) - int(final_image.pixels[3 * p + c]));
        d.max_seed_diff = std::max(d.max_seed_diff, e);
        diff_sum += e;
        ++counted;
      }
  d.mean_seed_diff = counted ? double(diff_sum) / counted : 0;

  // Step 7: both partitions, the page's rank and K = 1.
  d.partitions.clear();
  std::vector<const Bundle*> partition_bundles;  // per d.partitions entry
  auto add = [&](const Bundle* b, const char* partition, int rank) {
    if (!b) return;
    partition_bundles.push_back(b);
    PartitionRender pr;
    pr.partition = partition;
    pr.rank = rank;
    pr.image = execute(page_list(d, *b, true), threads).image;
    pr.psnr_db = psnr_over(pr.image, d.truth, d.mask);
    seams(pr, d.truth, d.mask, sid.triangle);
    d.partitions.push_back(std::move(pr));
  };
  add(bundles.vertex_1, "vertex-centred", 1);
  add(bundles.triangle_1, "triangle-centred", 1);
  add(bundles.vertex_k, "vertex-centred", d.rank);
  add(bundles.triangle_k, "triangle-centred", d.rank);

  // The crop every picture of the page camera shows: D's corners, with a margin, square.
  double x0 = W, y0 = H, x1 = 0, y1 = 0;
  for (int t : d.neighbourhood)
    for (int v : d.in.mesh.triangles[t]) {
      const auto p = cam.project(d.in.mesh.vertices[v]);
      if (!p) continue;
      x0 = std::min(x0, p->x()), y0 = std::min(y0, p->y());
      x1 = std::max(x1, p->x()), y1 = std::max(y1, p->y());
    }
  const double side = std::max({x1 - x0, y1 - y0, 8.0}) * 1.3;
  const int s = std::min({W, H, static_cast<int>(std::ceil(side))});
  const int cx = static_cast<int>(std::lround((x0 + x1) / 2)), cy = static_cast<int>(std::lround((y0 + y1) / 2));
  d.crop = {std::clamp(cx - s / 2, 0, W - s), std::clamp(cy - s / 2, 0, H - s), s, s};

  // Steps 7 and 9 turned: the same draw lists from each turned camera, whose image is the crop
  // above (its principal point shifted by the crop's corner: only the crop's pixels are
  // rasterized). The turn is about T's centroid, which stays at its pixel, so the crop keeps the
  // neighbourhood.
  d.turned.clear();
  for (int yaw = -kTurnYawSteps; yaw <= kTurnYawSteps; ++yaw)
    for (int pitch = -kTurnPitchSteps; pitch <= kTurnPitchSteps; ++pitch) {
      if (yaw == 0 && pitch == 0) continue;
      CameraView tc = turned_camera(d, yaw, pitch);
      tc.width = d.crop[2];
      tc.height = d.crop[3];
      tc.cx -= d.crop[0];
      tc.cy -= d.crop[1];
      TurnedFrames tf;
      tf.yaw = yaw;
      tf.pitch = pitch;
      const DrawList turned_plan = page_list(d, d.bundle, region, tc);
      const ImageU8 final_turned = execute(turned_plan, threads).image;
      for (const Bundle* b : partition_bundles) {
        // A case's plan is the vertex-centred K bundle's (explain_data.cpp): the same draw list.
        const bool same_as_final = region && b == bundles.vertex_k;
        tf.partitions.push_back(same_as_final ? final_turned : execute(page_list(d, *b, true, tc), threads).image);
      }
      tf.seed_form = execute(seed_list(d.bundle, turned_plan), threads).image;
      tf.final_image = final_turned;
      d.turned.push_back(std::move(tf));
    }
}

CameraView turned_camera(const ExplainData& d, int yaw_steps, int pitch_steps) {
  // The wireframe script's rotate() (explain_assets.cpp): yaw about the camera's second axis,
  // then pitch about its first, applied to camera coordinates about T's centroid o.
  const double kRad = 3.14159265358979323846 / 180;
  const double yaw = yaw_steps * kTurnStepDeg * kRad, pitch = pitch_steps * kTurnStepDeg * kRad;
  Eigen::Matrix3d Ry, Rx;
  Ry << std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw);
  Rx << 1, 0, 0, 0, std::cos(pitch), -std::sin(pitch), 0, std::sin(pitch), std::cos(pitch);
  const Eigen::Matrix3d Q = Rx * Ry;
  const auto& T = d.in.mesh.triangles[d.triangle];
  const Eigen::Vector3d o = (d.in.mesh.vertices[T[0]] + d.in.mesh.vertices[T[1]] + d.in.mesh.vertices[T[2]]) / 3.0;
  CameraView c = d.in.calibration.views[d.camera];
  const Eigen::Vector3d ro = c.R * o;
  c.t = ro + c.t - Q * ro;  // X_cam' = Q R (X - o) + (R o + t)
  c.R = Q * c.R;
  return c;
}

}  // namespace lfm
