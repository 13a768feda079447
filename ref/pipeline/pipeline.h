// The pipeline's spine: one function per stage of the original programs, in data-flow order,
// and the one struct (PipelineInput) that carries what later stages need. `lfm process`,
// `resample`, `eval`, `golden`, `demo` and the benchmarks all run the pipeline through these
// functions, so the order of the stages, the "capture the case first" rule and the pipeline's
// defaults exist once:
//
//   read_input          [capture (a case only)], ParseSDF, GenVerInfo, ReadCalibFile
//   resample_input      CalcVisibility, ResampleLF
//   factor_light_field  CalcDecomp: every vertex (or triangle) matrix factorized
//   tile_light_field    TileToImage: atlases, the pass plan, the case's cameras
//   process             all of the above, then write_bundle
//
// Every stage's result stays available, so `lfm eval` and the benchmarks can factorize one
// resampled light field with several methods without resampling again, and a test can stop
// between any two stages.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/ring_split.h"
#include "ref/resampling/visibility.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace lfm {

// Method and rank of `lfm process` (and of every command that makes one bundle of a case:
// adapt's fixed bundle, demo, bench render) unless --method / --rank say otherwise: on the
// bunny K = 3 is where the PSNR flattens (ref/studies/ACCURACY.md). ProcessOptions itself
// keeps the stage's FactorOptions (rank 1), which its callers set.
inline constexpr const char* kProcessMethod = "svd";
inline constexpr int kProcessRank = 3;
// NMF stopping rule inside the pipeline (lfm process, eval, golden), unless --tol / --max-iter
// say otherwise: the atlases are 8-bit, so a factorization converged to a relative error
// decrease of 1e-6 (factorization.h's default, for studying NMF itself) buys nothing visible.
// Measured on three bunny vertex matrices (~1200-2100 x 812, K = 3): at tol 1e-3 / 100 sweeps
// the light-field error is within 4% of itself at convergence (0.6165% vs 0.5934% on vertex
// 5) for 1/28 of the time.
inline constexpr double kProcessNmfTol = 1e-3;
inline constexpr int kProcessNmfMaxIter = 100;
// Fast-svd stopping rule inside the pipeline, unless --tol says otherwise: stop when the
// captured energy grows by less than 1e-4 of the tail energy in the block (factorization's
// default 1e-10 is for studying the solver). The energy missed is then below 1e-4 of the
// optimal error^2. Measured on every 30th bunny vertex matrix (K = 3, N = 16): relative error
// 7e-10 above the Eckart-Young bound on average, 1.7e-7 at worst, with 2.25 power steps
// instead of 3.98 (the two-step minimum of factor_options.h still holds).
inline constexpr double kProcessSvdTol = 1e-4;
// Samples resampled per chunk of resample_and_factor (bytes of floats that no earlier chunk
// resampled): the bunny's 1.19 GB of samples in 10 chunks, so that the chunks' peak memory
// (a chunk's samples, the photographs, the view maps and the factors so far) stays below the
// tiling's. A chunk reads the photographs that see its triangles as bytes, with no copy, so
// more chunks cost little time (ref/pipeline/README.md "Memory").
inline constexpr std::size_t kStreamChunkSampleBytes = std::size_t{128} << 20;
// View-map resolution of the pipeline (lfm process, eval, golden) unless --view-res says
// otherwise: per vertex, the N its views can fill (kViewResolutionAuto, view_resampling.h).
// Measured (ref/studies/SWEEP.md): on the bunny's 300 cameras every
// map gets 32 (interior 37.75 against 37.34 dB at a fixed 16, highlights 28.30 against 27.36,
// for 24% more bytes), on a 60-camera capture 16 (the same PSNR as 32 for 17% fewer bytes):
// the knee of a sweep over N, without the sweep. Until 2026-12-22 the default was a fixed 16,
// chosen on an all-pixel figure; `--view-res 16` gives those bundles.
inline constexpr int kProcessViewResolution = kViewResolutionAuto;
// View interpolation of the pipeline unless --view-interp says otherwise (view_resampling.h):
// the quadratic MLS fit inside each map's hull. Measured on the bunny (ref/studies/ACCURACY.md: `lfm eval cases/bunny.json --methods svd --ranks 1,3 --no-seams
// --budget --view-interp delaunay|mls`), svd K = 3: interior 38.99 against 37.75 dB,
// highlights 31.83 against 28.30, the unfactorized ceiling's highlights 37.47 against 30.36;
// `lfm bench process` 28.4 s against 25.7 s. Maps with fewer than kMlsNeighbours views keep
// the Delaunay blend, so of the golden cases only the bunny changed. Until 2026-12-22 the
// default was the paper's Delaunay blend; `--view-interp delaunay` gives those bundles.
inline constexpr ViewInterpolation kProcessViewInterpolation = ViewInterpolation::mls;

// The resampling options of the pipeline: the stage's own (resampling.h, which keep a fixed N
// and the Delaunay blend for studying the stage) with the pipeline's view resolution and
// interpolation. Every command that resamples (process, resample, eval, sweep, adapt, golden,
// demo, bench process and bench resample) starts from these, so that a setting left out means
// the same in each; only the teaching page (explain.h) and the model library (library.h)
// choose their own, each for the reason it states.
inline ResampleOptions pipeline_resample_options() {
  ResampleOptions r;
  r.view_resolution = kProcessViewResolution;
  r.view_interpolation = kProcessViewInterpolation;
  return r;
}

struct ProcessOptions {
  // Threads and progress are taken from here; the rest defaults to the pipeline's.
  ResampleOptions resample = pipeline_resample_options();
  factor::FactorOptions factor;  // method and rank; compute_bound is forced off (a dense SVD
                                 // of every matrix would cost more than the whole pipeline)
  RankTarget rank_target;        // adaptive rank per owner (factor_light_field.h); none: fixed
  bool float_atlases = true;     // keep float atlases (write_bundle writes them)
  // For a capture folder: a case file whose name, background and render cameras the bundle
  // carries (`lfm process CAPTURE --case CASE.json`), so that its held-out cameras can be
  // rendered by name. Ignored when the input is a case.
  std::string capture_case;
  // How the atlases are stored (ref/bundle/compress.h): mode "" PNG; "bc1" BC1 blocks in KTX
  // files, "vq" VQ codes, "vq+bc1" VQ indices into BC1 blocks (a version-3 bundle), with the
  // VQ options. tile_light_field applies it, so every command that makes a bundle through the
  // pipeline (process, golden, the kit, eval, sweep) compresses alike.
  CompressOptions compress;
  // The tiling's layout grain (TilingOptions::align): 1 packs tiles and blocks tight; 4 puts
  // each on whole BC1 blocks.
  int align = 1;
  // The partition's two splits, which `process` applies (the model library's defaults, not the
  // pipeline's: ref/studies/LIBRARY.md): vertices split along creases above this angle after
  // reading (split_input_creases; 0: none), then where their rings share fewer than this
  // fraction of their least-seen face's views (split_input_ring_views; 0: none).
  double crease_angle_deg = 0;
  double ring_share = 0;
};

// Seconds per stage; a stage that did not run stays 0.
struct StageTimes {
  double capture_s = 0, load_s = 0, visibility_s = 0, resample_s = 0, factor_s = 0,
         tile_s = 0, write_s = 0;
  double total() const {
    return capture_s + load_s + visibility_s + resample_s + factor_s + tile_s + write_s;
  }
};

// {"capture_s", "load_s", "visibility_s", "resample_s", "factor_s", "tile_s", "write_s",
// "total_s"}: `lfm process --json` (times) and `lfm bench process`.
nlohmann::json stage_times_json(const StageTimes& t);

// A case's photographs as its capture wrote them (8-bit, one per view), held from the capture
// until the resampling takes each one (and frees it): the capture's PNGs need not be decoded
// again. A view taken (or never kept) comes back empty and is read from its file instead, with
// the same values (kByteValueScale in ref/base/image_io.h).
class CapturedPhotographs {
 public:
  explicit CapturedPhotographs(std::vector<ImageU8> images) : images_(std::move(images)) {}
  ImageU8 take(int view);  // thread-safe; empty when taken already or out of range
  // Photograph `view` without taking it, for a resampling that reads each photograph more than
  // once (resample_and_factor): it stays owned here and valid until release(); null when not
  // held (taken, released or out of range).
  std::shared_ptr<const ImageU8> held(int view);
  void release();  // frees every photograph (thread-safe)
 private:
  std::mutex mutex_;
  std::vector<ImageU8> images_;
};

// What the stages after reading need, computed once per run.
struct PipelineInput {
  std::optional<Case> scene_case;    // set when the input was a case file
  std::filesystem::path capture_dir; // calibration.txt, the photographs and the mesh
  Mesh mesh;                         // ParseSDF
  VertexFrames frames;               // GenVerInfo: visibility, resampling and tiling use these
  Calibration calibration;           // ReadCalibFile
  // Set by read_input on a case: the capture's photographs for the first resample_input (a
  // copy of this input shares them; a later resampling reads the files).
  std::shared_ptr<CapturedPhotographs> photographs;
};

// True when `input` names a case file (*.json) rather than a capture folder.
bool is_case_file(const std::string& input);

// What a capture folder holds, as `lfm process --help`, `lfm resample --help` and the errors
// of read_capture say it: a real scanner's folder and `lfm capture`'s emulated one alike.
inline constexpr const char* kCaptureFolderText =
    "A capture folder holds calibration.txt (one record per photograph: its image file, relative "
    "to the folder, and the camera's intrinsics and pose), the photographs it names, and one "
    "mesh: mesh.obj, mesh.off or mesh.ply, or else the folder's only .obj, .off or .ply file. "
    "`lfm capture CASE.json --out DIR` makes an emulated one from a case.";
// The calibration file of a capture folder.
inline constexpr const char* kCaptureCalibration = "calibration.txt";
// The mesh file of a capture folder: mesh.obj, mesh.off or mesh.ply (exactly one of them), or
// else the folder's one file ending .obj, .off or .ply (any case). Throws std::runtime_error
// naming the folder, describing a capture folder (kCaptureFolderText), when there is none or
// more than one (listing them): a folder with two meshes has no meaning the pipeline can guess.
std::filesystem::path capture_mesh_file(const std::filesystem::path& capture_dir);

// The default folder a case is captured into when processed: OUT/capture.
std::filesystem::path default_capture_dir(const std::filesystem::path& out);

// Reads a capture folder (kCaptureFolderText; the scanner writes one, scanner/capture.h), or
// captures a case file into `capture_dir` (created) first: the only place where a case becomes
// photographs on the way into the pipeline. Throws naming the input when it is neither, and
// naming the file when a capture folder's calibration names a photograph it does not hold.
PipelineInput read_input(const std::string& input, const std::filesystem::path& capture_dir,
                         int threads, bool progress, StageTimes* times = nullptr);
// read_input's two branches: the emulated scanner on a case, and a capture folder read. With
// keep_photographs, the input holds the capture's photographs (PipelineInput::photographs),
// about 3 bytes per pixel and view until resample_input takes them: read_input keeps them.
PipelineInput capture_case(Case c, const std::filesystem::path& capture_dir, int threads,
                           bool progress, StageTimes* times = nullptr, bool keep_photographs = false);
PipelineInput read_capture(const std::filesystem::path& capture_dir, StageTimes* times = nullptr);
// A case's geometry without photographs: its mesh, frames and rig cameras (capture_dir stays
// empty), for stages that need no images (`lfm visibility CASE`).
PipelineInput case_geometry(const Case& c);
// A case file's geometry (case_geometry) or a capture folder (read_capture): `lfm visibility`.
PipelineInput read_geometry(const std::string& input);
// The input's mesh split along creases above `angle_deg` (split_creases, ref/scene/creases.h)
// and its frames made again (GenVerInfo), after any capture: the photographs stay those of the
// mesh as read, and only the partition changes (`lfm eval --crease-angle`, `lfm visibility
// --crease-angle`, lfm library). 0 leaves the input as it is.
void split_input_creases(PipelineInput& in, double angle_deg);
// CalcVisibility of the input's views (timed into times->visibility_s), then the input's mesh
// split where its rings share too few of those views (split_unshared_rings,
// ref/resampling/ring_split.h, fraction `share`) and its frames made again (GenVerInfo): the
// triangles are unchanged, so the visibility returned is the split mesh's too and goes to
// resample_input. `lfm eval --ring-split`, lfm library. A share of 0 or less leaves the input as
// it is and returns nothing (the resampling then computes the visibility itself).
std::optional<Visibility> split_input_ring_views(PipelineInput& in, const ResampleOptions& options, double share,
                                                 StageTimes* times = nullptr, RingSplitReport* report = nullptr);

// CalcVisibility and ResampleLF; photographs are taken from in.photographs or read from their
// files as they are needed. With `visibility` (split_input_ring_views'), that one is used
// instead of computing it again.
ResampledLightField resample_input(const PipelineInput& in, const ResampleOptions& options,
                                   StageTimes* times = nullptr, const Visibility* visibility = nullptr);

// CalcDecomp over every matrix with the pipeline's stopping rules (kProcessNmf*, kProcessSvdTol).
LightFieldFactors factor_light_field(const ResampledLightField& lf, const ProcessOptions& options,
                                     StageTimes* times = nullptr);

// resample_input and factor_light_field interleaved, so that the resampled samples are never
// all held (`lfm process`, `lfm bench process`): the owners are taken in chunks in
// breadth-first order over the mesh (owner_order in pipeline.cpp), each holding at most
// kStreamChunkSampleBytes of samples that no earlier chunk resampled; a chunk's triangles are
// resampled (ResampleTextures) just before its owners are factorized, and each triangle's
// samples are freed after the last chunk whose owners read them (FactorLightField's
// OwnerChunks), with the chunk's view-map cell blends. The result is the same, bit for bit, as resample_input then
// factor_light_field: every sample comes from its own view and texel, every owner is
// factorized by itself. With the input's photographs held in memory (a case), each chunk reads
// only the photographs that see its triangles, and they are released after the last chunk; a
// capture folder's photographs are files, so they are decoded once, in one chunk of every
// owner. The returned light field holds no samples and no cell blends (what tile_light_field
// needs). chunk_bytes
// other than the default is for the tests (tests/process_test.cpp: one owner per chunk).
struct ResampledFactors {
  ResampledLightField lf;
  LightFieldFactors factors;
};
// With `visibility` (split_input_ring_views'), that one is used instead of computing it again.
ResampledFactors resample_and_factor(const PipelineInput& in, const ProcessOptions& options,
                                     StageTimes* times = nullptr,
                                     std::size_t chunk_bytes = kStreamChunkSampleBytes,
                                     const Visibility* visibility = nullptr);

// TileToImage, named after the case, with its render cameras and background when the input
// was a case (or options.capture_case names one); a capture folder's bundle also carries the
// capture's cameras, named after their photographs ("view_0007" for images/view_0007.png;
// cameras with lens distortion are left out: bundle cameras are pinholes).
Bundle tile_light_field(const ResampledLightField& lf, const PipelineInput& in,
                        const LightFieldFactors& factors, const ProcessOptions& options,
                        StageTimes* times = nullptr);

// factor_light_field then tile_light_field. With release_samples, the resampled textures'
// samples are freed once factorized (the tiling needs only the light field's layout), which
// lowers the pipeline's peak memory.
Bundle bundle_light_field(ResampledLightField& lf, const PipelineInput& in,
                          const ProcessOptions& options, StageTimes* times = nullptr,
                          LightFieldFactors* factors_out = nullptr, bool release_samples = false);

// The whole pipeline (`lfm process`, `lfm bench process`): every stage, then write_bundle into
// `out`. The case, if any, is captured into `capture_dir`.
struct ProcessResult {
  Bundle bundle;
  StageTimes times;
};
ProcessResult process(const std::string& input, const std::filesystem::path& capture_dir,
                      const std::filesystem::path& out, const ProcessOptions& options);

// How a bundle models the light field, in words (`lfm process`'s summary line), for both
// bundle versions. Version 1: "svd K=3, view maps 16x16". Version 2 (per-owner ranks or view
// resolutions): the ranks' range and mean and the target that chose them, and the range of
// view-map resolutions: "svd K=1..3 per vertex (mean 2.25, target psnr=40), view maps 8x8 to
// 32x32 per vertex". Owners without views (rank 0, no map) are left out of the ranges.
std::string bundle_model_text(const Bundle& b);

}  // namespace lfm
