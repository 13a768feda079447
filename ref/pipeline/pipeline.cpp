#include "ref/pipeline/pipeline.h"

#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/manifest_arrays.h"
#include "ref/bundle/tiling.h"
#include "ref/resampling/visibility.h"
#include "ref/scanner/capture.h"
#include "ref/scene/creases.h"

#include <nlohmann/json.hpp>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace lfm {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Hands the heap's free memory back to the system between stages. glibc keeps what a stage
// freed (its arenas are trimmed only at their top, and its dynamic mmap threshold moves blocks
// up to 32 MB into them), so without this the peak resident memory of a run is the sum of the
// stages' peaks rather than the largest: on the bunny the visibility pass's buffers and each
// chunk's samples would stay resident through the tiling. Only the resident pages change,
// never a value.
void release_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

// The mesh file names a capture folder may use, in the order the error lists them.
constexpr const char* kCaptureMeshNames[] = {"mesh.obj", "mesh.off", "mesh.ply"};

bool is_mesh_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".obj" || e == ".off" || e == ".ply";
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// Dropped faces and ignored lines of a mesh file are never silent: one line on stderr.
void warn_mesh(const MeshReport& report) {
  const std::string w = report.warnings();
  if (!w.empty()) std::fprintf(stderr, "lfm: warning: %s\n", w.c_str());
}

}  // namespace

bool is_case_file(const std::string& input) {
  return fs::is_regular_file(input) && fs::path(input).extension() == ".json";
}

fs::path default_capture_dir(const fs::path& out) { return out / "capture"; }

ImageU8 CapturedPhotographs::take(int view) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (view < 0 || static_cast<std::size_t>(view) >= images_.size()) return {};
  return std::exchange(images_[view], ImageU8{});
}

std::shared_ptr<const ImageU8> CapturedPhotographs::held(int view) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (view < 0 || static_cast<std::size_t>(view) >= images_.size() || images_[view].pixels.empty()) return {};
  // Not owning (the aliasing constructor with no owner): the vector is never resized, and
  // release() waits for no reader, so resample_and_factor releases only after its last chunk.
  return std::shared_ptr<const ImageU8>(std::shared_ptr<const ImageU8>(), &images_[view]);
}

void CapturedPhotographs::release() {
  const std::lock_guard<std::mutex> lock(mutex_);
  for (ImageU8& q : images_) ImageU8().pixels.swap(q.pixels);
}

PipelineInput capture_case(Case c, const fs::path& capture_dir, int threads, bool progress,
                           StageTimes* times, bool keep_photographs) {
  auto t0 = Clock::now();
  // The scanner's scene already holds the cleaned mesh and its frames; mesh.obj is written
  // from that mesh exactly (write_obj: %.17g), so reading it back would give the same.
  MeshReport report;
  Scene scene = make_scene(c, &report);
  warn_mesh(report);
  std::vector<ImageU8> photographs;
  capture(scene, c, capture_dir.string(), std::max(1, threads), progress,
          keep_photographs ? &photographs : nullptr);
  if (times) times->capture_s = since(t0);
  release_free_memory();  // the renderer's buffers
  t0 = Clock::now();
  PipelineInput in;
  in.mesh = std::move(scene.mesh);
  in.frames = std::move(scene.frames);
  in.scene_case = std::move(c);
  in.capture_dir = capture_dir;
  in.calibration = ReadCalibFile((capture_dir / kCaptureCalibration).string());
  if (keep_photographs) in.photographs = std::make_shared<CapturedPhotographs>(std::move(photographs));
  if (times) times->load_s = since(t0);
  return in;
}

fs::path capture_mesh_file(const fs::path& capture_dir) {
  const std::string folder = capture_dir.string();
  std::vector<std::string> named, any;
  for (const char* n : kCaptureMeshNames)
    if (fs::is_regular_file(capture_dir / n)) named.push_back(n);
  if (named.size() == 1) return capture_dir / named.front();
  if (named.size() > 1)
    throw std::runtime_error(folder + " holds " + std::to_string(named.size()) + " meshes (" + joined(named) +
                             "): keep the one the photographs were taken of, or move the others away. " +
                             kCaptureFolderText);
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(capture_dir, ec))
    if (e.is_regular_file(ec) && is_mesh_extension(e.path())) any.push_back(e.path().filename().string());
  std::sort(any.begin(), any.end());  // directory order is the file system's: list it stably
  if (any.size() == 1) return capture_dir / any.front();
  if (any.empty())
    throw std::runtime_error(folder + " has no mesh (no .obj, .off or .ply file). " + kCaptureFolderText);
  throw std::runtime_error(folder + " holds " + std::to_string(any.size()) + " mesh files (" + joined(any) +
                           ") and none is named mesh.obj, mesh.off or mesh.ply: name the one the "
                           "photographs were taken of so, or move the others away. " + kCaptureFolderText);
}

PipelineInput read_capture(const fs::path& capture_dir, StageTimes* times) {
  const auto t0 = Clock::now();
  PipelineInput in;
  in.capture_dir = capture_dir;
  const fs::path calib_path = capture_dir / kCaptureCalibration;
  if (!fs::is_directory(capture_dir))
    throw std::runtime_error(capture_dir.string() + " is not a folder. " + kCaptureFolderText);
  if (!fs::is_regular_file(calib_path))
    throw std::runtime_error(capture_dir.string() + " is not a capture folder: it has no " + kCaptureCalibration +
                             ". " + kCaptureFolderText);
  const fs::path mesh_path = capture_mesh_file(capture_dir);
  MeshReport report;
  in.mesh = ParseSDF(mesh_path.string(), &report);
  warn_mesh(report);
  in.frames = GenVerInfo(in.mesh);
  in.calibration = ReadCalibFile(calib_path.string());
  // The path rule (ref/base/files.h): a photograph named in calibration.txt lies inside the
  // capture folder, so no stage reads a file outside it.
  for (const CameraView& v : in.calibration.views)
    path_inside(capture_dir, v.image, calib_path.string() + ": camera '" + v.image + "'");
  if (times) times->load_s = since(t0);
  return in;
}

PipelineInput case_geometry(const Case& c) {
  PipelineInput in;
  in.scene_case = c;
  in.mesh = ParseSDF(c.mesh_path);
  in.frames = GenVerInfo(in.mesh);
  in.calibration.views = rig_cameras(c, in.mesh);
  return in;
}

PipelineInput read_geometry(const std::string& input) {
  return is_case_file(input) ? case_geometry(read_case(input)) : read_capture(input);
}

void split_input_creases(PipelineInput& in, double angle_deg) {
  if (angle_deg <= 0) return;
  in.mesh = split_creases(in.mesh, angle_deg);
  in.frames = GenVerInfo(in.mesh);
}

PipelineInput read_input(const std::string& input, const fs::path& capture_dir, int threads,
                         bool progress, StageTimes* times) {
  if (is_case_file(input)) return capture_case(read_case(input), capture_dir, threads, progress, times, true);
  if (fs::is_directory(input)) {
    PipelineInput in = read_capture(input, times);
    // Every photograph up front: resampling reads them only as it reaches them, and a missing
    // one should stop the run before the visibility pass, not minutes into it.
    for (const CameraView& v : in.calibration.views)
      if (!fs::is_regular_file(in.capture_dir / v.image))
        throw std::runtime_error((in.capture_dir / kCaptureCalibration).string() + " names the photograph " +
                                 v.image + ", which is not in " + in.capture_dir.string() + ". " +
                                 kCaptureFolderText);
    return in;
  }
  throw std::runtime_error(input + (fs::exists(input) ? ": neither a case file (.json) nor a capture folder. "
                                                      : ": no such case file or capture folder. ") +
                           kCaptureFolderText);
}

namespace {

// CalcVisibility of the input's views, timed into times->visibility_s: the first step of both
// resample_input and resample_and_factor.
Visibility timed_visibility(const PipelineInput& in, const ResampleOptions& options, StageTimes* times) {
  const auto t0 = Clock::now();
  VisibilityOptions vo;
  vo.threads = options.threads;
  vo.progress = options.progress;
  vo.footprint = options.footprint_visibility;
  Visibility vis = CalcVisibility(in.mesh, in.frames, in.calibration, vo);
  if (times) times->visibility_s = since(t0);
  return vis;
}

// The visibility a resampling uses: `given` (split_input_ring_views'), checked against the
// input's mesh, or else CalcVisibility's, computed into `computed`.
const Visibility& visibility_for(const PipelineInput& in, const ResampleOptions& options, StageTimes* times,
                                 const Visibility* given, std::optional<Visibility>& computed, const char* who) {
  if (!given) return computed.emplace(timed_visibility(in, options, times));
  if (given->triangles != static_cast<int>(in.mesh.triangles.size()))
    throw std::invalid_argument(std::string(who) + ": the visibility given is not of this mesh's triangles");
  return *given;
}

}  // namespace

std::optional<Visibility> split_input_ring_views(PipelineInput& in, const ResampleOptions& options, double share,
                                                 StageTimes* times, RingSplitReport* report) {
  if (share <= 0) return std::nullopt;
  Visibility vis = timed_visibility(in, options, times);
  in.mesh = split_unshared_rings(in.mesh, vis, share, report);
  in.frames = GenVerInfo(in.mesh);
  return vis;
}

ResampledLightField resample_input(const PipelineInput& in, const ResampleOptions& options,
                                   StageTimes* times, const Visibility* visibility) {
  std::optional<Visibility> computed;
  const Visibility& vis = visibility_for(in, options, times, visibility, computed, "resample_input");
  auto t0 = Clock::now();
  const ImageSource images = [&](int u) {
    if (in.photographs) {
      ImageU8 q = in.photographs->take(u);  // read as bytes, freed after its view is resampled
      if (!q.pixels.empty()) return Photograph(std::make_shared<const ImageU8>(std::move(q)));
    }
    return Photograph(read_image((in.capture_dir / in.calibration.views[u].image).string()));
  };
  ResampledLightField lf = ResampleLF(in.mesh, in.frames, in.calibration, vis, images, options);
  if (times) times->resample_s = since(t0);
  return lf;
}

namespace {

// The factorization's options inside the pipeline (its stopping rules, threads, progress).
FactorLightFieldOptions pipeline_factor_options(const ProcessOptions& options) {
  FactorLightFieldOptions fo;
  fo.factor = options.factor;
  fo.target = options.rank_target;
  fo.factor.compute_bound = false;
  if (fo.factor.method == factor::Method::nmf) {
    if (fo.factor.tol == 0) fo.factor.tol = kProcessNmfTol;
    if (fo.factor.max_iter == 0) fo.factor.max_iter = kProcessNmfMaxIter;
  }
  if (fo.factor.method == factor::Method::svd && fo.factor.tol == 0) fo.factor.tol = kProcessSvdTol;
  fo.threads = std::max(1, options.resample.threads);
  fo.progress = options.resample.progress;
  return fo;
}

// The triangles whose samples owner o's matrix reads (decomposition.h: its ring, or itself).
const std::vector<int>& owner_triangles(const ResampledLightField& lf, int owner, std::vector<int>& single) {
  if (lf.partition == Partition::vertex_centred) return lf.rings[owner];
  single.assign(1, owner);
  return single;
}

// The owners in breadth-first order over the mesh (owners sharing a triangle are neighbours),
// each component from its lowest owner, neighbours in ascending order: a triangle's owners
// then lie close together in the order, so that the chunks of resample_and_factor free each
// triangle's samples soon after resampling them. A mesh's own vertex order need not be local
// (a scan's is not): in index order most of the bunny's triangles are read by chunks far apart.
std::vector<int> owner_order(const ResampledLightField& lf) {
  const int owners = matrix_count(lf);
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  std::vector<char> seen(owners, 0);
  std::vector<int> order, next, single;
  order.reserve(owners);
  for (int start = 0; start < owners; ++start) {
    if (seen[start]) continue;
    seen[start] = 1;
    order.push_back(start);
    for (std::size_t head = order.size() - 1; head < order.size(); ++head) {
      next.clear();
      for (int t : owner_triangles(lf, order[head], single))
        for (int v : lf.mesh.triangles[t]) {
          if (by_vertex) next.push_back(v);
          else next.insert(next.end(), lf.rings[v].begin(), lf.rings[v].end());
        }
      std::sort(next.begin(), next.end());
      for (int o : next)
        if (o >= 0 && o < owners && !seen[o]) {
          seen[o] = 1;
          order.push_back(o);
        }
    }
  }
  return order;
}

}  // namespace

LightFieldFactors factor_light_field(const ResampledLightField& lf, const ProcessOptions& options,
                                     StageTimes* times) {
  const auto t0 = Clock::now();
  LightFieldFactors factors = FactorLightField(lf, pipeline_factor_options(options));
  if (times) times->factor_s = since(t0);
  return factors;
}

ResampledFactors resample_and_factor(const PipelineInput& in, const ProcessOptions& options,
                                     StageTimes* times, std::size_t chunk_bytes, const Visibility* visibility) {
  const ResampleOptions& ro = options.resample;
  std::optional<Visibility> computed;
  const Visibility& vis = visibility_for(in, ro, times, visibility, computed, "resample_and_factor");
  release_free_memory();  // the depth buffers of every view
  auto t0 = Clock::now();
  ResampledFactors r;
  ResampledLightField& lf = r.lf;
  lf = ResampleLayout(in.mesh, in.frames, in.calibration, vis, ro);
  const int nt = static_cast<int>(lf.textures.size());
  // Chunks of owners in owner_order; first[t] / last[t]: the chunks that resample and free t.
  const bool held = in.photographs != nullptr;
  std::vector<int> first(nt, -1), last(nt, -1), single;
  OwnerChunks chunks;
  std::size_t bytes = 0;
  for (int o : owner_order(lf)) {
    std::size_t add = 0;
    for (int t : owner_triangles(lf, o, single))
      if (first[t] < 0) add += lf.textures[t].views.size() * lf.textures[t].texels() * kLightFieldChannels * sizeof(float);
    if (chunks.owners.empty() || (held && bytes > 0 && bytes + add > chunk_bytes)) {
      chunks.owners.emplace_back();
      bytes = 0;
    }
    const int c = static_cast<int>(chunks.owners.size()) - 1;
    chunks.owners.back().push_back(o);
    bytes += add;
    for (int t : owner_triangles(lf, o, single)) {
      if (first[t] < 0) first[t] = c;
      last[t] = c;
    }
  }
  const int count = static_cast<int>(chunks.owners.size());
  const ImageSource images = [&](int u) {
    if (held)
      if (std::shared_ptr<const ImageU8> q = in.photographs->held(u)) return Photograph(std::move(q));
    return Photograph(read_image((in.capture_dir / in.calibration.views[u].image).string()));
  };
  std::vector<char> wanted(nt, 0);
  // The first chunk reads every photograph (the value range and the photographs' checks are
  // over all of them); a light field without owners still has its range.
  if (count == 0) ResampleTextures(lf, in.calibration, vis, images, wanted, ro, true);
  double layout_s = since(t0), textures_s = 0;
  chunks.prepare = [&](int c) {
    const auto tc = Clock::now();
    for (int t = 0; t < nt; ++t) wanted[t] = first[t] == c;
    ResampleTextures(lf, in.calibration, vis, images, wanted, ro, c == 0);
    if (held && c == count - 1) in.photographs->release();
    textures_s += since(tc);
  };
  chunks.release = [&](int c) {
    for (int t = 0; t < nt; ++t)
      if (last[t] == c) std::vector<float>().swap(lf.textures[t].samples);
    // A factorized owner's cell blends (1.49 M cells of up to 12 slots on the bunny, more than
    // a chunk's samples) are read by nothing after it: the tiling needs its map's cells only.
    for (int o : chunks.owners[c]) std::vector<CellBlend>().swap(lf.view_maps[o].blends);
    // The heap keeps what a chunk freed for the next chunk's samples, which reuse it without
    // faulting fresh pages in (trimming after every chunk made each chunk fault its samples in
    // again: 5.3 us a page here); what the last chunk leaves goes back before the tiling.
    if (c == count - 1) release_free_memory();
  };
  const auto tf = Clock::now();
  r.factors = FactorLightField(lf, pipeline_factor_options(options), &chunks);
  if (times) {
    times->resample_s = layout_s + textures_s;
    times->factor_s = since(tf) - textures_s;
  }
  return r;
}

namespace {

// tile_light_field, with TilingOptions::surface_factors_done (process frees the surface
// factors there).
Bundle tile_light_field_with(const ResampledLightField& lf, const PipelineInput& in,
                             const LightFieldFactors& factors, const ProcessOptions& options,
                             StageTimes* times, std::function<void()> surface_factors_done) {
  const auto t0 = Clock::now();
  TilingOptions to;
  to.keep_float = options.float_atlases;
  to.align = options.align;
  to.threads = std::max(1, options.resample.threads);
  to.surface_factors_done = std::move(surface_factors_done);
  Bundle b = TileToImage(lf, in.frames, factors, to);
  std::optional<Case> named;
  if (!in.scene_case && !options.capture_case.empty()) named = read_case(options.capture_case);
  const Case* c = in.scene_case ? &*in.scene_case : named ? &*named : nullptr;
  b.name = c ? c->name : "capture";
  if (c) {
    for (int k = 0; k < 3; ++k) b.background[k] = linear_to_srgb8(c->background[k]);
    for (const CameraSpec& cs : c->render_cameras)
      b.cameras.push_back({cs.name, find_camera(*c, lf.mesh, cs.name)});
  }
  if (!in.scene_case)
    for (const CameraView& v : in.calibration.views)
      if (!v.has_distortion()) {
        const std::string name = fs::path(v.image).stem().string();
        if (std::none_of(b.cameras.begin(), b.cameras.end(),
                         [&](const NamedCamera& n) { return n.name == name; }))
          b.cameras.push_back({name, v});
      }
  compress_bundle(b, options.compress, std::max(1, options.resample.threads));
  if (times) times->tile_s = since(t0);
  return b;
}

}  // namespace

Bundle tile_light_field(const ResampledLightField& lf, const PipelineInput& in,
                        const LightFieldFactors& factors, const ProcessOptions& options,
                        StageTimes* times) {
  return tile_light_field_with(lf, in, factors, options, times, {});
}

Bundle bundle_light_field(ResampledLightField& lf, const PipelineInput& in,
                          const ProcessOptions& options, StageTimes* times,
                          LightFieldFactors* factors_out, bool release_samples) {
  LightFieldFactors factors = factor_light_field(lf, options, times);
  if (release_samples)
    for (TriangleTexture& t : lf.textures) std::vector<float>().swap(t.samples);
  Bundle b = tile_light_field(lf, in, factors, options, times);
  if (factors_out) *factors_out = std::move(factors);
  return b;
}

ProcessResult process(const std::string& input, const fs::path& capture_dir, const fs::path& out,
                      const ProcessOptions& options) {
  // Everything that can be refused is refused before any work: the output folder here, the
  // case and every one of its cameras in read_input (capture() checks them first).
  check_bundle_folder(out);
  if (!is_case_file(input) && !options.capture_case.empty()) read_case(options.capture_case);
  const fs::path out_abs = fs::absolute(out).lexically_normal();
  const fs::path cap_abs = fs::absolute(capture_dir).lexically_normal();
  const fs::path rel = cap_abs.lexically_relative(out_abs);
  if (!rel.empty() && *rel.begin() != ".." && rel != fs::path(kBundleCaptureFolder) &&
      rel != fs::path(kBundleCaptureFolder) / "")
    throw std::runtime_error("capture folder " + capture_dir.string() + " lies inside the bundle folder " +
                             out.string() + ", which is replaced whole: use " +
                             (out / kBundleCaptureFolder).string() + " or a folder outside it");
  ProcessResult r;
  PipelineInput in = read_input(input, capture_dir, options.resample.threads, options.resample.progress, &r.times);
  split_input_creases(in, options.crease_angle_deg);  // the photographs are of the mesh as read
  {
    std::optional<Visibility> vis = split_input_ring_views(in, options.resample, options.ring_share, &r.times);
    // Scoped: the light field's layout and the factors are freed before the writing.
    ResampledFactors rf = resample_and_factor(in, options, &r.times, kStreamChunkSampleBytes, vis ? &*vis : nullptr);
    vis.reset();
    // The surface factors (rows x K floats per owner and channel: about 95 MB on the bunny)
    // are freed before the view atlases are made, which lowers the run's peak memory, the end
    // of the tiling ("Memory" in ref/pipeline/README.md).
    auto free_surface_factors = [&rf] {
      for (OwnerFactors& of : rf.factors.owners)
        for (Eigen::MatrixXf& s : of.surface) Eigen::MatrixXf().swap(s);
      release_free_memory();  // they lie in the heap, between blocks still in use
    };
    r.bundle = tile_light_field_with(rf.lf, in, rf.factors, options, &r.times, free_surface_factors);
  }
  release_free_memory();
  const auto t0 = Clock::now();
  write_processed_bundle(r.bundle, out, options.float_atlases, std::max(1, options.resample.threads),
                         options.compress.full_manifest);
  r.times.write_s = since(t0);
  return r;
}

std::string bundle_model_text(const Bundle& b) {
  const std::string owner = b.slots == 1 ? " per triangle" : " per vertex";
  const int owners = static_cast<int>(b.frames.size());
  int kmin = b.rank, kmax = 0, nmin = b.view_resolution, nmax = 0;
  double ksum = 0;
  int modelled = 0;
  for (int o = 0; o < owners; ++o) {
    const int k = b.owner_rank(o);
    if (k == 0) continue;  // seen by no view: nothing stored
    ++modelled;
    ksum += k;
    kmin = std::min(kmin, k);
    kmax = std::max(kmax, k);
    nmin = std::min(nmin, b.owner_view_resolution(o));
    nmax = std::max(nmax, b.owner_view_resolution(o));
  }
  if (modelled == 0) kmin = kmax = b.rank, nmin = nmax = b.view_resolution;
  std::string s = b.method;
  char buf[96];
  if (!b.adaptive() || (kmin == kmax && b.rank_target.empty())) {
    s += " K=" + std::to_string(b.adaptive() ? kmax : b.rank);
  } else {
    s += " K=" + (kmin == kmax ? std::to_string(kmax) : std::to_string(kmin) + ".." + std::to_string(kmax)) + owner;
    std::snprintf(buf, sizeof buf, " (mean %.2f", modelled ? ksum / modelled : 0.0);
    s += buf;
    if (!b.rank_target.empty()) s += ", target " + b.rank_target;
    s += ")";
  }
  s += ", view maps " + view_resolution_label(nmin);
  if (nmin != nmax) s += " to " + view_resolution_label(nmax) + owner;
  return s;
}

nlohmann::json stage_times_json(const StageTimes& t) {
  return {{"capture_s", t.capture_s}, {"load_s", t.load_s},     {"visibility_s", t.visibility_s},
          {"resample_s", t.resample_s}, {"factor_s", t.factor_s}, {"tile_s", t.tile_s},
          {"write_s", t.write_s},     {"total_s", t.total()}};
}

}  // namespace lfm
