#include "ref/golden/golden.h"

#include "ref/factorization/adaptive_rank.h"

#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/mesh.h"

#include <nlohmann/json.hpp>
#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

// ---- SHA-256 ---------------------------------------------------------------------------

std::string sha256_hex(std::span<const std::uint8_t> bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1 || len != 32)
    throw std::runtime_error("SHA-256: OpenSSL's EVP_Digest failed");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex(2 * len, '0');
  for (unsigned i = 0; i < len; ++i) {
    hex[2 * i] = kHex[md[i] >> 4];
    hex[2 * i + 1] = kHex[md[i] & 15];
  }
  return hex;
}

std::string sha256_hex(std::string_view bytes) {
  return sha256_hex(std::span<const std::uint8_t>(
      reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

std::string sha256_file(const fs::path& path) { return sha256_hex(read_file(path)); }

// ---- cases -----------------------------------------------------------------------------

std::vector<GoldenCase> list_cases(const fs::path& cases_dir) {
  if (!fs::is_directory(cases_dir))
    throw std::runtime_error(cases_dir.string() +
                             ": no such folder of cases (run from the repository root or give "
                             "--cases-dir)");
  std::vector<GoldenCase> cases;
  for (const auto& e : fs::directory_iterator(cases_dir))
    if (e.is_regular_file() && e.path().extension() == ".json")
      cases.push_back({e.path().stem().string(), e.path()});
  if (cases.empty()) throw std::runtime_error(cases_dir.string() + ": holds no case (*.json)");
  std::sort(cases.begin(), cases.end(),
            [](const GoldenCase& a, const GoldenCase& b) { return a.name < b.name; });
  return cases;
}

std::vector<GoldenCase> select_cases(const std::vector<GoldenCase>& all, std::string_view names) {
  if (names.empty()) return all;
  std::set<std::string> wanted;
  std::stringstream ss{std::string(names)};
  for (std::string n; std::getline(ss, n, ',');) {
    if (n.empty()) continue;
    const bool known = std::any_of(all.begin(), all.end(), [&](const GoldenCase& c) { return c.name == n; });
    if (!known) {
      std::string list;
      for (const auto& c : all) list += (list.empty() ? "" : ", ") + c.name;
      throw std::runtime_error("--cases: no case named '" + n + "' (cases: " + list + ")");
    }
    wanted.insert(n);
  }
  if (wanted.empty()) throw std::runtime_error("--cases: no case named (give e.g. --cases cube,bunny)");
  std::vector<GoldenCase> out;
  for (const auto& c : all)
    if (wanted.count(c.name)) out.push_back(c);
  return out;
}

// ---- cameras ---------------------------------------------------------------------------

std::string_view to_string(GoldenCameraKind k) {
  switch (k) {
    case GoldenCameraKind::render: return "render";
    case GoldenCameraKind::rig: return "rig";
    case GoldenCameraKind::held_out: return "held_out";
  }
  return "?";
}

namespace {

// A name usable as a file name on every system, the same everywhere (no case folding issue
// is guarded against: names differing only in case would collide on some file systems).
bool portable_name(std::string_view s) {
  constexpr std::size_t kMaxNameLength = 100;
  if (s.empty() || s.size() > kMaxNameLength || s.front() == '.') return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           ch == '_' || ch == '-' || ch == '.';
  });
}

bool reserved_name(std::string_view s) {
  if (s == kGoldenHeldOutName) return true;
  if (s.size() <= 5 || s.substr(0, 5) != "view_") return false;
  return std::all_of(s.begin() + 5, s.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

std::string rig_camera_name(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "view_%04d", index);  // the capture's image names
  return buf;
}

}  // namespace

std::vector<std::pair<GoldenCamera, CameraView>> golden_cameras(const Case& c, const Mesh& mesh) {
  std::vector<std::pair<GoldenCamera, CameraView>> out;
  for (const CameraSpec& s : c.render_cameras) {
    if (!portable_name(s.name) || reserved_name(s.name))
      throw std::runtime_error(c.file + ": render camera '" + s.name +
                               "' cannot name a golden image: use letters, digits, '_', '-' and "
                               "'.', not starting with '.', and not view_NNNN or held_out");
    out.push_back({{s.name, GoldenCameraKind::render, -1}, find_camera(c, mesh, s.name)});
  }
  const std::vector<CameraView> rig = rig_cameras(c, mesh);
  if (rig.empty()) throw std::runtime_error(c.file + ": the rig has no cameras");
  std::vector<int> indices{0};
  if (rig.size() / 2 != 0) indices.push_back(static_cast<int>(rig.size() / 2));
  for (int i : indices) out.push_back({{rig_camera_name(i), GoldenCameraKind::rig, i}, rig[i]});

  if (c.render_cameras.empty()) {
    const Eigen::Vector3d target = c.rig.target ? *c.rig.target : bounds(mesh).center();
    const Eigen::Vector3d a = rig.front().center() - target, b = rig[rig.size() / 2].center() - target;
    const Eigen::Vector3d bisector = a.normalized() + b.normalized();
    auto refuse = [&](const std::string& why) {
      return std::runtime_error(c.file + ": no held-out camera for the golden images (" + why +
                                "); add a render camera to the case (render_cameras)");
    };
    // Bisector of two opposite directions: no direction is defined (|bisector| ~ 0).
    constexpr double kMinBisectorNorm = 1e-6;
    if (!(a.norm() > 0) || !(b.norm() > 0) || !(bisector.norm() > kMinBisectorNorm))
      throw refuse("rig cameras 0 and count/2 look from opposite or undefined directions");
    const Eigen::Vector3d dir = bisector.normalized();
    constexpr double kPi = 3.14159265358979323846;
    for (std::size_t i = 0; i < rig.size(); ++i) {
      const Eigen::Vector3d d = (rig[i].center() - target).normalized();
      const double angle = std::acos(std::clamp(d.dot(dir), -1.0, 1.0)) * 180 / kPi;
      if (!(angle >= kHeldOutMinAngleDeg))
        throw refuse("the bisector of rig cameras 0 and count/2 is " + std::to_string(angle) +
                     " degrees from rig camera " + std::to_string(i));
    }
    const Eigen::Vector3d eye = target + 0.5 * (a.norm() + b.norm()) * dir;
    CameraView v = look_at_camera(eye, target, c.rig.up, c.rig.fov_deg, c.rig.width, c.rig.height);
    v.image = kGoldenHeldOutName;
    out.push_back({{kGoldenHeldOutName, GoldenCameraKind::held_out, -1}, v});
  }
  return out;
}

// ---- generation ------------------------------------------------------------------------

namespace {

// The prefix of a scratch folder (ref/base/files.h ScratchFolder: removed when it goes out of
// scope or the run is interrupted) unique within the process: cases run in parallel.
std::string scratch_prefix(const std::string& what) {
  static std::atomic<unsigned> counter{0};
  return "lfm-golden-" + what + "-" + std::to_string(counter.fetch_add(1));
}

// "golden/" and "golden" are the same folder; its sibling temporary names need a file name.
fs::path folder_path(const fs::path& p) {
  fs::path a = fs::absolute(p).lexically_normal();
  if (!a.has_filename()) a = a.parent_path();
  return a;
}

// Why `dir` is not a golden folder that may be replaced, or empty when it is one.
std::string not_golden_reason(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const auto st = e.symlink_status();
    if (fs::is_regular_file(st) && (name == kGoldenReadmeFile || name == kGoldenChecksumFile)) continue;
    if (!fs::is_directory(st) || !portable_name(name)) return "it holds " + e.path().string();
    for (const auto& f : fs::directory_iterator(e.path()))
      if (!fs::is_regular_file(f.symlink_status()) || f.path().extension() != ".png" ||
          !portable_name(f.path().filename().string()))
        return "it holds " + f.path().string();
  }
  return {};
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

GoldenBundle process_golden_case(const GoldenCase& gc, const GoldenOptions& o) {
  ProcessOptions po;
  po.resample.threads = std::max(1, o.threads);
  po.resample.progress = o.progress;
  po.factor.method = factor::parse_method(kGoldenMethod);
  po.factor.rank = kGoldenRank;
  po.float_atlases = false;  // the profile renderer reads the 8-bit atlases only
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<PipelineInput> in;
  std::optional<ResampledLightField> lf;
  {
    const ScratchFolder capture(scratch_prefix("capture-" + gc.name));
    in.emplace(read_input(gc.file.string(), capture.path(), po.resample.threads, po.resample.progress));
    // A case may ask for its own view-map resolution (case.h "modelling").
    static_assert(kCaseViewResolutionAuto == kViewResolutionAuto);
    if (in->scene_case->modelling.view_resolution != 0)
      po.resample.view_resolution = in->scene_case->modelling.view_resolution;
    lf.emplace(resample_input(*in, po.resample));
  }
  // A case may ask to be modelled with adaptive rank (case.h "modelling").
  const CaseModelling& m = in->scene_case->modelling;
  po.compress.mode = m.compress;  // and with compressed atlases
  if (m.target_psnr > 0) {
    po.rank_target = rank_target_psnr(m.target_psnr);
    if (m.max_rank > 0) po.factor.rank = m.max_rank;
  }
  GoldenBundle g{bundle_light_field(*lf, *in, po, nullptr, nullptr, true), *in->scene_case, 0};
  g.process_s = since(t0);
  return g;
}

namespace {

GoldenCaseResult generate_case(const GoldenCase& gc, const fs::path& case_dir, const GoldenOptions& o) {
  GoldenCaseResult r;
  r.name = gc.name;
  const GoldenBundle g = process_golden_case(gc, o);
  const Bundle& bundle = g.bundle;
  r.process_s = g.process_s;

  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(case_dir);
  const raster::Profile& profile = raster::profile_exact();
  for (const auto& [cam, view] : golden_cameras(g.scene_case, bundle.mesh)) {
    const ImageU8 img = render_frame(bundle, view, profile, RenderFault::none, std::max(1, o.threads));
    const fs::path file = case_dir / (cam.name + ".png");
    write_image(file.string(), img);
    GoldenImage gi;
    gi.file = gc.name + "/" + cam.name + ".png";
    gi.camera = cam;
    gi.width = img.width;
    gi.height = img.height;
    gi.sha256 = sha256_file(file);
    gi.bytes = fs::file_size(file);
    r.images.push_back(std::move(gi));
  }
  r.render_s = since(t0);
  return r;
}

}  // namespace

std::string golden_checksums(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!fs::is_directory(e.symlink_status())) continue;
    for (const auto& f : fs::directory_iterator(e.path()))
      if (fs::is_regular_file(f.symlink_status()) && f.path().extension() == ".png")
        files.push_back(e.path().filename().string() + "/" + f.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  std::string text;
  for (const std::string& f : files) text += sha256_file(dir / f) + "  " + f + "\n";
  return text;
}

GoldenResult generate_golden(const std::vector<GoldenCase>& cases, const fs::path& dir_in,
                             const GoldenOptions& options) {
  if (cases.empty()) throw std::invalid_argument("generate_golden: no cases");
  const fs::path dir = folder_path(dir_in);
  const bool existed = fs::exists(dir);
  // The new folder, built beside the old one and swapped in whole, under the output rule
  // (raster/atomic_file.h): a golden folder is recognised by its content.
  static const OutputFolderRule golden_rule{"a golden folder", not_golden_reason};
  Temporary staging(dir, golden_rule);

  GoldenResult result;
  std::set<std::string> selected;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const GoldenCase& gc = cases[i];
    if (!portable_name(gc.name))
      throw std::runtime_error(gc.file.string() + ": the case's file name cannot name a golden folder "
                               "(use letters, digits, '_', '-', '.')");
    if (!selected.insert(gc.name).second)
      throw std::invalid_argument("generate_golden: case " + gc.name + " given twice");
    if (options.progress)
      std::fprintf(stderr, "golden: %s (%zu/%zu)\n", gc.name.c_str(), i + 1, cases.size());
    result.cases.push_back(generate_case(gc, staging.path() / gc.name, options));
  }
  if (existed)
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (!e.is_directory() || selected.count(name)) continue;
      fs::copy(e.path(), staging.path() / name, fs::copy_options::recursive);
      result.kept.push_back(name);
    }
  std::sort(result.kept.begin(), result.kept.end());
  const std::string sums = golden_checksums(staging.path());
  write_file_atomic(staging.path() / kGoldenChecksumFile, sums);
  write_file_atomic(staging.path() / kGoldenReadmeFile, kGoldenReadme);
  result.files = static_cast<std::size_t>(std::count(sums.begin(), sums.end(), '\n'));

  staging.commit();
  result.bytes = folder_bytes(dir);
  return result;
}

// ---- comparison ------------------------------------------------------------------------

std::string_view to_string(GoldenDifferenceKind k) {
  switch (k) {
    case GoldenDifferenceKind::differs: return "differs";
    case GoldenDifferenceKind::missing: return "missing";
    case GoldenDifferenceKind::extra: return "extra";
    case GoldenDifferenceKind::checksum: return "checksum";
  }
  return "?";
}

namespace {

// Every entry under `dir` but folders, by relative path ('/'-separated); value: regular file.
std::map<std::string, bool> folder_entries(const fs::path& dir) {
  std::map<std::string, bool> out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const auto st = it->symlink_status();
    if (fs::is_directory(st)) continue;
    out[it->path().lexically_relative(dir).generic_string()] = fs::is_regular_file(st);
  }
  return out;
}

std::string case_of(const std::string& path) {
  const auto slash = path.find('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

// What differs between two images that are not the same bytes.
std::string image_difference(const fs::path& a, const fs::path& b) {
  Image ia, ib;
  try {
    ia = read_image(a.string());
    ib = read_image(b.string());
  } catch (const std::exception& e) {
    // One line: decoder messages (libpng's) may hold line breaks.
    std::string why = e.what();
    for (auto p = why.find('\n'); p != std::string::npos; p = why.find('\n')) why.replace(p, 1, "; ");
    return "not both readable images: " + why;
  }
  if (ia.width != ib.width || ia.height != ib.height || ia.channels != ib.channels)
    return "size " + std::to_string(ib.width) + "x" + std::to_string(ib.height) + "x" +
           std::to_string(ib.channels) + ", regenerated " + std::to_string(ia.width) + "x" +
           std::to_string(ia.height) + "x" + std::to_string(ia.channels);
  std::size_t pixels = 0;
  int max_diff = 0;
  for (std::size_t p = 0; p < ia.pixels.size() / ia.channels; ++p) {
    int d = 0;
    for (int ch = 0; ch < ia.channels; ++ch) {
      const std::size_t i = p * ia.channels + ch;
      d = std::max(d, static_cast<int>(std::abs(std::lround(ia.pixels[i] * 255.0f) -
                                                std::lround(ib.pixels[i] * 255.0f))));
    }
    pixels += d > 0;
    max_diff = std::max(max_diff, d);
  }
  if (pixels == 0) return "same pixels, different PNG bytes (another libpng or zlib?)";
  return std::to_string(pixels) + " of " + std::to_string(ia.pixels.size() / ia.channels) +
         " pixels differ (max " + std::to_string(max_diff) + " of 255)";
}

std::string byte_difference(const std::string& a, const std::string& b) {
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  return std::to_string(b.size()) + " bytes, regenerated " + std::to_string(a.size()) +
         "; first difference at byte " + std::to_string(i);
}

bool is_hex64(std::string_view s) {
  return s.size() == 64 && std::all_of(s.begin(), s.end(), [](char ch) {
           return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f');
         });
}

}  // namespace

std::vector<GoldenDifference> compare_golden(const fs::path& expected, const fs::path& actual,
                                             const std::vector<std::string>& only_cases) {
  for (const fs::path& d : {expected, actual})
    if (!fs::is_directory(d)) throw std::runtime_error(d.string() + ": no such golden folder");
  const std::set<std::string> only(only_cases.begin(), only_cases.end());
  // Top-level files are always compared; case folders only when selected.
  auto selected = [&](const std::string& path) {
    const std::string c = case_of(path);
    return c.empty() || only.empty() || only.count(c) > 0;
  };
  // The SHA256SUMS lines of the selected cases (all of them with no selection).
  auto checksum_lines = [&](const std::string& text) {
    if (only.empty()) return text;
    std::string out;
    std::stringstream ss(text);
    for (std::string line; std::getline(ss, line);)
      if (line.size() > 66 && selected(line.substr(66)) && !case_of(line.substr(66)).empty())
        out += line + "\n";
    return out;
  };

  std::vector<GoldenDifference> diffs;
  using K = GoldenDifferenceKind;
  const auto exp = folder_entries(expected), act = folder_entries(actual);
  for (const auto& [path, regular] : exp) {
    if (!selected(path)) continue;
    const auto it = act.find(path);
    if (it == act.end()) {
      diffs.push_back({path, K::missing, "not in the golden folder"});
      continue;
    }
    if (!it->second) {
      diffs.push_back({path, K::differs, "not a regular file in the golden folder"});
      continue;
    }
    std::string a = read_file(expected / path), b = read_file(actual / path);
    if (path == kGoldenChecksumFile) {
      a = checksum_lines(a);
      b = checksum_lines(b);
    }
    if (a == b) continue;
    diffs.push_back({path, K::differs,
                     fs::path(path).extension() == ".png" ? image_difference(expected / path, actual / path)
                                                          : byte_difference(a, b)});
  }
  for (const auto& [path, regular] : act)
    if (selected(path) && !exp.count(path))
      diffs.push_back({path, K::extra, regular ? "not produced by the regeneration" : "not a regular file"});

  // The golden folder's SHA256SUMS against its own files.
  const fs::path sums_path = actual / kGoldenChecksumFile;
  if (fs::is_regular_file(sums_path)) {
    std::set<std::string> listed;
    std::stringstream ss(read_file(sums_path));
    int line_no = 0;
    for (std::string line; std::getline(ss, line);) {
      ++line_no;
      const std::string where = std::string(kGoldenChecksumFile) + " line " + std::to_string(line_no);
      // "<64 hex>  CASE/CAMERA.png": hash, two spaces (text mode of sha256sum), relative path.
      if (line.size() <= 66 || !is_hex64(line.substr(0, 64)) || line.compare(64, 2, "  ") != 0 ||
          line.find('\r') != std::string::npos) {
        diffs.push_back({kGoldenChecksumFile, K::checksum, where + ": not '<64 lowercase hex>  CASE/CAMERA.png'"});
        continue;
      }
      const std::string file = line.substr(66);
      if (!selected(file)) continue;
      if (case_of(file).empty() || file.find("..") != std::string::npos || file.front() == '/') {
        diffs.push_back({kGoldenChecksumFile, K::checksum, where + ": '" + file + "' is not CASE/CAMERA.png"});
        continue;
      }
      if (!listed.insert(file).second) {
        diffs.push_back({file, K::checksum, where + ": listed twice"});
        continue;
      }
      const auto it = act.find(file);
      if (it == act.end() || !it->second) {
        diffs.push_back({file, K::checksum, where + ": listed, but no such file"});
        continue;
      }
      const std::string h = sha256_file(actual / file);
      if (h != line.substr(0, 64))
        diffs.push_back({file, K::checksum, where + " says " + line.substr(0, 12) + "..., the file hashes to " +
                                                 h.substr(0, 12) + "..."});
    }
    for (const auto& [path, regular] : act)
      if (regular && selected(path) && !case_of(path).empty() && fs::path(path).extension() == ".png" &&
          !listed.count(path))
        diffs.push_back({path, K::checksum, std::string("not listed in ") + kGoldenChecksumFile});
  }
  std::sort(diffs.begin(), diffs.end(), [](const GoldenDifference& a, const GoldenDifference& b) {
    return a.path != b.path ? a.path < b.path : a.kind < b.kind;
  });
  return diffs;
}

GoldenCheck check_golden(const std::vector<GoldenCase>& cases, const fs::path& golden,
                         bool only_selected, const GoldenOptions& options) {
  if (!fs::is_directory(golden))
    throw std::runtime_error(golden.string() + ": no such golden folder (generate it with lfm golden --out " +
                             golden.string() + ")");
  const ScratchFolder scratch("lfm-golden-check");  // removed however the check ends
  const fs::path& tmp = scratch.path();
  GoldenCheck check;
  check.regenerated = generate_golden(cases, tmp / "golden", options);
  std::vector<std::string> only;
  if (only_selected)
    for (const auto& c : cases) only.push_back(c.name);
  check.differences = compare_golden(tmp / "golden", golden, only);
  return check;
}

nlohmann::json golden_cases_json(const GoldenResult& r) {
  using nlohmann::json;
  json cases = json::array();
  for (const auto& c : r.cases) {
    json images = json::array();
    for (const auto& im : c.images)
      images.push_back({{"file", im.file},
                        {"camera", im.camera.name},
                        {"kind", to_string(im.camera.kind)},
                        {"width", im.width},
                        {"height", im.height},
                        {"bytes", im.bytes},
                        {"sha256", im.sha256}});
    cases.push_back({{"name", c.name}, {"process_s", c.process_s}, {"render_s", c.render_s},
                     {"images", images}});
  }
  return cases;
}

nlohmann::json golden_differences_json(const std::vector<GoldenDifference>& differences) {
  nlohmann::json d = nlohmann::json::array();
  for (const auto& x : differences)
    d.push_back({{"path", x.path}, {"kind", to_string(x.kind)}, {"detail", x.detail}});
  return d;
}

}  // namespace lfm
