#include "ref/tools/eval.h"

#include "raster/profile.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// A pooled PSNR of identical images is infinite; reported as this (JSON has no infinity).
constexpr double kInfinitePsnr = 999;

struct Truth {
  std::string name;
  CameraView view;
  ImageU8 image;
};

using Score = FrameScore;

}  // namespace

FrameScore score_frame(const ImageU8& truth, const ImageU8& ours, const PlanCoverage& pc,
                       const std::array<std::uint8_t, 3>& bg) {
  FrameScore s;
  const std::size_t n = static_cast<std::size_t>(truth.width) * truth.height;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* t = &truth.pixels[i * 3];
    const bool truth_bg = t[0] == bg[0] && t[1] == bg[1] && t[2] == bg[2];
    if (pc.triangle[i] < 0 && truth_bg) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(t[c]) - ours.pixels[i * 3 + c];
      s.sse += d * d;
    }
    s.samples += 3;
  }
  return s;
}

namespace {

ImageU8 to_u8(const Image& f) {
  ImageU8 out;
  out.width = f.width;
  out.height = f.height;
  out.channels = 3;
  out.pixels.resize(static_cast<std::size_t>(f.width) * f.height * 3);
  for (std::size_t i = 0; i < out.pixels.size(); ++i)
    out.pixels[i] = static_cast<std::uint8_t>(
        std::floor(std::clamp(static_cast<double>(f.pixels[i]), 0.0, 1.0) * 255.0 + 0.5));
  return out;
}

}  // namespace

double psnr_from_sse(double sse, double samples) {
  if (samples <= 0 || sse <= 0) return kInfinitePsnr;
  return 10 * std::log10(255.0 * 255.0 / (sse / samples));
}

EvalReport evaluate_case(const std::string& case_file, const EvalOptions& options) {
  const Case c = read_case(case_file);
  if (c.render_cameras.empty())
    throw std::runtime_error(case_file + ": render_cameras is empty: eval scores held-out views, "
                             "add at least one render camera to the case");
  const raster::Profile profile = raster::parse_profile(options.profile);
  EvalReport rep;
  rep.case_name = c.name;
  const fs::path tmp = fs::temp_directory_path() / ("lfm-eval-" + std::to_string(::getpid()));
  auto log = [&](const std::string& s) {
    if (options.progress) std::fprintf(stderr, "eval: %s\n", s.c_str());
  };
  try {
    ProcessOptions po;
    po.resample.threads = std::max(1, options.threads);
    po.resample.progress = options.progress;
    if (options.view_resolution > 0) po.resample.view_resolution = options.view_resolution;
    rep.view_resolution = po.resample.view_resolution;
    po.float_atlases = options.with_float;
    StageTimes times;
    log("capture and resample");
    const PipelineInput in =
        read_input(case_file, tmp / "capture", po.resample.threads, po.resample.progress, &times);
    ResampledLightField lf = resample_input(in, po.resample, &times);
    rep.capture_s = times.capture_s;
    rep.resample_s = times.visibility_s + times.resample_s;

    const Scene scene = make_scene(c);
    std::vector<Truth> truths;
    for (const CameraSpec& spec : c.render_cameras) {
      Truth t;
      t.name = spec.name;
      t.view = find_camera(c, lf.mesh, spec.name);
      t.image = render_view(scene, t.view).to_u8();
      truths.push_back(std::move(t));
      rep.cameras.push_back(spec.name);
    }
    std::array<std::uint8_t, 3> bg{};
    for (int k = 0; k < 3; ++k) bg[k] = linear_to_srgb8(c.background[k]);

    auto run_one = [&](ResampledLightField& field, const std::string& method, int rank,
                       EvalRun* run, SeamStats* seams) {
      ProcessOptions o = po;
      o.factor.method = factor::parse_method(method);
      o.factor.rank = rank;
      StageTimes t;
      const Bundle b = bundle_light_field(field, in, o, &t);
      run->method = method;
      run->rank = rank;
      run->partition = b.partition;
      run->factor_rel_error = b.factor_rel_error;
      run->factor_s = t.factor_s;
      for (const BundlePass& p : b.passes) run->term_passes += p.kind == BundlePass::Kind::term;
      Score total, total_f;
      Score seam, interior;
      for (const Truth& tr : truths) {
        const ImageU8 ours = render_frame(b, tr.view, profile, RenderFault::none, options.threads);
        const PlanCoverage pc = plan_coverage(b, tr.view, options.threads);
        const Score s = score_frame(tr.image, ours, pc, bg);
        EvalCamera ec;
        ec.camera = tr.name;
        ec.psnr_db = psnr_from_sse(s.sse, s.samples);
        ec.counted_pixels = static_cast<long long>(s.samples / 3);
        total.sse += s.sse;
        total.samples += s.samples;
        if (options.with_float) {
          const Score sf = score_frame(tr.image, to_u8(render_float(b, tr.view, options.threads)), pc, bg);
          ec.psnr_float_db = psnr_from_sse(sf.sse, sf.samples);
          total_f.sse += sf.sse;
          total_f.samples += sf.samples;
        }
        run->cameras.push_back(ec);
        if (seams) {
          // Pairs of 4-adjacent covered pixels (right and down neighbours): the jump between
          // them in our image minus the jump in the truth.
          const int W = pc.width, H = pc.height;
          for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
              const std::size_t i = static_cast<std::size_t>(y) * W + x;
              const int t0 = pc.triangle[i];
              if (t0 < 0) continue;
              const int nb[2][2] = {{1, 0}, {0, 1}};
              for (const auto& d : nb) {
                const int xx = x + d[0], yy = y + d[1];
                if (xx >= W || yy >= H) continue;
                const std::size_t j = static_cast<std::size_t>(yy) * W + xx;
                const int t1 = pc.triangle[j];
                if (t1 < 0) continue;
                Score& dst = t1 != t0 ? seam : interior;
                for (int ch = 0; ch < 3; ++ch) {
                  const double jo = double(ours.pixels[i * 3 + ch]) - ours.pixels[j * 3 + ch];
                  const double jt = double(tr.image.pixels[i * 3 + ch]) - tr.image.pixels[j * 3 + ch];
                  dst.sse += (jo - jt) * (jo - jt);
                }
                dst.samples += 3;
              }
            }
        }
      }
      run->psnr_db = psnr_from_sse(total.sse, total.samples);
      run->psnr_float_db = options.with_float ? psnr_from_sse(total_f.sse, total_f.samples) : 0;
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

    const bool seams = options.seams && !options.methods.empty();
    for (const std::string& m : options.methods)
      for (int k : options.ranks) {
        log(m + " K=" + std::to_string(k));
        EvalRun run;
        SeamStats vs;
        const bool with_seams = seams && m == options.methods.front();
        run_one(lf, m, k, &run, with_seams ? &vs : nullptr);
        if (with_seams) rep.seams.push_back(vs);
        rep.runs.push_back(std::move(run));
      }
    if (seams) {
      const std::string m = options.methods.front();
      log("seams: triangle-centred resampling");
      ResampleOptions tro = po.resample;
      tro.partition = Partition::triangle_centred;
      StageTimes t2;
      ResampledLightField tlf = resample_input(in, tro, &t2);
      for (int k : options.ranks) {
        log("seams: triangle-centred " + m + " K=" + std::to_string(k));
        EvalRun tr;
        SeamStats ts;
        run_one(tlf, m, k, &tr, &ts);
        rep.seams.push_back(ts);
        rep.runs.push_back(std::move(tr));
      }
    }
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  fs::remove_all(tmp);
  return rep;
}

nlohmann::json eval_report_json(const EvalReport& r, const EvalOptions& options) {
  using nlohmann::json;
  json runs = json::array();
  for (const auto& run : r.runs) {
    json cams = json::array();
    for (const auto& c : run.cameras) {
      json jc = {{"camera", c.camera}, {"psnr_db", c.psnr_db}, {"counted_pixels", c.counted_pixels}};
      if (options.with_float) jc["psnr_float_db"] = c.psnr_float_db;
      cams.push_back(jc);
    }
    json jr = {{"method", run.method},     {"rank", run.rank},
               {"partition", run.partition}, {"psnr_db", run.psnr_db},
               {"factor_rel_error", run.factor_rel_error}, {"term_passes", run.term_passes},
               {"factor_s", run.factor_s}, {"cameras", cams}};
    if (options.with_float) jr["psnr_float_db"] = run.psnr_float_db;
    runs.push_back(jr);
  }
  json seams = json::array();
  for (const auto& s : r.seams)
    seams.push_back({{"partition", s.partition}, {"method", s.method}, {"rank", s.rank},
                     {"seam_rmse", s.seam_rmse}, {"interior_rmse", s.interior_rmse},
                     {"seam_pairs", s.seam_pairs}, {"interior_pairs", s.interior_pairs},
                     {"psnr_db", s.psnr_db}});
  return {{"case", r.case_name}, {"cameras", r.cameras}, {"profile", options.profile},
          {"view_resolution", r.view_resolution}, {"capture_s", r.capture_s},
          {"resample_s", r.resample_s}, {"runs", runs}, {"seams", seams}};
}

Chart eval_chart(const EvalReport& r, const std::string& profile) {
  Chart c;
  c.title = "lfm eval " + r.case_name + ": PSNR at " + std::to_string(r.cameras.size()) +
            " held-out cameras (" + profile + " profile)";
  ChartPanel time{"accuracy against factorization time", "factorization time (s, log)",
                  "PSNR (dB)", true, false, {}};
  ChartPanel passes{"accuracy against rendering cost", "term passes per frame", "PSNR (dB)",
                    false, false, {}};
  for (const auto& run : r.runs) {
    if (run.partition != "vertex-centred") continue;
    const std::string label = "K=" + std::to_string(run.rank);
    series_named(time, run.method).points.push_back({std::max(run.factor_s, 1e-6), run.psnr_db, label});
    series_named(passes, run.method)
        .points.push_back({static_cast<double>(run.term_passes), run.psnr_db, label});
  }
  c.panels = {time, passes};
  return c;
}

}  // namespace lfm
