// Golden images (`lfm golden`): every case of cases/ processed with the pipeline defaults
// (process.h: svd, K = 3, view resolution 16) and rendered under the `exact` profile, with
// SHA-256 checksums, so that a renderer (ours after a change, or a GPU implementation) can be
// checked against fixed bytes. A golden folder:
//   DIR/README.md           what the images are and how to regenerate them (kGoldenReadme)
//   DIR/SHA256SUMS          "<64 hex>  CASE/CAMERA.png" per image, sorted by path, LF line ends
//                           (the format `sha256sum -c` reads)
//   DIR/CASE/CAMERA.png     RGB8, CASE = the case file's name without .json
// Cameras of a case (golden_cameras): every render camera of the case, then rig cameras 0 and
// count/2 (views the capture used; named view_NNNN as in the capture), and, when the case has
// no render cameras, one held-out camera ("held_out", rule below), so that every case has at
// least one view the factorization never saw.
//
// Determinism: the images depend only on the case files, the meshes and this program's
// arithmetic (IEEE-754 double and float, no FMA contraction): not on thread count, the order
// cases are processed in, or the build type. The PNG bytes also depend on the PNG encoder
// (libpng and zlib through OpenImageIO, deflate level 3): compare_golden says whether two
// files that differ hold different pixels or only a different encoding.
#pragma once

#include "ref/bundle/bundle.h"
#include "ref/scene/case.h"

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// The pipeline settings of the golden images (ProcessOptions defaults, spelled out so that a
// change of the defaults does not silently change the images).
inline constexpr const char* kGoldenMethod = "svd";
inline constexpr int kGoldenRank = 3;
inline constexpr const char* kGoldenChecksumFile = "SHA256SUMS";
inline constexpr const char* kGoldenReadmeFile = "README.md";
inline constexpr const char* kGoldenHeldOutName = "held_out";
// Held-out camera rule (cases without render cameras): it looks at the rig's target from the
// bisector of the directions of rig cameras 0 and count/2, at the mean of their distances,
// with the rig's up, field of view and size. It must lie at least this angle away from every
// rig camera's direction, or the case is refused (add a render camera to it): 2 degrees is
// well above double rounding and below the spacing of any rig we capture (300 cameras on a
// sphere are about 12 degrees apart).
inline constexpr double kHeldOutMinAngleDeg = 2.0;

// The README written into every golden folder: the bytes of golden/README.md, compiled in
// (ref/embed_texts.cmake).
extern const std::string_view kGoldenReadme;

// SHA-256 (OpenSSL's libcrypto) as 64 lowercase hex digits.
std::string sha256_hex(std::span<const std::uint8_t> bytes);
std::string sha256_hex(std::string_view bytes);
// Of a whole file; throws std::runtime_error naming the file when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

struct GoldenCase {
  std::string name;             // the case file's name without .json (the golden subfolder)
  std::filesystem::path file;   // the case file
};
// Every *.json in `cases_dir`, sorted by name. Throws when the folder is missing or holds none.
std::vector<GoldenCase> list_cases(const std::filesystem::path& cases_dir);
// The cases named in `names` (comma separated case names, as list_cases names them), sorted by
// name, duplicates removed; empty `names`: all. Throws naming an unknown case and listing them.
std::vector<GoldenCase> select_cases(const std::vector<GoldenCase>& all, std::string_view names);

enum class GoldenCameraKind : std::uint8_t { render, rig, held_out };
std::string_view to_string(GoldenCameraKind k);  // "render", "rig", "held_out"

struct GoldenCamera {
  std::string name;  // file name without .png
  GoldenCameraKind kind = GoldenCameraKind::render;
  int rig_index = -1;  // kind rig: the capture's camera index
};
// The cameras of a case's golden images (order: render cameras as listed, rig 0, rig
// count/2, held-out), each with its view. `mesh` is the mesh as captured (the rig's default
// target is its bounding-box centre). Throws naming the case file when a render camera's name
// cannot be a file name ([A-Za-z0-9_-], optionally '.', not starting with '.'; not view_NNNN
// or held_out) or when the held-out rule fails.
std::vector<std::pair<GoldenCamera, CameraView>> golden_cameras(const Case& c, const Mesh& mesh);

struct GoldenOptions {
  int threads = 1;        // every stage; the images do not depend on it
  bool progress = false;  // per-case lines (and the stages' progress) on stderr
};

// One case processed as the golden images are (capture into a temporary folder, removed
// afterwards; resample; svd K = 3 without float atlases), with the case it was read from.
// `lfm golden` and `lfm conform export` (conform/conform_kit.h) both start here.
struct GoldenBundle {
  Bundle bundle;
  Case scene_case;
  double process_s = 0;
};
GoldenBundle process_golden_case(const GoldenCase& gc, const GoldenOptions& options);

struct GoldenImage {
  std::string file;  // "CASE/CAMERA.png"
  GoldenCamera camera;
  int width = 0, height = 0;
  std::string sha256;
  std::uintmax_t bytes = 0;
};
struct GoldenCaseResult {
  std::string name;
  double process_s = 0, render_s = 0;
  std::vector<GoldenImage> images;
};
struct GoldenResult {
  std::vector<GoldenCaseResult> cases;
  std::size_t files = 0;          // images in DIR's SHA256SUMS (kept cases included)
  std::uintmax_t bytes = 0;       // size of everything in DIR
  std::vector<std::string> kept;  // case folders of DIR kept from before (not regenerated)
};

// Processes and renders `cases` into `dir`. The folder is built beside `dir` under a
// temporary name and then put in place of `dir`, so `dir` is never half-written. When `dir`
// already exists it must be a golden folder (only README.md, SHA256SUMS and subfolders of
// .png files) or empty, else nothing is touched and std::runtime_error says why; its case
// folders that are not in `cases` are kept (so `--cases cube` regenerates the cube alone),
// and SHA256SUMS covers every image of the new folder. Each case is captured into a temporary
// folder under the system's temporary directory, removed once the light field is loaded.
GoldenResult generate_golden(const std::vector<GoldenCase>& cases, const std::filesystem::path& dir,
                             const GoldenOptions& options);

// The text of DIR/SHA256SUMS for the .png files under `dir` (one level of case folders).
std::string golden_checksums(const std::filesystem::path& dir);

enum class GoldenDifferenceKind : std::uint8_t {
  differs,   // in both folders, other bytes
  missing,   // produced by the regeneration, absent from the golden folder
  extra,     // in the golden folder, not produced by the regeneration
  checksum   // SHA256SUMS of the golden folder disagrees with its own files
};
std::string_view to_string(GoldenDifferenceKind k);  // "differs", "missing", ...

struct GoldenDifference {
  std::string path;  // relative to the folders ("cube/corner.png", "SHA256SUMS")
  GoldenDifferenceKind kind = GoldenDifferenceKind::differs;
  std::string detail;  // e.g. "37 of 4096 pixels differ (max 2)"
};

// Compares a freshly generated folder (`expected`) with a golden folder (`actual`) byte for
// byte, file by file (README.md, SHA256SUMS and every file under the case folders; anything
// in `actual` not in `expected` is extra), and checks `actual`'s SHA256SUMS against
// `actual`'s files. `only_cases` non-empty: only those case folders and their SHA256SUMS
// lines are compared (the rest of `actual` is ignored). Sorted by path, then kind.
// Throws when either folder does not exist.
std::vector<GoldenDifference> compare_golden(const std::filesystem::path& expected,
                                             const std::filesystem::path& actual,
                                             const std::vector<std::string>& only_cases = {});

// `lfm golden --check`: regenerates `cases` into a temporary folder (removed afterwards, also
// on failure) and compares it with the golden folder `golden` (compare_golden; only_selected:
// only these cases' folders). Throws naming `golden` when it is not a folder.
struct GoldenCheck {
  GoldenResult regenerated;
  std::vector<GoldenDifference> differences;  // empty: identical
};
GoldenCheck check_golden(const std::vector<GoldenCase>& cases, const std::filesystem::path& golden,
                         bool only_selected, const GoldenOptions& options);

// The per-case part of `lfm golden --json`: [{"name", "process_s", "render_s", "images":
// [{"file", "camera", "kind", "width", "height", "bytes", "sha256"}]}].
nlohmann::json golden_cases_json(const GoldenResult& result);
// GoldenDifference list as JSON: [{"path", "kind", "detail"}].
nlohmann::json golden_differences_json(const std::vector<GoldenDifference>& differences);

}  // namespace lfm
