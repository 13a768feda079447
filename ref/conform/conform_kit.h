// The conformance kit (`lfm conform export`): everything an outside renderer needs to be
// checked against this one, for every golden case and camera, in one folder that needs no
// other file of this project to be used:
//   KIT/README.md                      what the kit is, its layout, how to use it (kKitReadme)
//   KIT/SPEC.md                        the renderer's spec (ref/conform/SPEC.md)
//   KIT/manifest.json                  the tests (`CASE/CAMERA`), their files and tolerances
//   KIT/SHA256SUMS                     SHA-256 of every other file ("sha256sum -c" format)
//   KIT/cases/CASE/bundle/             the case's bundle (bundle.h), without float atlases; its
//                                      manifest's `cameras` hold every camera of the kit
//   KIT/cases/CASE/cameras.json        every camera of the case with its full parameters
//   KIT/expected/PROFILE/CASE/CAMERA.png   our rasterizer under PROFILE (exact, llvmpipe,
//                                      softpipe); expected/exact/ is golden/ byte for byte
// and, written by others:
//   KIT/actual/CASE/CAMERA.png         the implementation under test (any format OpenImageIO
//                                      reads: CAMERA.png first, else the one file CAMERA.*)
//   KIT/actual/implementation.json     optional: what the implementation declares of itself
//                                      (`subpixel_bits`: its GL_SUBPIXEL_BITS; `lfm conform
//                                      run` writes its run report here)
//   KIT/results/                       `lfm conform check`'s diff images and reports
// The tests are golden/'s (golden/golden.h golden_cameras): per case its render cameras, rig
// cameras 0 and count/2 (view_NNNN), and held_out for a case without render cameras. Every
// case is processed once (process_golden_case) and rendered under each profile from that one
// bundle. Deterministic: two exports of the same source are identical byte for byte (no time
// stamps, PNGs through the same encoder, JSON written with sorted keys).
#pragma once

#include "ref/render/render.h"
#include "ref/golden/golden.h"

#include "ref/base/version.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

inline constexpr const char* kKitFormat = "lfm-conformance-kit";
inline constexpr int kKitVersion = 1;
// The lfm release that writes kits (kLfmVersion, ref/base/version.h) is recorded in every kit
// (`lfm_version`) and every run report (ACTUAL/implementation.json).
// ACTUAL/implementation.json as conform run writes it: {"format": kKitActualFormat, "version":
// kKitVersion, "lfm_version", ...}; check refuses an actual folder of another version.
inline constexpr const char* kKitActualFormat = "lfm-conformance-actual";
inline constexpr const char* kKitManifestFile = "manifest.json";
inline constexpr const char* kKitReadmeFile = "README.md";
inline constexpr const char* kKitSpecFile = "SPEC.md";
inline constexpr const char* kKitChecksumFile = "SHA256SUMS";
inline constexpr const char* kKitCamerasFile = "cameras.json";
inline constexpr const char* kKitActualDir = "actual";    // the implementation under test's images
inline constexpr const char* kKitResultsDir = "results";  // lfm conform check's output
// ACTUAL/implementation.json: the implementation's declaration and run report (a JSON object;
// conform check reads only `subpixel_bits`, an integer of at least render.h kMinSubpixelBits).
inline constexpr const char* kKitImplementationFile = "implementation.json";

// The subpixel precision ACTUAL/implementation.json declares, or nullopt when there is no such
// file or it declares none. Throws std::runtime_error naming the file when it is not a JSON
// object or `subpixel_bits` is not an integer of at least kMinSubpixelBits.
std::optional<int> declared_subpixel_bits(const std::filesystem::path& actual_dir);
// Throws std::runtime_error saying what to do when ACTUAL/implementation.json was written by a
// conform run of another kit version (an outside renderer's own file without `format` is its
// declaration and is not versioned).
void check_actual_version(const std::filesystem::path& actual_dir);

// The profiles expected images exist for, in this order; the first is the default:
// exact (RGBA8, the spec), llvmpipe, softpipe (those Mesa drivers), wide (a half-float colour
// buffer with float filtering: raster/profile.h profile_wide).
const std::vector<std::string>& kit_profiles();
// Whether a kit profile's rule is the tolerance any correct implementation must meet (exact,
// wide) rather than identical bytes (the Mesa drivers' profiles).
bool kit_rule_is_auto(std::string_view profile);
// kit_profiles() as "exact, llvmpipe, softpipe or wide", for messages.
std::string kit_profiles_text();

// The kit's README (layout and use) and the renderer's specification: the bytes of
// ref/conform/KIT_README.md and ref/conform/SPEC.md, compiled in (ref/embed_texts.cmake).
extern const std::string_view kKitReadme;
extern const std::string_view kRendererSpec;

struct KitTest {
  std::string name;       // "CASE/CAMERA"
  std::string case_name;  // CASE
  std::string camera;     // CAMERA: a camera of the case's bundle (bundle_camera)
  GoldenCameraKind kind = GoldenCameraKind::render;
  int width = 0, height = 0;
  int term_passes = 0;    // term passes of the plan: every covered pixel is drawn by all of them
  std::string bundle;     // folder, relative to the kit ("cases/CASE/bundle")
  std::map<std::string, std::string> expected;  // profile -> image, relative to the kit
};

struct Kit {
  std::filesystem::path dir;
  nlohmann::json manifest;
  std::vector<KitTest> tests;  // manifest order: cases by name, cameras in golden order
};

// Reads KIT/manifest.json; throws std::runtime_error naming the file and the field when it is
// not a kit of this version (saying which lfm made it and what to do) or a test's files are
// missing. The one reader of a kit manifest (the fuzz target calls it).
Kit read_kit(const std::filesystem::path& dir);

// The tests named by `filter`: comma-separated case names (every test of the case) or test
// names (CASE/CAMERA); empty: all. Kit order. Throws naming an unknown entry and listing them.
std::vector<const KitTest*> select_tests(const Kit& kit, std::string_view filter);

// Where the implementation under test's image of a test is: ACTUAL/CASE/CAMERA.png if it
// exists, else the one regular file ACTUAL/CASE/CAMERA.<ext>; empty when there is none.
// Throws std::runtime_error when several CAMERA.* files exist and none is .png.
std::filesystem::path find_actual_image(const std::filesystem::path& actual_dir, const KitTest& t);

// The comparison rule of a test under `profile` as the manifest states it: mode ("auto" for
// exact and wide, "exact" for the Mesa profiles), thresholds, position deviation, and why.
nlohmann::json kit_tolerance_json(std::string_view profile, int term_passes);

// A camera's full parameters as cameras.json holds them: the pinhole (name, width, height, fx,
// fy, cx, cy, skew, rotation row-major, translation: bundle.h conventions), its position,
// axes, fields of view, viewport, the renderer's near/far (render.h depth_range) and the GL
// matrices (column-major) that reproduce the clip-space formula.
nlohmann::json kit_camera_json(const std::string& name, GoldenCameraKind kind, const CameraView& v,
                               const Mesh& mesh);

// The clip-space formula of render.h as GL matrices, clip = projection * modelview * (X, 1):
// modelview = [R t] (calibration.h camera space: x right, y down, z forward), projection folds
// in the pixel-centre shift, GL's y-up window and the near/far range.
struct KitGlMatrices {
  Eigen::Matrix4d modelview, projection;
};
KitGlMatrices kit_gl_matrices(const CameraView& v, const DepthRange& range);

struct KitExportOptions {
  int threads = 1;        // every stage; the files do not depend on it
  bool progress = false;  // per-case lines (and the stages' progress) on stderr
};

struct KitExportCase {
  std::string name;
  std::size_t tests = 0;
  double process_s = 0, render_s = 0;
};

struct KitExportResult {
  std::vector<KitExportCase> cases;
  std::size_t tests = 0, files = 0;
  std::uintmax_t bytes = 0;
};

// Processes and renders `cases` into the kit folder `out`, built beside it under a temporary
// name and then put in its place whole. An existing `out` must be a kit (it has a manifest of
// kKitFormat; its actual/ and results/ go with it) or an empty folder, else nothing is touched
// and std::runtime_error says why.
KitExportResult export_kit(const std::vector<GoldenCase>& cases, const std::filesystem::path& out,
                           const KitExportOptions& options);

}  // namespace lfm
