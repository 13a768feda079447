#include "ref/conform/conform_kit.h"

#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/bundle/bundle.h"
#include "ref/compare/verify.h"
#include "ref/scene/mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string>& kit_profiles() {
  static const std::vector<std::string> p = {"exact", "llvmpipe", "softpipe", "wide"};
  return p;
}

bool kit_rule_is_auto(std::string_view profile) { return profile == "exact" || profile == "wide"; }

std::string kit_profiles_text() {
  const auto& p = kit_profiles();
  std::string s;
  for (std::size_t i = 0; i < p.size(); ++i) s += (i == 0 ? "" : i + 1 == p.size() ? " or " : ", ") + p[i];
  return s;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

json vec3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// A 4x4 matrix as GL's glLoadMatrixd wants it: column-major, 16 numbers.
json column_major(const Eigen::Matrix4d& m) {
  json a = json::array();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) a.push_back(m(r, c));
  return a;
}

const char* kAutoWhy =
    "a correct implementation of the same fixed-function state rounds its bilinear lookups, "
    "products and blends differently from ours, by about one unit per pass with no common sign, "
    "so the differences add like a random walk: 1 + ceil(2 sqrt(term passes)) per channel, the "
    "mean absolute difference over counted pixels at most 1.0 (a shifted texture or coordinate "
    "moves whole regions by a few units), and a pixel whose centre lies within 1/64 pixel of a "
    "visible edge (another rasterizer may cover it the other way) may match a neighbour within "
    "1 pixel in both images; a pixel outside the pass plan's coverage that either image paints "
    "fails whatever its value";
const char* kWideWhy =
    "the same rule against the frame as a half-float (RGBA16F) colour buffer with float texel "
    "filtering computes it (profile wide): for an implementation that renders into a float "
    "target, whose products are not rounded to 8 bits after every pass as the spec's RGBA8 "
    "buffer rounds them";
const char* kSubpixelWhy =
    "an implementation that snaps vertices to fewer than 8 subpixel bits (OpenGL ES 3.0 and "
    "Vulkan allow 4: GL_SUBPIXEL_BITS, subPixelPrecisionBits; SwiftShader under Chromium has 4) "
    "moves edges and depth planes further: the ambiguity band grows to 4 snapping steps, every "
    "pixel whose visible triangle differs when our rasterizer snaps to the declared precision "
    "(either fill rule) is ambiguous, and an ambiguous pixel also passes when it matches that "
    "rasterization's frame within its threshold";
const char* kExactWhy =
    "the expected image is our rasterizer under the profile that reproduces this Mesa driver's "
    "fixed-function arithmetic bit for bit (raster/profile.h; Mesa 22.3.6): the driver must give "
    "the same bytes, and any difference is a change in the driver, in the GL state or in the "
    "draw list";

std::string rel(const fs::path& p) { return p.generic_string(); }

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

GoldenCameraKind kind_by_name(const std::string& s, const std::string& where) {
  for (GoldenCameraKind k : {GoldenCameraKind::render, GoldenCameraKind::rig, GoldenCameraKind::held_out})
    if (to_string(k) == s) return k;
  throw std::runtime_error(where + ": kind '" + s + "' is not render, rig or held_out");
}

bool is_kit(const fs::path& dir) {
  try {
    const json m = json::parse(read_file(dir / kKitManifestFile));
    return m.is_object() && m.value("format", "") == kKitFormat;
  } catch (const std::exception&) {
    return false;
  }
}

// The output rule of a kit folder: recognised by its manifest, and holding nothing but what an
// export writes (and actual/, results/ and lfm temporaries), so no file of the user's goes with
// it.
const OutputFolderRule& kit_folder_rule() {
  static const OutputFolderRule rule{"a conformance kit", [](const fs::path& dir) -> std::string {
    if (!is_kit(dir))
      return std::string("no ") + kKitManifestFile + " of format " + kKitFormat;
    static const std::set<std::string> names = {kKitManifestFile, kKitReadmeFile, kKitSpecFile, kKitChecksumFile,
                                                "cases",          "expected",     kKitActualDir, kKitResultsDir};
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (!names.count(n) && n.find(".tmp.") == std::string::npos)
        return "it holds " + n + ", which is not part of a kit";
    }
    return "";
  }};
  return rule;
}

}  // namespace

std::optional<int> declared_subpixel_bits(const fs::path& actual_dir) {
  const fs::path f = actual_dir / kKitImplementationFile;
  if (!fs::exists(f)) return std::nullopt;
  json j;
  try {
    j = json::parse(read_file(f));
  } catch (const json::exception& e) {
    throw std::runtime_error(f.string() + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::runtime_error(f.string() + ": must be a JSON object");
  if (!j.contains("subpixel_bits")) return std::nullopt;
  const json& b = j["subpixel_bits"];
  if (!b.is_number_integer() || b.get<int>() < kMinSubpixelBits)
    throw std::runtime_error(f.string() + ": subpixel_bits must be an integer of at least " +
                             std::to_string(kMinSubpixelBits) + " (OpenGL ES 3.0 and Vulkan require 4), got " + lfm::json_text(b));
  return b.get<int>();
}

void check_actual_version(const fs::path& actual_dir) {
  const fs::path f = actual_dir / kKitImplementationFile;
  if (!fs::exists(f)) return;
  json j;
  try {
    j = json::parse(read_file(f));
  } catch (const json::exception& e) {
    throw std::runtime_error(f.string() + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("format")) return;  // a renderer's own declaration
  if (j["format"] != kKitActualFormat || !j.contains("version") || j["version"] != kKitVersion)
    throw std::runtime_error(f.string() + ": written by a conform run of kit version " +
                             (j.contains("version") ? lfm::json_text(j["version"]) : std::string("(none)")) +
                             (j.contains("lfm_version") ? " (lfm " + lfm::json_text(j["lfm_version"]) + ")" : std::string()) +
                             "; this lfm (" + kLfmVersion + ") checks version " + std::to_string(kKitVersion) +
                             ": render the kit again (lfm conform run KIT ...) into a fresh --actual folder");
}

json kit_tolerance_json(std::string_view profile, int term_passes) {
  if (kit_rule_is_auto(profile))
    return {{"mode", "auto"},
            {"subpixel_bits", {{"default", kDefaultSubpixelBits},
                               {"min", kMinSubpixelBits},
                               {"declared_by", std::string("actual/") + kKitImplementationFile +
                                                   " subpixel_bits, or conform check --subpixel-bits"},
                               {"ambiguity_px", "4 / 2^bits"},
                               {"why", kSubpixelWhy}}},
            {"threshold", auto_threshold(term_passes)},
            {"base_lsb", kAutoBaseLsb},
            {"per_sqrt_pass_lsb", kAutoSqrtPassLsb},
            {"mean_abs_limit", kAutoMeanLsb},
            {"position_deviation", kDefaultAmbiguousDeviation},
            {"deviation_where", "ambiguous"},
            {"ambiguity_px", kCoverageAmbiguityPx},
            {"why", profile == "wide" ? std::string(kAutoWhy) + "; " + kWideWhy : std::string(kAutoWhy)}};
  return {{"mode", "exact"}, {"threshold", 0}, {"position_deviation", 0}, {"why", kExactWhy}};
}

KitGlMatrices kit_gl_matrices(const CameraView& v, const DepthRange& r) {
  const double W = v.width, H = v.height, n = r.near, f = r.far;
  KitGlMatrices m;
  Eigen::Matrix4d& P = m.projection;
  P.setZero();
  P(0, 0) = 2 * v.fx / W;
  P(0, 1) = 2 * v.skew / W;
  P(0, 2) = 2 * (v.cx + 0.5) / W - 1;
  P(1, 1) = -2 * v.fy / H;
  P(1, 2) = 1 - 2 * (v.cy + 0.5) / H;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = 1;
  m.modelview.setIdentity();
  m.modelview.topLeftCorner<3, 3>() = v.R;
  m.modelview.topRightCorner<3, 1>() = v.t;
  return m;
}

json kit_camera_json(const std::string& name, GoldenCameraKind kind, const CameraView& v, const Mesh& mesh) {
  const DepthRange r = depth_range(mesh, v);
  double zmin = INFINITY, zmax = -INFINITY;
  int behind = 0;
  for (const auto& p : mesh.vertices) {
    const double z = v.to_camera(p).z();
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
    behind += !(z > 0);
  }
  json rot = json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rot.push_back(v.R(i, j));
  const KitGlMatrices gm = kit_gl_matrices(v, r);
  return {{"name", name},
          {"kind", std::string(to_string(kind))},
          {"width", v.width},
          {"height", v.height},
          {"fx", v.fx},
          {"fy", v.fy},
          {"cx", v.cx},
          {"cy", v.cy},
          {"skew", v.skew},
          {"rotation", rot},
          {"translation", vec3(v.t)},
          {"position", vec3(v.center())},
          {"right", vec3(v.R.row(0).transpose())},
          {"down", vec3(v.R.row(1).transpose())},
          {"forward", vec3(v.R.row(2).transpose())},
          {"fov_x_deg", 2 * std::atan(v.width / (2 * v.fx)) * 180 / kPi},
          {"fov_y_deg", 2 * std::atan(v.height / (2 * v.fy)) * 180 / kPi},
          {"viewport", {0, 0, v.width, v.height}},
          {"near", r.near},
          {"far", r.far},
          {"min_depth", zmin},
          {"max_depth", zmax},
          {"vertices_behind", behind},
          {"gl_modelview", column_major(gm.modelview)},
          {"gl_projection", column_major(gm.projection)}};
}

// ---- reading -------------------------------------------------------------------------

Kit read_kit(const fs::path& dir) {
  const fs::path mpath = dir / kKitManifestFile;
  if (!fs::is_regular_file(mpath))
    throw std::runtime_error(mpath.string() + ": no such file (is " + dir.string() +
                             " a kit written by lfm conform export?)");
  Kit kit;
  kit.dir = dir;
  try {
    kit.manifest = json::parse(read_file(mpath));
  } catch (const json::exception& e) {
    throw std::runtime_error(mpath.string() + ": not valid JSON: " + e.what());
  }
  const json& m = kit.manifest;
  auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(mpath.string() + ": " + field + ": " + what);
  };
  // A comparison, not value("format", ""): that throws nlohmann's type_error 302, unnamed, when
  // the field is not a string (a fuzz finding).
  if (!m.is_object() || !m.contains("format") || m["format"] != kKitFormat)
    fail("format", std::string("expected \"") + kKitFormat + "\"");
  if (!m.contains("version") || !m["version"].is_number_integer() || m["version"].get<int>() != kKitVersion) {
    const std::string made_by = m.contains("lfm_version") && m["lfm_version"].is_string()
                                    ? "lfm " + m["lfm_version"].get<std::string>()
                                    : std::string("an lfm that does not say its version");
    fail("version", "kit format version " + (m.contains("version") ? lfm::json_text(m["version"]) : std::string("(none)")) +
                        ", made by " + made_by + "; this lfm (" + kLfmVersion + ") reads version " +
                        std::to_string(kKitVersion) + ": export the kit again with this lfm (lfm conform export --out " +
                        dir.string() + "), or check it with the lfm that made it");
  }
  if (!m.contains("tests") || !m["tests"].is_array() || m["tests"].empty()) fail("tests", "expected a non-empty array");
  std::set<std::string> names;
  for (std::size_t i = 0; i < m["tests"].size(); ++i) {
    const json& j = m["tests"][i];
    const std::string f = "tests[" + std::to_string(i) + "]";
    KitTest t;
    try {
      t.name = j.at("name").get<std::string>();
      t.case_name = j.at("case").get<std::string>();
      t.camera = j.at("camera").get<std::string>();
      t.kind = kind_by_name(j.at("kind").get<std::string>(), mpath.string() + ": " + f);
      t.width = j.at("width").get<int>();
      t.height = j.at("height").get<int>();
      t.term_passes = j.at("term_passes").get<int>();
      t.bundle = j.at("bundle").get<std::string>();
      for (const auto& [p, file] : j.at("expected").items()) t.expected[p] = file.get<std::string>();
    } catch (const json::exception& e) {
      fail(f, e.what());
    }
    if (t.name != t.case_name + "/" + t.camera) fail(f + ".name", "is not CASE/CAMERA");
    if (!names.insert(t.name).second) fail(f + ".name", t.name + " listed twice");
    if (t.width < 1 || t.height < 1 || t.width > raster::kMaxFramebufferSize || t.height > raster::kMaxFramebufferSize)
      fail(f, "size out of range");
    // The path rule (ref/base/files.h): the names become files under actual/ and results/, and
    // the kit's files are read only from inside the kit.
    for (const auto& [key, value] : {std::pair<const char*, const std::string*>{"case", &t.case_name},
                                     {"camera", &t.camera}})
      if (!plain_name(*value))
        fail(f + "." + key, "'" + *value + "' must be a plain name (no '/', '.', '..' or control "
                            "character): it names a folder or file under actual/ and results/");
    const std::string bundle_manifest = t.bundle + "/" + kBundleManifest;
    if (!fs::is_regular_file(path_inside(dir, bundle_manifest, mpath.string() + ": " + f + ".bundle")))
      fail(f + ".bundle", bundle_manifest + " is missing");
    for (const auto& [p, file] : t.expected)
      if (!fs::is_regular_file(path_inside(dir, file, mpath.string() + ": " + f + ".expected." + p)))
        fail(f + ".expected." + p, file + " is missing");
    kit.tests.push_back(std::move(t));
  }
  return kit;
}

std::vector<const KitTest*> select_tests(const Kit& kit, std::string_view filter) {
  std::vector<const KitTest*> out;
  if (filter.empty()) {
    for (const KitTest& t : kit.tests) out.push_back(&t);
    return out;
  }
  std::set<std::string> wanted;
  std::stringstream ss{std::string(filter)};
  for (std::string n; std::getline(ss, n, ',');) {
    if (n.empty()) continue;
    const bool known = std::any_of(kit.tests.begin(), kit.tests.end(), [&](const KitTest& t) {
      return t.name == n || t.case_name == n;
    });
    if (!known) {
      std::set<std::string> cases;
      for (const KitTest& t : kit.tests) cases.insert(t.case_name);
      std::string list;
      for (const auto& c : cases) list += (list.empty() ? "" : ", ") + c;
      throw std::runtime_error("--cases: the kit has no case or test '" + n + "' (cases: " + list +
                               "; a test is CASE/CAMERA)");
    }
    wanted.insert(n);
  }
  if (wanted.empty()) throw std::runtime_error("--cases: nothing named (give e.g. --cases cube,bunny/front)");
  for (const KitTest& t : kit.tests)
    if (wanted.count(t.name) || wanted.count(t.case_name)) out.push_back(&t);
  return out;
}

fs::path find_actual_image(const fs::path& actual_dir, const KitTest& t) {
  // The path rule: an image is read only from inside the actual folder (a link out of it
  // would put another file into the report).
  const std::string what = "test " + t.name + ": the actual image";
  const fs::path folder = path_inside(actual_dir, t.case_name, what);
  const fs::path png = path_inside(actual_dir, t.case_name + "/" + t.camera + ".png", what);
  if (fs::is_regular_file(png)) return png;
  if (!fs::is_directory(folder)) return {};
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && e.path().stem() == t.camera && e.path().extension() != ".tmp")
      found.push_back(path_inside(actual_dir, t.case_name + "/" + e.path().filename().string(), what));
  if (found.size() > 1) {
    std::sort(found.begin(), found.end());
    std::string list;
    for (const auto& f : found) list += (list.empty() ? "" : ", ") + f.filename().string();
    throw std::runtime_error(folder.string() + ": several images for camera " + t.camera + " (" +
                             list + "): keep one, or write " + png.filename().string());
  }
  return found.empty() ? fs::path() : found.front();
}

// ---- export --------------------------------------------------------------------------

KitExportResult export_kit(const std::vector<GoldenCase>& cases, const fs::path& out_in,
                           const KitExportOptions& options) {
  if (cases.empty()) throw std::invalid_argument("export_kit: no cases");
  fs::path out = fs::absolute(out_in).lexically_normal();
  if (!out.has_filename()) out = out.parent_path();
  Temporary staging(out, kit_folder_rule());  // built beside, swapped in whole
  const fs::path root = staging.path();

  KitExportResult result;
  json tests = json::array();
  const int threads = std::max(1, options.threads);
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    const GoldenCase& gc = cases[ci];
    if (options.progress)
      std::fprintf(stderr, "conform export: %s (%zu/%zu)\n", gc.name.c_str(), ci + 1, cases.size());
    GoldenOptions go;
    go.threads = threads;
    go.progress = options.progress;
    GoldenBundle g = process_golden_case(gc, go);
    KitExportCase ec;
    ec.name = gc.name;
    ec.process_s = g.process_s;
    const auto t0 = std::chrono::steady_clock::now();
    const auto cams = golden_cameras(g.scene_case, g.bundle.mesh);

    // The bundle, with every kit camera named in it, and the cameras' full parameters.
    Bundle& b = g.bundle;
    b.cameras.clear();
    json cj = json::array();
    for (const auto& [cam, view] : cams) {
      b.cameras.push_back({cam.name, view});
      cj.push_back(kit_camera_json(cam.name, cam.kind, view, b.mesh));
    }
    const fs::path case_rel = fs::path("cases") / gc.name;
    write_bundle(b, root / case_rel / "bundle", false);
    write_file_atomic(root / case_rel / kKitCamerasFile,
                      lfm::json_text(json{{"case", gc.name}, {"cameras", cj}}, 1) + "\n");

    const int passes = term_pass_count(b);
    std::vector<json> entries;
    for (const auto& [cam, view] : cams) {
      json tol, exp;
      for (const std::string& p : kit_profiles()) {
        tol[p] = kit_tolerance_json(p, passes);
        exp[p] = rel(fs::path("expected") / p / gc.name / (cam.name + ".png"));
      }
      entries.push_back({{"name", gc.name + "/" + cam.name},
                         {"case", gc.name},
                         {"camera", cam.name},
                         {"kind", std::string(to_string(cam.kind))},
                         {"width", view.width},
                         {"height", view.height},
                         {"term_passes", passes},
                         {"bundle", rel(case_rel / "bundle")},
                         {"cameras", rel(case_rel / kKitCamerasFile)},
                         {"expected", exp},
                         {"tolerance", tol}});
    }
    for (const std::string& p : kit_profiles()) {
      const raster::Profile& profile = raster::profile_by_name(p);
      for (std::size_t i = 0; i < cams.size(); ++i) {
        const ImageU8 img = render_frame(b, cams[i].second, profile, RenderFault::none, threads);
        const fs::path file = root / entries[i]["expected"][p].get<std::string>();
        fs::create_directories(file.parent_path());
        write_image(file.string(), img);
      }
    }
    for (json& e : entries) tests.push_back(std::move(e));
    ec.tests = cams.size();
    ec.render_s = since(t0);
    result.tests += ec.tests;
    result.cases.push_back(ec);
  }

  json profiles = json::object();
  for (const std::string& p : kit_profiles()) {
    json rule = kit_tolerance_json(p, 0);
    rule.erase("threshold");
    profiles[p] = rule;
  }
  const json manifest = {
      {"format", kKitFormat},
      {"version", kKitVersion},
      {"lfm_version", kLfmVersion},
      {"pipeline", {{"method", kGoldenMethod}, {"rank", kGoldenRank}}},
      {"profiles", profiles},
      {"layout",
       {{"bundle", "cases/CASE/bundle"},
        {"cameras", std::string("cases/CASE/") + kKitCamerasFile},
        {"expected", "expected/PROFILE/CASE/CAMERA.png"},
        {"actual", std::string(kKitActualDir) + "/CASE/CAMERA.png"},
        {"results", std::string(kKitResultsDir) + "/"}}},
      {"tests", tests}};
  write_file_atomic(root / kKitManifestFile, lfm::json_text(manifest, 1) + "\n");
  write_file_atomic(root / kKitReadmeFile, kKitReadme);
  write_file_atomic(root / kKitSpecFile, kRendererSpec);
  std::string sums;
  for (const std::string& f : files_under(root)) sums += sha256_file(root / f) + "  " + f + "\n";
  write_file_atomic(root / kKitChecksumFile, sums);
  staging.commit();
  for (const std::string& f : files_under(out)) {
    ++result.files;
    result.bytes += fs::file_size(out / f);
  }
  return result;
}

}  // namespace lfm
