#include "ref/studies/sweep.h"

#include "raster/atomic_file.h"
#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/base/framebuffer_image.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/factorization/factor_options.h"
#include "ref/factorization/truncate.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/frame_stats.h"
#include "ref/render/render.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/case.h"
#include "ref/studies/budget_compression.h"
#include "ref/studies/eval_targets.h"
#include "ref/studies/stability.h"

#include <nlohmann/json.hpp>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The profile every frame of the sweep is drawn (and timed) with.
constexpr const char* kSweepProfile = "exact";

// One (N, sizes) group of the grid and its settings, in grid order.
struct Group {
  int view_resolution = 0;
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;
  std::vector<int> sizes;
  std::vector<SweepSetting> settings;
};

std::vector<Group> grid(const SweepOptions& o, const std::vector<int>& default_sizes) {
  if (o.methods.empty()) throw std::invalid_argument("--methods: no method given");
  if (o.ranks.empty() && o.target_errors.empty() && o.target_psnrs.empty())
    throw std::invalid_argument("--ranks: no rank and no target given");
  if (o.view_resolutions.empty()) throw std::invalid_argument("--view-res: no resolution given");
  if (o.view_interpolations.empty()) throw std::invalid_argument("--view-interp: no interpolation given");
  for (const std::string& m : o.methods) {
    try {
      factor::parse_method(m);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--methods: " + std::string(e.what()));
    }
  }
  for (int k : o.ranks)
    if (k < 1 || k > 16) throw std::invalid_argument("--ranks: " + std::to_string(k) + " is outside 1..16");
  if (o.max_rank < 1 || o.max_rank > 16)
    throw std::invalid_argument("--max-rank: " + std::to_string(o.max_rank) + " is outside 1..16");
  for (double e : o.target_errors)
    if (!(e > 0 && e < 1)) throw std::invalid_argument("--target-errors: each must lie in (0, 1)");
  for (double p : o.target_psnrs)
    if (!(p > 0 && p < 200)) throw std::invalid_argument("--target-psnrs: each must lie in (0, 200) dB");
  if (o.compressions.empty()) throw std::invalid_argument("--compress: no compression given");
  std::vector<std::string> compressions;  // canonical names
  for (const std::string& text : o.compressions) {
    CompressionSetting cs;
    try {
      cs = parse_compression_setting(text);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--compress: " + std::string(e.what()));
    }
    compressions.push_back(cs.name());
  }
  std::vector<Group> out;
  for (int n : o.view_resolutions) {
    try {
      check_view_resolution_option(n);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--view-res: " + std::string(e.what()));
    }
    for (ViewInterpolation vi : o.view_interpolations)
    for (const std::vector<int>& set : o.size_sets) {
      Group g;
      g.view_resolution = n;
      g.view_interpolation = vi;
      g.sizes = set.empty() ? default_sizes : set;
      try {
        check_size_classes(g.sizes);
      } catch (const std::exception& e) {
        throw std::invalid_argument("--sizes: " + std::string(e.what()));
      }
      for (const std::string& m : o.methods) {
        auto add = [&](const std::string& target, double value, int rank) {
          SweepSetting s;
          s.method = m;
          s.target = target;
          s.target_value = value;
          s.rank = rank;
          s.view_resolution = n;
          s.view_interpolation = vi;
          s.sizes = g.sizes;
          // The compressions of one factorization follow each other (run_sweep tiles once).
          for (const std::string& c : compressions) {
            s.compression = c;
            g.settings.push_back(s);
          }
        };
        for (int k : o.ranks) add("fixed", 0, k);
        for (double e : o.target_errors) add("rel_error", e, o.max_rank);
        for (double p : o.target_psnrs) add("psnr", p, o.max_rank);
      }
      out.push_back(std::move(g));
    }
  }
  std::set<std::string> seen;
  for (const Group& g : out)
    for (const SweepSetting& s : g.settings)
      if (!seen.insert(s.key()).second)
        throw std::invalid_argument("the grid lists setting " + s.key() + " twice (--ranks, --view-res, --sizes, --compress)");
  return out;
}

// A folder name for a setting (its key with the separators replaced).
std::string folder_name(const SweepSetting& s) {
  std::string k = s.key();
  for (char& c : k)
    if (c == '/' || c == '<' || c == '=') c = '_';
  return k;
}

// Fills every non-svd fixed row's bound from the svd row of the same rank, N and sizes.
void share_bounds(std::vector<SweepRow>& rows) {
  std::map<std::string, double> svd;
  auto slot = [](const SweepRow& r) {
    SweepSetting s = r.setting;
    s.method = "svd";
    return s.key();
  };
  for (const SweepRow& r : rows)
    if (r.setting.method == "svd" && r.setting.target == "fixed" && r.ey_bound >= 0) svd[r.setting.key()] = r.ey_bound;
  for (SweepRow& r : rows) {
    if (r.setting.method == "svd" || r.setting.target != "fixed" || r.ey_bound >= 0) continue;
    const auto it = svd.find(slot(r));
    if (it == svd.end()) continue;
    r.ey_bound = it->second;
    r.bound_source = "svd row";
  }
}

// The factorizations a group's rows share. svd and power are factorized once, at the group's
// largest fixed rank; rows at smaller ranks, and target rows with no more terms per owner, are
// its truncations (ref/factorization/truncate.h). nmf is factorized per fixed rank; a target
// row whose ranks 1 .. K are all fixed rows of the group is composed from their factorizations
// (compose_by_rank), which the adaptive run would make again.
class GroupFactors {
 public:
  GroupFactors(const Group& g, const ResampledLightField& lf, int threads) : g_(g), lf_(lf), threads_(threads) {}

  // The row's factors; `source` and `seconds` get its factor_source and factor_s.
  LightFieldFactors factors(const SweepSetting& s, const ProcessOptions& o, std::string& source, double& seconds) {
    const int full_rank = nested_rank(s.method);
    if (full_rank > 0 && s.rank <= full_rank) {
      Nested& n = nested_[s.method];
      if (!n.made) {
        n.full = fixed(o, full_rank, n.factor_s);
        n.made = true;
      }
      if (s.target == "fixed" && s.rank == full_rank) {
        seconds = n.factor_s;
        return n.full;
      }
      const Clock::time_point t0 = Clock::now();
      // The one pass that computes every truncation's exact errors: in the first truncated
      // row this run computes (ref/studies/SWEEP.md, factor_s).
      if (!n.table) n.table = truncation_table(lf_, n.full, threads_);
      LightFieldFactors f = s.target == "fixed" ? truncate_factors(n.full, *n.table, s.rank)
                                                : truncate_factors(n.full, *n.table, o.rank_target, s.rank);
      seconds = seconds_since(t0);
      source = "truncated from K=" + std::to_string(full_rank);
      return f;
    }
    if (full_rank == 0 && s.target != "fixed" && fixed_ranks_up_to(s.method, s.rank)) {
      const Clock::time_point t0 = Clock::now();
      std::vector<const LightFieldFactors*> by_rank;
      double ignored = 0;
      for (int k = 1; k <= s.rank; ++k) {
        auto& r = by_rank_[s.method];
        if (!r.count(k)) r[k] = fixed(o, k, ignored);
        by_rank.push_back(&r.at(k));
      }
      LightFieldFactors f = compose_by_rank(by_rank, o.rank_target);
      seconds = seconds_since(t0);
      source = "composed from K=1.." + std::to_string(s.rank);
      return f;
    }
    StageTimes t;
    LightFieldFactors f = factor_light_field(lf_, o, &t);
    seconds = t.factor_s;
    if (s.target == "fixed" && full_rank == 0 && composes(s.method, s.rank)) by_rank_[s.method][s.rank] = f;
    return f;
  }

 private:
  struct Nested {
    bool made = false;
    LightFieldFactors full;
    double factor_s = 0;
    std::optional<TruncationTable> table;  // made for the first truncated row
  };

  LightFieldFactors fixed(const ProcessOptions& o, int rank, double& seconds) const {
    ProcessOptions f = o;
    f.factor.rank = rank;
    f.rank_target = {};
    StageTimes t;
    LightFieldFactors out = factor_light_field(lf_, f, &t);
    seconds = t.factor_s;
    return out;
  }
  // The rank `method` is factorized at once (the group's largest fixed rank), 0 when it is
  // factorized per row: nmf (not nested), or no fixed rank in the group.
  int nested_rank(const std::string& method) const {
    if (factor::parse_method(method) == factor::Method::nmf) return 0;
    int k = 0;
    for (const SweepSetting& s : g_.settings)
      if (s.method == method && s.target == "fixed") k = std::max(k, s.rank);
    return k;
  }
  // Whether a target row of `method` will be composed from the fixed rank `rank`.
  bool composes(const std::string& method, int rank) const {
    for (const SweepSetting& s : g_.settings)
      if (s.method == method && s.target != "fixed" && s.rank >= rank && fixed_ranks_up_to(method, s.rank))
        return true;
    return false;
  }
  bool fixed_ranks_up_to(const std::string& method, int rank) const {
    std::set<int> ranks;
    for (const SweepSetting& s : g_.settings)
      if (s.method == method && s.target == "fixed") ranks.insert(s.rank);
    for (int k = 1; k <= rank; ++k)
      if (!ranks.count(k)) return false;
    return true;
  }

  const Group& g_;
  const ResampledLightField& lf_;
  int threads_;
  std::map<std::string, Nested> nested_;                               // svd, power
  std::map<std::string, std::map<int, LightFieldFactors>> by_rank_;  // nmf fixed factors
};

// Frames and scores of one bundle: the held-out cameras (like-for-like truth, fragments, frame
// time) and the captured ones (the photographs). Each held-out frame's draw list is built once
// for both the frame and its fragment count.
void score_frames(const Bundle& b, const std::vector<EvalTarget>& held, const std::vector<EvalTarget>& captured,
                  const raster::Profile& profile, int threads, SweepRow& row) {
  raster::ExecuteOptions eo;
  eo.threads = threads;
  row.term_passes = term_pass_count(b);
  PooledScores like{}, cap{};
  double frame_s = 0, fragments = 0;
  for (const EvalTarget& tr : held) {
    const Clock::time_point tf = Clock::now();
    const raster::DrawList list = build_draw_list(b, tr.view);
    const ImageU8 ours = framebuffer_to_image(raster::execute(list, profile, eo), true);
    frame_s += seconds_since(tf);  // render_frame's work: the list, then the passes
    pool(like, score_regions(tr.like, ours, tr.masks_like));
    fragments += static_cast<double>(frame_stats(list, tr.ours).fragments);
  }
  for (const EvalTarget& tr : captured)
    pool(cap, score_regions(tr.truth, render_frame(b, tr.view, profile, RenderFault::none, threads), tr.masks_truth));
  const double nheld = static_cast<double>(held.size());
  row.frame_ms = 1000.0 * frame_s / nheld;
  row.fragments_per_frame = fragments / nheld;
  const RegionPsnr p = region_psnr(like);
  row.psnr_all = p[Region::all];
  row.psnr_interior = p[Region::interior];
  row.psnr_band = p[Region::band];
  row.psnr_highlights = p[Region::highlights];
  row.psnr_captured = captured.empty() ? 0 : region_psnr(cap)[Region::all];
}

}  // namespace

void check_sweep_options(const SweepOptions& options) {
  grid(options, ProcessOptions{}.resample.sizes);
}

SweepResult run_sweep(const std::string& case_file, const SweepOptions& options, const fs::path& out) {
  const Clock::time_point t_start = Clock::now();
  const int threads = std::max(1, options.threads);
  const ProcessOptions defaults;
  const std::vector<Group> groups = grid(options, defaults.resample.sizes);
  const Case c = read_case(case_file);
  if (c.render_cameras.empty())
    throw std::runtime_error(case_file + ": render_cameras is empty: sweep scores held-out views, "
                             "add at least one render camera to the case");
  fs::create_directories(out);
  const fs::path csv = out / "sweep.csv";

  // Rows kept from an earlier (interrupted) run, by key.
  std::map<std::string, SweepRow> kept;
  std::vector<std::string> kept_order;
  if (fs::exists(csv))
    for (SweepRow& r : read_sweep_csv(csv)) {
      const std::string k = r.setting.key();
      if (kept.emplace(k, std::move(r)).second) kept_order.push_back(k);
    }

  SweepResult res;
  res.case_name = c.name;
  std::map<std::string, SweepRow> done;  // this run's rows, by key
  auto assemble = [&] {
    std::vector<SweepRow> rows;
    std::set<std::string> in_grid;
    for (const Group& g : groups)
      for (const SweepSetting& s : g.settings) {
        const std::string k = s.key();
        in_grid.insert(k);
        if (const auto it = done.find(k); it != done.end()) rows.push_back(it->second);
        else if (const auto jt = kept.find(k); jt != kept.end()) rows.push_back(jt->second);
      }
    for (const std::string& k : kept_order)
      if (!in_grid.count(k)) rows.push_back(kept.at(k));
    share_bounds(rows);
    return rows;
  };
  auto write_files = [&] {
    res.rows = assemble();
    res.seconds = seconds_since(t_start);
    write_file_atomic(csv, sweep_csv(res.rows));
    write_file_atomic(out / "sweep.json", json_text(sweep_json(res), 1) + "\n");
  };

  // A kept compressed row that counted the full manifest (a sweep.csv from before the
  // `manifest` column): recounted with the compact manifest its bundle is written with. A row
  // that counted a compact form (either) keeps its bytes.
  auto stale = [&](const std::string& k) {
    const auto it = kept.find(k);
    return it != kept.end() && it->second.setting.compression != "none" && it->second.manifest_form == "full";
  };
  auto needed = [&](const std::string& k) { return !kept.count(k) || stale(k); };
  // Recounts stale row `r` from its setting's uncompressed bundle `b`.
  auto recount = [](SweepRow& r, const Bundle& b) {
    r.manifest_bytes = compressed_manifest_bytes(b, parse_compression_setting(r.setting.compression));
    r.bundle_bytes = r.manifest_bytes + r.surface_bytes + r.view_bytes;
    r.manifest_form = kManifestCompact;
  };
  // A stale row whose uncompressed bundle a --keep-bundles run kept in DIR/bundles/ is
  // recounted from that bundle's manifest (the setting's own): nothing is tiled or coded.
  for (const Group& g : groups)
    for (const SweepSetting& s : g.settings) {
      if (!stale(s.key())) continue;
      SweepSetting uncompressed = s;
      uncompressed.compression = "none";
      const fs::path kept_dir = out / "bundles" / folder_name(uncompressed);
      if (fs::exists(kept_dir / kBundleManifest)) recount(kept.at(s.key()), read_bundle(kept_dir, false, false));
    }
  long missing = 0;
  for (const Group& g : groups)
    for (const SweepSetting& s : g.settings) {
      if (kept.count(s.key())) ++res.reused;
      if (needed(s.key())) ++missing;
    }

  if (options.stability && !fs::exists(out / "stability.json")) {
    factor::StabilityOptions so;
    write_file_atomic(out / "stability.json", json_text(factor::stability_json(factor::run_stability(so)), 1) + "\n");
  }

  // Scratch folders of sweeps that were interrupted (their process is gone): a signal handler
  // cannot remove a folder (raster/atomic_file.h), the next run does.
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    if (!e.is_directory() || n.rfind("scratch.", 0) != 0) continue;
    const long pid = std::strtol(n.c_str() + 8, nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path());
  }

  if (missing > 0) {
    const fs::path scratch = out / ("scratch." + std::to_string(::getpid()));
    try {
      Progress progress("sweep", missing, "settings", options.progress);
      StageTimes capture_times;
      const PipelineInput in = capture_case(c, scratch / "capture", threads, false, &capture_times);
      const Scene scene = make_scene(c);
      std::vector<EvalTarget> held = held_out_targets(c, scene, in.mesh);
      std::vector<EvalTarget> captured = captured_targets(in, scene, options.captured);
      for (const EvalTarget& t : held) res.cameras.push_back(t.name);
      for (const EvalTarget& t : captured) res.captured_cameras.push_back(t.name);
      const raster::Profile profile = raster::parse_profile(kSweepProfile);
      bool masks_made = false;

      for (const Group& g : groups) {
        bool any = false;
        for (const SweepSetting& s : g.settings) any = any || needed(s.key());
        if (!any) continue;
        ProcessOptions po;
        po.resample.threads = threads;
        po.resample.view_resolution = g.view_resolution;
        po.resample.view_interpolation = g.view_interpolation;
        po.resample.sizes = g.sizes;
        po.float_atlases = false;  // the bundle's bytes are its 8-bit atlases and manifest
        StageTimes rt;
        ResampledLightField lf = resample_input(in, po.resample, &rt);
        GroupFactors shared(g, lf, threads);
        const long long lf_bytes = light_field_bytes(lf), photo_bytes = photograph_bytes(in);
        // The settings in runs that share one factorization and tiling (factor_key): the
        // compressions of one setting follow each other in the grid.
        for (std::size_t first = 0; first < g.settings.size();) {
          std::size_t end = first + 1;
          while (end < g.settings.size() && g.settings[end].factor_key() == g.settings[first].factor_key()) ++end;
          bool any_missing = false;
          for (std::size_t i = first; i < end; ++i) any_missing = any_missing || needed(g.settings[i].key());
          if (!any_missing) {
            first = end;
            continue;
          }
          const SweepSetting& s = g.settings[first];
          ProcessOptions o = po;
          o.factor.method = factor::parse_method(s.method);
          o.factor.rank = s.rank;
          if (s.target == "rel_error") o.rank_target = {RankTarget::Kind::rel_error, s.target_value};
          if (s.target == "psnr") o.rank_target = {RankTarget::Kind::psnr, s.target_value};
          SweepRow base;
          StageTimes t;
          const LightFieldFactors factors = shared.factors(s, o, base.factor_source, t.factor_s);
          const Bundle b = tile_light_field(lf, in, factors, o, &t);
          base.capture_s = capture_times.capture_s + capture_times.load_s;
          base.visibility_s = rt.visibility_s;
          base.resample_s = rt.resample_s;
          base.factor_s = t.factor_s;
          base.tile_s = t.tile_s;
          base.rel_error = factors.rel_error;
          base.fallbacks = factors.fallbacks;
          base.not_converged = factors.not_converged;
          base.light_field_bytes = lf_bytes;
          base.photo_bytes = photo_bytes;
          double rank_sum = 0;
          for (const OwnerFactors& of : factors.owners) rank_sum += of.rank;
          base.mean_rank = factors.owners.empty() ? 0 : rank_sum / static_cast<double>(factors.owners.size());
          if (s.method == "svd" && s.target == "fixed") {
            // The float factors' sigma_k carry float rounding, so norm^2 - sum sigma_k^2 is good to
            // about 1e-4 of the norm; the svd's own error is an upper bound of the true one.
            base.ey_bound = std::min(sweep_bound_from_svd(factors), factors.rel_error);
            base.bound_source = "svd factors";
          }
          // The bundle, written for its bytes (a compressed row counts its manifest and its
          // compressed atlas files, budget_compression.h).
          SweepSetting uncompressed = s;
          uncompressed.compression = "none";
          const fs::path dir =
              options.keep_bundles ? out / "bundles" / folder_name(uncompressed) : scratch / "bundle";
          const Clock::time_point tw = Clock::now();
          write_bundle(b, dir, false, threads);
          base.write_s = seconds_since(tw);
          const BundleBytes bytes = bundle_bytes(dir);
          base.surface_bytes = bytes.surface;
          base.view_bytes = bytes.view;
          base.manifest_bytes = bytes.manifest;

          if (!masks_made) {
            make_masks(held, b, threads);
            make_masks(captured, b, threads);
            masks_made = true;
          }
          for (std::size_t i = first; i < end; ++i) {
            const SweepSetting& sc = g.settings[i];
            if (!needed(sc.key())) continue;
            const CompressionSetting cs = parse_compression_setting(sc.compression);
            if (kept.count(sc.key())) {  // stale: only its manifest recounted
              SweepRow row = kept.at(sc.key());
              recount(row, b);
              done[sc.key()] = row;
              write_files();
              progress.add(1);
              continue;
            }
            SweepRow row = base;
            row.setting = sc;
            if (i > first) row.shared += "+factor+tile";
            const Clock::time_point tc = Clock::now();
            BundleBytes stored;
            const Bundle c = cs.none() ? Bundle{} : compressed_bundle(b, cs, threads, &stored);
            row.compress_s = cs.none() ? 0 : seconds_since(tc);
            const long long manifest = cs.none() ? 0 : compressed_manifest_bytes(b, cs);
            const CompressionBytes cb = compression_bytes(b, cs, dir, stored, manifest);
            row.bundle_bytes = cb.file;
            row.gpu_bytes = cb.gpu;
            if (!cs.none()) {
              // The atlas files are the compressed ones, the manifest compact.
              row.surface_bytes = stored.surface;
              row.view_bytes = stored.view;
              row.manifest_bytes = manifest;
              row.manifest_form = kManifestCompact;
            }
            score_frames(cs.none() ? b : c, held, captured, profile, threads, row);
            done[sc.key()] = row;
            ++res.computed;
            write_files();
            progress.add(1);
          }
          if (!options.keep_bundles) fs::remove_all(dir);
          first = end;
        }
      }
    } catch (...) {
      std::error_code ec;
      fs::remove_all(scratch, ec);
      throw;
    }
    fs::remove_all(scratch);
  }
  write_files();
  return res;
}

}  // namespace lfm
