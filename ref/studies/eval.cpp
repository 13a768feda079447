#include "ref/studies/eval.h"

#include "ref/studies/eval_targets.h"

#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/frame_stats.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// The bundle with its float atlases replaced by the values its bytes stand for (byte / 255):
// render_float of it evaluates the quantized atlases without the framebuffer's rounding.
Bundle dequantized(const Bundle& b) {
  Bundle q = b;
  for (BundleTerm& t : q.terms)
    for (int s = 0; s < 2; ++s)
      for (Atlas* a : {&t.surface[s], &t.view[s]}) {
        if (!a->present()) continue;
        a->values.resize(a->rgb.size());
        for (std::size_t i = 0; i < a->rgb.size(); ++i) a->values[i] = a->rgb[i] / 255.0f;
      }
  return q;
}

using Target = EvalTarget;
using Pooled = PooledScores;

// Seam statistics of one frame (eval.h): jumps between 4-adjacent covered pixels.
void add_seams(const std::vector<std::int32_t>& triangle, const ImageU8& ours, const ImageU8& truth,
               FrameScore& seam, FrameScore& interior) {
  const int W = ours.width, H = ours.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const int t0 = triangle[i];
      if (t0 < 0) continue;
      const int nb[2][2] = {{1, 0}, {0, 1}};
      for (const auto& d : nb) {
        const int xx = x + d[0], yy = y + d[1];
        if (xx >= W || yy >= H) continue;
        const std::size_t j = static_cast<std::size_t>(yy) * W + xx;
        const int t1 = triangle[j];
        if (t1 < 0) continue;
        FrameScore& dst = t1 != t0 ? seam : interior;
        for (int ch = 0; ch < 3; ++ch) {
          const double jo = double(ours.pixels[i * 3 + ch]) - ours.pixels[j * 3 + ch];
          const double jt = double(truth.pixels[i * 3 + ch]) - truth.pixels[j * 3 + ch];
          dst.sse += (jo - jt) * (jo - jt);
        }
        dst.samples += 3;
      }
    }
}

// The case as evaluated: photographs resized when asked, the held-out cameras keeping the size
// they had (so that figures at different photograph sizes compare the same frames).
Case evaluated_case(const std::string& case_file, const EvalOptions& o) {
  Case c = read_case(case_file);
  if (c.render_cameras.empty())
    throw std::runtime_error(case_file + ": render_cameras is empty: eval scores held-out views, "
                             "add at least one render camera to the case");
  if (o.photo_width > 0 && o.photo_height > 0) {
    for (CameraSpec& s : c.render_cameras) {
      if (!s.width) s.width = c.rig.width;
      if (!s.height) s.height = c.rig.height;
    }
    c.rig.width = o.photo_width;
    c.rig.height = o.photo_height;
  }
  return c;
}

// The bundle's name of a partition (tiling.cpp writes Bundle::partition so).
std::string partition_text(Partition p) {
  return p == Partition::vertex_centred ? "vertex-centred" : "triangle-centred";
}

// Which pixels of each target show surface that no view saw (eval.h, "Unseen surface"): our
// frame's triangle there has no samples.
std::vector<std::vector<std::uint8_t>> unseen_masks(const std::vector<Target>& targets,
                                                    const ResampledLightField& lf) {
  std::vector<std::vector<std::uint8_t>> masks;
  for (const Target& t : targets) {
    std::vector<std::uint8_t> m(t.ours.size(), 0);
    for (std::size_t i = 0; i < m.size(); ++i)
      m[i] = t.ours[i] >= 0 && lf.textures[static_cast<std::size_t>(t.ours[i])].views.empty();
    masks.push_back(std::move(m));
  }
  return masks;
}

// Squared differences over the pixels of `mask`.
FrameScore masked_score(const ImageU8& truth, const ImageU8& ours, const std::vector<std::uint8_t>& mask) {
  FrameScore s;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (int ch = 0; ch < 3; ++ch) {
      const double d = double(truth.pixels[i * 3 + ch]) - ours.pixels[i * 3 + ch];
      s.sse += d * d;
    }
    s.samples += 3;
  }
  return s;
}

}  // namespace

EvalReport evaluate_case(const std::string& case_file, const EvalOptions& options) {
  const Case c = evaluated_case(case_file, options);
  const raster::Profile profile = raster::parse_profile(options.profile);
  const int threads = std::max(1, options.threads);
  EvalReport rep;
  rep.case_name = c.name;
  rep.photo_width = c.rig.width;
  rep.photo_height = c.rig.height;
  // The capture goes into a scratch folder: removed on return, on a throw, and by the
  // interrupt cleanup on SIGINT/SIGTERM (ref/base/files.h).
  const ScratchFolder scratch("lfm-eval");
  const fs::path& tmp = scratch.path();
  auto log = [&](const std::string& s) {
    if (options.progress) std::fprintf(stderr, "eval: %s\n", s.c_str());
  };
  {
    ProcessOptions po;
    po.resample.threads = threads;
    po.resample.progress = options.progress;
    if (options.view_resolution != 0) po.resample.view_resolution = options.view_resolution;
    po.resample.view_interpolation = options.view_interpolation;
    po.resample.partition = options.partition;
    po.resample.footprint_visibility = options.footprint_visibility;
    if (!options.sizes.empty()) {
      check_size_classes(options.sizes);
      po.resample.sizes = options.sizes;
    }
    rep.view_resolution = po.resample.view_resolution;
    rep.view_interpolation = po.resample.view_interpolation;
    rep.sizes = po.resample.sizes;
    po.float_atlases = options.with_float;
    po.compress.mode = options.compress;
    po.align = options.align;
    StageTimes times;
    log("capture and resample");
    PipelineInput in = capture_case(c, tmp / "capture", threads, options.progress, &times);
    split_input_creases(in, options.crease_angle_deg);  // the photographs are of the mesh as read
    rep.ring_share = options.ring_share;
    std::optional<Visibility> vis = split_input_ring_views(in, po.resample, options.ring_share, &times, &rep.ring_split);
    ResampledLightField lf = resample_input(in, po.resample, &times, vis ? &*vis : nullptr);
    vis.reset();
    rep.vertices = static_cast<int>(in.mesh.vertices.size());
    rep.capture_s = times.capture_s;
    rep.resample_s = times.visibility_s + times.resample_s;
    rep.times = times;
    rep.partition = partition_text(options.partition);
    rep.texels = static_cast<long long>(lf.diag.texels);
    rep.triangles_unseen = lf.diag.triangles_unseen;

    log("ground truth");
    const Scene scene = make_scene(c);
    std::vector<Target> held = held_out_targets(c, scene, lf.mesh);
    for (const Target& t : held) rep.cameras.push_back(t.name);
    std::vector<Target> captured = captured_targets(in, scene, options.captured);
    for (const Target& t : captured) rep.captured_cameras.push_back(t.name);
    bool masks_made = false;
    std::vector<std::vector<std::uint8_t>> unseen;  // per held-out target (the main partition's)

    auto run_one = [&](ResampledLightField& field, const std::string& method, int rank,
                       EvalRun* run, SeamStats* seams, bool ceiling) {
      ProcessOptions o = po;
      o.factor.method = factor::parse_method(method);
      o.factor.rank = rank;
      StageTimes t;
      const Bundle b = bundle_light_field(field, in, o, &t);
      if (!masks_made) {
        make_masks(held, b, threads);
        make_masks(captured, b, threads);
        unseen = unseen_masks(held, field);
        for (const auto& m : unseen) rep.unseen_pixels += std::count(m.begin(), m.end(), 1);
        masks_made = true;
      }
      const bool main_partition = &field == &lf;
      if (main_partition && options.on_bundle) options.on_bundle(b, t);
      run->method = method;
      run->rank = rank;
      run->partition = b.partition;
      run->factor_rel_error = b.factor_rel_error;
      run->factor_s = t.factor_s;
      run->term_passes = term_pass_count(b);
      const Bundle q8 = options.with_float ? dequantized(b) : Bundle{};
      Pooled truth{}, like{}, float_like{}, float_truth{}, atlas8{}, cap{}, ceil_like{}, ceil_truth{};
      FrameScore seam, interior, unseen_frame, unseen_ceiling;
      for (std::size_t h = 0; h < held.size(); ++h) {
        const Target& tr = held[h];
        const ImageU8 ours = render_frame(b, tr.view, profile, RenderFault::none, threads);
        if (main_partition) {
          unseen_frame.add(masked_score(tr.like, ours, unseen[h]));
          run->fragments_per_frame +=
              static_cast<double>(frame_stats(build_draw_list(b, tr.view), tr.ours).fragments) /
              static_cast<double>(held.size());
        }
        const Pooled st = score_regions(tr.truth, ours, tr.masks_truth);
        const Pooled sl = score_regions(tr.like, ours, tr.masks_like);
        pool(truth, st);
        pool(like, sl);
        EvalCamera ec;
        ec.camera = tr.name;
        ec.psnr_db = st[0].psnr_db();
        ec.like_db = sl[0].psnr_db();
        ec.interior_db = sl[1].psnr_db();
        ec.counted_pixels = static_cast<long long>(st[0].samples / 3);
        if (options.with_float) {
          const ImageU8 f = to_u8(render_float(b, tr.view, threads));
          const Pooled ft = score_regions(tr.truth, f, tr.masks_truth);
          ec.psnr_float_db = ft[0].psnr_db();
          pool(float_truth, ft);
          pool(float_like, score_regions(tr.like, f, tr.masks_like));
          pool(atlas8, score_regions(tr.like, to_u8(render_float(q8, tr.view, threads)), tr.masks_like));
        }
        if (ceiling) {
          const ImageU8 cl = to_u8(render_light_field(b, field, tr.view, threads));
          pool(ceil_like, score_regions(tr.like, cl, tr.masks_like));
          pool(ceil_truth, score_regions(tr.truth, cl, tr.masks_truth));
          unseen_ceiling.add(masked_score(tr.like, cl, unseen[h]));
        }
        if (seams) add_seams(tr.ours, ours, tr.truth, seam, interior);
        run->cameras.push_back(ec);
      }
      for (const Target& tr : captured)
        pool(cap, score_regions(tr.truth, render_frame(b, tr.view, profile, RenderFault::none, threads),
                                tr.masks_truth));
      run->truth = region_psnr(truth);
      run->like = region_psnr(like);
      run->captured = region_psnr(cap);
      run->unseen_db = unseen_frame.psnr_db();
      if (options.with_float) {
        run->float_like = region_psnr(float_like);
        run->float_truth = region_psnr(float_truth);
        run->atlas8_like = region_psnr(atlas8);
      }
      run->psnr_db = run->truth[Region::all];
      run->psnr_float_db = options.with_float ? run->float_truth[Region::all] : 0;
      if (ceiling) {
        rep.ceiling = region_psnr(ceil_like);
        rep.ceiling_truth = region_psnr(ceil_truth);
        rep.ceiling_unseen_db = unseen_ceiling.psnr_db();
      }
      if (seams) {
        seams->partition = b.partition;
        seams->method = method;
        seams->rank = rank;
        seams->seam_rmse = seam.samples > 0 ? std::sqrt(seam.sse / seam.samples) : 0;
        seams->interior_rmse = interior.samples > 0 ? std::sqrt(interior.sse / interior.samples) : 0;
        seams->seam_pairs = static_cast<long long>(seam.samples / 3);
        seams->interior_pairs = static_cast<long long>(interior.samples / 3);
        seams->psnr_db = run->psnr_db;
      }
    };

    std::vector<std::pair<std::string, int>> settings = options.settings;
    if (settings.empty())
      for (const std::string& m : options.methods)
        for (int k : options.ranks) settings.emplace_back(m, k);
    const bool seams = options.seams && !settings.empty();
    const std::string seam_method = settings.empty() ? "" : settings.front().first;
    bool first = true;
    for (const auto& [m, k] : settings) {
      log(m + " K=" + std::to_string(k));
      EvalRun run;
      SeamStats vs;
      const bool with_seams = seams && m == seam_method;
      run_one(lf, m, k, &run, with_seams ? &vs : nullptr, first);
      first = false;
      if (with_seams) rep.seams.push_back(vs);
      rep.runs.push_back(std::move(run));
    }
    if (options.after_runs && masks_made) {
      const EvalContext cx{in, lf, po, [&](const Bundle& b) {
                             EvalScore es;
                             Pooled like{};
                             for (const Target& tr : held) {
                               pool(like, score_regions(tr.like, render_frame(b, tr.view, profile,
                                                                              RenderFault::none, threads),
                                                        tr.masks_like));
                               es.fragments_per_frame +=
                                   static_cast<double>(frame_stats(build_draw_list(b, tr.view), tr.ours).fragments) /
                                   static_cast<double>(held.size());
                             }
                             es.like = region_psnr(like);
                             return es;
                           }};
      options.after_runs(cx);
    }
    // What a photograph at each held-out camera would score against the like-for-like truth.
    Pooled photos{};
    for (const Target& tr : held) pool(photos, score_regions(tr.like, tr.truth, tr.masks_like));
    rep.photographs = region_psnr(photos);
    if (seams) {
      const std::string m = seam_method;
      ResampleOptions tro = po.resample;
      tro.partition = options.partition == Partition::vertex_centred ? Partition::triangle_centred
                                                                      : Partition::vertex_centred;
      log("seams: " + partition_text(tro.partition) + " resampling");
      StageTimes t2;
      ResampledLightField tlf = resample_input(in, tro, &t2);
      for (const auto& [sm, k] : settings) {
        if (sm != m) continue;
        log("seams: " + partition_text(tro.partition) + " " + m + " K=" + std::to_string(k));
        EvalRun tr;
        SeamStats ts;
        run_one(tlf, m, k, &tr, &ts, false);
        rep.seams.push_back(ts);
        rep.runs.push_back(std::move(tr));
      }
    }
  }
  return rep;
}

}  // namespace lfm
