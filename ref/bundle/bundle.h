// The bundle: what `lfm process` produces and every renderer loads (ours, `lfm render`, and any
// GPU implementation). A folder:
//   BUNDLE/manifest.json             everything but the texels (format: ref/bundle/README.md "Bundle format")
//   BUNDLE/surface_T_S.png           term T's surface atlas, sign part S (pos | neg), RGB8
//   BUNDLE/view_T_S.png              term T's view-map atlas, sign part S, RGB8
//   BUNDLE/surface_T_S.ktx, view_T_S.ktx   the same, BC1 blocks in KTX 1 files, in a compressed
//                                    bundle (version 3; ref/bundle/compress.h) instead of the PNGs
//   BUNDLE/float/surface_T_S.exr     the same atlases before quantization (float RGB), for
//   BUNDLE/float/view_T_S.exr        `lfm render --float`; absent with --no-float-atlases
// Atlas texel (x, y) is pixel (x, y) of the PNG counting rows from the top of the file; a GL
// renderer uploads the PNG rows in file order with glTexImage2D, so texel row y is at texture
// coordinate t = (y + 0.5) / height. Every file is written to a temporary name and renamed;
// manifest.json is written last, so a folder with a manifest is complete.
//
// The data model (ref/bundle/tiling.h says how the numbers are made):
//  - owners: the matrices of the decomposition, one per vertex (vertex-centred) or per
//    triangle (triangle-centred); each has a frame (x, y, z axes, world space) and a view-map
//    tile of (N + 2) x (N + 2) texels in every view atlas.
//  - slots: each triangle is drawn once per slot: 3 slots (its corners' vertices, in corner
//    order) when vertex-centred, 1 (itself) when triangle-centred. Slot j of triangle t has a
//    block of (S + 2) x (S + 2) texels in every surface atlas, at the same place in every
//    term's atlases.
//  - terms: K terms; term k's passes multiply a surface atlas by a view atlas (MODULATE) with
//    the term's RGB_SCALE.
//  - passes: the ordered pass plan (render.h builds a draw list from it).
//  - adaptive rank (version 2): owner o has its own rank k_o <= K (owner_ranks). Term k then
//    holds only the owners with k_o > k, and pass (term k, slot j) draws only the triangles
//    whose slot-j owner has k_o > k (pass_triangles). Layouts are sorted by rank, highest
//    first, so the owners of term k are a prefix of term 0's: every term keeps the same
//    texel positions, and term k's atlases are term 0's cut below the last row it uses
//    (BundleTerm sizes). An owner of rank 0 has no view tile and its slots no surface block
//    (-1, -1). A fixed-rank bundle (owner_ranks empty) is version 1, unchanged.
//  - view resolution per owner (version 2, `--view-res auto`): owner o's map has its own N_o
//    (owner_view_resolutions) and a tile of (N_o + 2)^2 texels. A bundle with per-owner
//    resolutions is version 2 (owner_ranks filled) unless every owner has the same N and K
//    terms: then it is the version-1 bundle of that N. In version 2 an owner's rank is at
//    most its map's cell count: 0 for an owner without views (it stores nothing), at most 1
//    for a one-cell map.
#pragma once

#include "raster/atomic_file.h"
#include "raster/draw_list.h"
#include "ref/scene/calibration.h"
#include "ref/scene/mesh.h"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// Version 1: one rank and one view resolution for every owner. Version 2: per-owner modelling
// (owner_ranks and owner_view_resolutions, per-term atlas sizes, passes over triangle subsets). lfm writes 1 for a fixed-rank bundle, so that a reader
// of version 1 keeps reading every fixed-rank bundle, and reads both.
inline constexpr int kBundleVersionFixed = 1;
inline constexpr int kBundleVersionAdaptive = 2;
// Version 3: compressed atlases (BundleCompression, ref/bundle/compress.h): a reader that knows
// only versions 1 and 2 refuses it by its version instead of misreading its atlas files. It
// carries version 2's per-owner fields when owners.ranks is present.
inline constexpr int kBundleVersionCompressed = 3;
inline constexpr const char* kBundleManifest = "manifest.json";

enum class Sign : std::uint8_t { pos = 0, neg = 1 };
std::string_view to_string(Sign s);  // "pos", "neg"

// How an atlas is stored (ref/bundle/compress.h): a PNG; BC1 blocks in a KTX 1 file
// (GL_COMPRESSED_RGB_S3TC_DXT1_EXT, the sizes multiples of 4); VQ indices and codebook
// (ref/bundle/vq.h, a .vq file); VQ indices into a codebook of BC1 blocks (.vqbc1); or the
// data texels range-coded by the layout (ref/bundle/pack.h, a .lfmp file).
enum class AtlasFormat : std::uint8_t { png, bc1, vq, vq_bc1, pack };

struct Atlas {
  std::string file;  // relative to the bundle ("surface_0_pos.png"); empty: the part is absent
  int width = 0, height = 0;
  // width * height * 3, row 0 = atlas row 0 (file top row). For a BC1 atlas: the blocks
  // decoded by the EXT_texture_compression_s3tc formula (raster/bc1.h), so that every texel
  // consumer (eval, explain, render --float's bilinear) sees what a renderer samples.
  std::vector<std::uint8_t> rgb;
  std::vector<float> values;      // the same layout before quantization; may be empty
  AtlasFormat format = AtlasFormat::png;
  // BC1 and VQ+BC1: (width / 4) * (height / 4) blocks of 8 bytes, block rows in atlas row
  // order (raster/draw_list.h TextureFormat::bc1), what a renderer uploads with
  // glCompressedTexImage2D.
  std::vector<std::uint8_t> bc1;
  // VQ, VQ+BC1 and pack: the file's bytes (compress.h), written as they are; quant: its PNG
  // file.
  std::string stored;
  bool present() const { return width > 0; }
};

// A bundle's compression, as the manifest records it ("compression", ref/bundle/README.md).
struct BundleCompression {
  std::string mode;            // "" (none), "bc1", "vq", "vq+bc1", "quant" or "pack"
  std::string encoder;         // "libsquish"
  std::string encoder_version; // "1.15"
  std::vector<std::string> encoder_flags;  // squish's flag names ("kDxt1", ...)
  std::array<double, 3> metric{1, 1, 1};   // squish's colour metric (per-channel error weights)
  // VQ (ref/bundle/vq.h VqOptions): block side, codebook size, Lloyd iterations, training
  // vectors, seed; 0 when the mode has no VQ.
  int vq_block = 0, vq_codebook_size = 0, vq_iterations = 0, vq_training_vectors = 0;
  std::uint64_t vq_seed = 0;
  // quant and pack (compress.h): the steps of the terms, the last repeating; empty otherwise.
  std::vector<int> quant_steps;
  bool active() const { return !mode.empty(); }
};

struct BundleTerm {
  int rgb_scale = 1;                  // 1, 2 or 4 (ARB_texture_env_combine RGB_SCALE)
  std::array<Atlas, 2> surface, view; // [Sign]
  // The size of this term's surface and view atlases (both sign parts): the bundle's atlas
  // sizes for a fixed rank; for an adaptive rank the same width, cut below the last row of
  // the owners that have this term ({w, 0}: no owner has it).
  std::array<int, 2> surface_size{0, 0}, view_size{0, 0};
};

// One pass of the plan. kind depth: the depth pre-pass (draws every triangle with a black
// 1x1 texture, no blending, depth LESS with writes). kind term: term `term`, slot `slot`,
// surface part surface_sign times view part view_sign, blended with `blend`, depth EQUAL.
struct BundlePass {
  enum class Kind : std::uint8_t { depth, term };
  Kind kind = Kind::term;
  int term = 0, slot = 0;
  Sign surface_sign = Sign::pos, view_sign = Sign::pos;
  raster::Blend blend = raster::Blend::add;
};

struct OwnerFrame {
  Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                  z = Eigen::Vector3d::UnitZ();
};

struct NamedCamera {
  std::string name;
  CameraView view;  // distortion-free pinhole (calibration.h conventions)
};

struct Bundle {
  std::string name;                 // the case's name
  std::string method;               // "svd", "nmf", "power"
  int rank = 0;                     // K
  std::string partition;            // "vertex-centred" | "triangle-centred"
  int slots = 3;                    // 3 (vertex-centred) or 1
  Mesh mesh;
  std::vector<OwnerFrame> frames;   // per owner
  int view_resolution = 0;          // N (version 2: the largest owner's)
  // Version 2: per owner, its view map's N (view_resampling.h: 8, 16, 32, or 1 for one view);
  // empty: every owner has view_resolution.
  std::vector<int> owner_view_resolutions;
  std::vector<std::array<int, 2>> view_tiles;  // per owner: texel origin of its (N+2)^2 tile
  int view_atlas_width = 0, view_atlas_height = 0;
  std::vector<int> sizes;           // size classes
  std::vector<int> triangle_size;   // per triangle: S
  // Per triangle and slot: texel (x, y) of the block's texel (0, 0), i.e. the origin of its
  // (S + 2)^2 block plus (1, 1).
  std::vector<std::array<std::array<int, 2>, 3>> surface_blocks;
  int surface_atlas_width = 0, surface_atlas_height = 0;
  std::vector<BundleTerm> terms;
  std::vector<BundlePass> passes;
  // Adaptive rank: per owner, its rank k_o in [0, rank]; empty: every owner has `rank`.
  std::vector<int> owner_ranks;
  std::string rank_target;          // how they were chosen ("psnr=40", "error=0.02"), or ""
  bool adaptive() const { return !owner_ranks.empty(); }
  int owner_rank(int owner) const { return owner_ranks.empty() ? rank : owner_ranks[owner]; }
  int owner_view_resolution(int owner) const {
    return owner_view_resolutions.empty() ? view_resolution : owner_view_resolutions[owner];
  }
  // Term k's atlas sizes (the bundle's unless adaptive; hand-made fixed bundles may leave
  // BundleTerm's sizes unset).
  std::array<int, 2> surface_size(int k) const {
    return adaptive() ? terms[k].surface_size : std::array<int, 2>{surface_atlas_width, surface_atlas_height};
  }
  std::array<int, 2> view_size(int k) const {
    return adaptive() ? terms[k].view_size : std::array<int, 2>{view_atlas_width, view_atlas_height};
  }
  // The owner drawn by slot j of triangle t.
  int slot_owner(int t, int j) const { return slots == 3 ? mesh.triangles[t][j] : t; }
  BundleCompression compression;    // version 3: how the atlases are stored
  std::array<std::uint8_t, 3> background{0, 0, 0};  // clear colour
  std::vector<NamedCamera> cameras;                  // the case's render cameras
  // Statistics written to the manifest (informational).
  double factor_rel_error = 0;      // light-field relative error of the float factors
  int clamped_values = 0;           // factor values clipped to [0, 1] (term max product > 4)
  int clamped_extrapolated = 0;     // hypotenuse-extrapolated texels clipped (tiling.h)
};

// The folder `lfm process` captures a case into by default (pipeline.h default_capture_dir):
// not part of the bundle, and kept when the bundle is rewritten.
inline constexpr const char* kBundleCaptureFolder = "capture";

// Writes BUNDLE as described above. The new bundle is built in a temporary folder beside
// `dir` and swapped in whole (raster/atomic_file.h Temporary), so `dir` holds the old bundle
// or the new one, never a mix: nothing of an old bundle (atlases of terms the new one does not
// have, float/) survives, except its capture/ folder, which moves into the new one.
// float_atlases: also write float/*.exr. Throws, touching nothing, when `dir` holds files that
// are not a bundle's (check_bundle_folder). The atlas files are written `threads` at a time
// (raster/parallel.h); the files do not depend on it.
void write_bundle(const Bundle& b, const std::filesystem::path& dir, bool float_atlases,
                  int threads = 1);
// The output rule of a bundle folder (raster/atomic_file.h): recognised by its content, so a
// bundle holds no marker: a folder holding anything but manifest.json, surface_*/view_*
// atlases, float/, capture/ and lfm temporaries (*.tmp.*), or a symbolic link, is not a bundle.
const OutputFolderRule& bundle_folder_rule();
// Throws std::runtime_error naming the entry when `dir` exists and is not replaceable by
// write_bundle (bundle_folder_rule: not a folder, the current folder or one above it, not a
// bundle), else locks it for the rest of the process (a second run into it refuses).
void check_bundle_folder(const std::filesystem::path& dir);
// Reads a bundle, validating every count, index and reference; throws std::runtime_error
// naming the file and the field. load_float: read float/*.exr too (throws if absent).
// load_texels false: atlases get their file names and sizes but no texels (the files must
// exist; they are not decoded), for users of the geometry and the plan only (verify's map).
Bundle read_bundle(const std::filesystem::path& dir, bool load_float = false, bool load_texels = true);

// What `lfm process --json` and `lfm bench process` report of a bundle: {"name", "method",
// "rank", "partition", "triangles", "owners", "surface_atlas", "view_atlas", "passes",
// "term_passes", "rgb_scales", "factor_rel_error", "clamped_values", "clamped_extrapolated"}.
nlohmann::json bundle_summary_json(const Bundle& b);
// The number of term passes of the plan (every pass but the depth pre-pass).
int term_pass_count(const Bundle& b);

// Bytes of a bundle folder on disk by kind (its PNG atlases and manifest; float/ and capture/
// are not the bundle a renderer loads, so they are not counted).
struct BundleBytes {
  long long total = 0, surface = 0, view = 0, manifest = 0;
};
BundleBytes bundle_bytes(const std::filesystem::path& dir);

// The triangles pass (term, slot) draws, ascending: those whose slot owner has a rank above
// `term` (every triangle when the rank is fixed).
std::vector<std::uint32_t> pass_triangles(const Bundle& b, int term, int slot);
// Fragments are drawn per triangle: the sum over term passes of pass_triangles' sizes.
long long term_pass_triangles(const Bundle& b);

// Bundle camera by name; throws listing the names.
const CameraView& bundle_camera(const Bundle& b, const std::string& name);

}  // namespace lfm
