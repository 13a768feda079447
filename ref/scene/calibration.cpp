#include "ref/scene/calibration.h"

#include "ref/base/files.h"

#include <Eigen/Geometry>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

namespace lfm {
namespace {

constexpr const char* kMagic = "lfm-calibration";
constexpr int kVersion = 1;
// Fixed-point undistortion: 20 iterations converge to ~1e-12 for the distortions real lenses
// have (OpenCV's undistortPoints uses 5 by default; the extra ones cost nothing here).
constexpr int kUndistortIterations = 20;

// An up vector within this sine of the view direction leaves the image without an up.
constexpr double kParallelUpSine = 1e-9;

// A number as people write it (%g): "20", "-20", "179", "0.5", "nan".
std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

Eigen::Vector2d CameraView::distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d CameraView::undistort(const Eigen::Vector2d& xyd) const {
  if (!has_distortion()) return xyd;
  Eigen::Vector2d xy = xyd;
  for (int i = 0; i < kUndistortIterations; ++i) {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    xy = Eigen::Vector2d((xyd.x() - dx) / radial, (xyd.y() - dy) / radial);
  }
  return xy;
}

Eigen::Vector2d CameraView::pixel_from_normalized(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d d = has_distortion() ? distort(xy) : xy;
  return {fx * d.x() + skew * d.y() + cx, fy * d.y() + cy};
}

Eigen::Vector2d CameraView::normalized_from_pixel(const Eigen::Vector2d& uv) const {
  const double yd = (uv.y() - cy) / fy;
  const double xd = (uv.x() - cx - skew * yd) / fx;
  return undistort({xd, yd});
}

std::optional<Eigen::Vector2d> CameraView::project(const Eigen::Vector3d& X) const {
  const Eigen::Vector3d c = to_camera(X);
  if (!(c.z() > 0)) return std::nullopt;
  return pixel_from_normalized({c.x() / c.z(), c.y() / c.z()});
}

Eigen::Vector3d CameraView::ray_direction(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d xy = normalized_from_pixel(uv);
  return (R.transpose() * Eigen::Vector3d(xy.x(), xy.y(), 1.0)).normalized();
}

std::string_view to_string(CameraPart part) {
  switch (part) {
    case CameraPart::position: return "position";
    case CameraPart::up: return "up";
    case CameraPart::fov: return "fov";
    case CameraPart::size: return "size";
    case CameraPart::focal: return "focal";
    case CameraPart::rotation: return "rotation";
    case CameraPart::translation: return "translation";
  }
  return "?";
}

std::optional<std::string> fov_problem(double fov) {
  if (!(fov > 0) || !(fov < kMaxFovDeg))
    return "the field of view must be above 0 and below " + format_number(kMaxFovDeg) +
           " degrees, not " + format_number(fov);
  return std::nullopt;
}

std::optional<std::string> focal_problem(double fx, double fy) {
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy))
    return "focal lengths fx, fy must be positive, not " + format_number(fx) + ", " + format_number(fy);
  return std::nullopt;
}

std::optional<std::string> rotation_problem(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return "the rotation has a value that is not a finite number";
  const Eigen::Matrix3d e = R.transpose() * R - Eigen::Matrix3d::Identity();
  if (e.cwiseAbs().maxCoeff() > kRotationOrthonormalTolerance || R.determinant() < 0)
    return std::string("the rotation is not orthonormal with determinant +1");
  return std::nullopt;
}

std::optional<CameraProblem> look_at_problem(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                             const Eigen::Vector3d& up, double fov, int width,
                                             int height) {
  if (!eye.allFinite() || !target.allFinite())
    return CameraProblem{CameraPart::position, "the eye and the target must be finite"};
  if (!((target - eye).norm() > 0))
    return CameraProblem{CameraPart::position, "the eye sits on the target (they must differ)"};
  if (!up.allFinite() || !(up.norm() > 0))
    return CameraProblem{CameraPart::up, "the up vector must be a finite, non-zero vector"};
  const Eigen::Vector3d forward = (target - eye).normalized();
  if (forward.cross(up.normalized()).norm() < kParallelUpSine)
    return CameraProblem{CameraPart::up, "the up vector is parallel to the view direction (the "
                                         "image has no up; choose an up across the view)"};
  if (auto p = fov_problem(fov)) return CameraProblem{CameraPart::fov, *p};
  if (width < 1 || height < 1)
    return CameraProblem{CameraPart::size, "the image size must be at least 1x1, not " +
                                               std::to_string(width) + "x" + std::to_string(height)};
  return std::nullopt;
}

std::optional<CameraProblem> camera_problem(const CameraView& v) {
  if (v.width < 1 || v.height < 1)
    return CameraProblem{CameraPart::size, "the image size must be at least 1x1, not " +
                                               std::to_string(v.width) + "x" + std::to_string(v.height)};
  if (auto p = focal_problem(v.fx, v.fy)) return CameraProblem{CameraPart::focal, *p};
  for (double x : {v.cx, v.cy, v.skew, v.k1, v.k2, v.p1, v.p2, v.k3})
    if (!std::isfinite(x))
      return CameraProblem{CameraPart::focal, "an intrinsic or distortion value is not a finite number"};
  if (auto p = rotation_problem(v.R)) return CameraProblem{CameraPart::rotation, *p};
  if (!v.t.allFinite()) return CameraProblem{CameraPart::translation, "the translation is not finite"};
  return std::nullopt;
}

CameraView look_at_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up, double fov_x_deg, int width, int height) {
  if (auto p = look_at_problem(eye, target, up, fov_x_deg, width, height))
    throw std::invalid_argument("look_at_camera: " + std::string(to_string(p->part)) + ": " + p->what);
  const Eigen::Vector3d forward = (target - eye).normalized();
  Eigen::Vector3d right = forward.cross(up);
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);
  CameraView v;
  v.R.row(0) = right.transpose();
  v.R.row(1) = down.transpose();
  v.R.row(2) = forward.transpose();
  v.t = -v.R * eye;
  v.width = width;
  v.height = height;
  constexpr double kPi = 3.14159265358979323846;
  v.fx = v.fy = 0.5 * width / std::tan(0.5 * fov_x_deg * kPi / 180.0);
  v.cx = 0.5 * (width - 1);
  v.cy = 0.5 * (height - 1);
  return v;
}

std::string format_calibration(const Calibration& calib) {
  std::string out;
  char buf[512];
  out += std::string(kMagic) + " " + std::to_string(kVersion) + "\n";
  out += "# " + std::to_string(calib.views.size()) +
         " cameras. X_cam = R X_world + t; pixel centres at integer (u, v); see README.\n";
  for (const auto& v : calib.views) {
    if (v.image.empty() || v.image.find('\n') != std::string::npos)
      throw std::runtime_error("calibration: image name '" + v.image +
                               "' is empty or has a line break");
    out += "camera " + v.image + "\n";
    std::snprintf(buf, sizeof buf, "size %d %d\n", v.width, v.height);
    out += buf;
    std::snprintf(buf, sizeof buf, "intrinsics %.17g %.17g %.17g %.17g %.17g\n", v.fx, v.fy,
                  v.cx, v.cy, v.skew);
    out += buf;
    std::snprintf(buf, sizeof buf, "distortion %.17g %.17g %.17g %.17g %.17g\n", v.k1, v.k2,
                  v.p1, v.p2, v.k3);
    out += buf;
    std::snprintf(buf, sizeof buf,
                  "rotation %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", v.R(0, 0),
                  v.R(0, 1), v.R(0, 2), v.R(1, 0), v.R(1, 1), v.R(1, 2), v.R(2, 0), v.R(2, 1),
                  v.R(2, 2));
    out += buf;
    std::snprintf(buf, sizeof buf, "translation %.17g %.17g %.17g\n", v.t[0], v.t[1], v.t[2]);
    out += buf;
  }
  return out;
}

void WriteCalibFile(const Calibration& calib, const std::string& path) {
  write_file_atomic(path, format_calibration(calib));
}

Calibration parse_calibration(const std::string& text, const std::string& file) {
  Calibration calib;
  std::size_t line_no = 0, pos = 0;
  bool header = false;
  std::map<std::string, std::size_t> fields_seen;  // keyword -> line, for the current record
  std::size_t record_line = 0;
  auto where = [&](std::size_t line) { return file + ":" + std::to_string(line) + ": "; };
  auto finish_record = [&]() {
    if (calib.views.empty()) return;
    static const char* required[] = {"size", "intrinsics", "distortion", "rotation", "translation"};
    for (const char* k : required)
      if (!fields_seen.count(k))
        throw std::runtime_error(where(record_line) + "camera '" + calib.views.back().image +
                                 "' has no '" + k + "' line");
    const CameraView& v = calib.views.back();
    if (auto p = rotation_problem(v.R))
      throw std::runtime_error(where(fields_seen["rotation"]) + "camera '" + v.image + "': " + *p);
  };
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    auto toks = split_ws(line);
    if (toks.empty() || toks[0][0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (!header) {
      if (toks.size() != 2 || toks[0] != kMagic || toks[1] != std::to_string(kVersion))
        throw std::runtime_error(where(line_no) + "expected the header line '" + kMagic + " " +
                                 std::to_string(kVersion) + "'");
      header = true;
      continue;
    }
    const std::string key(toks[0]);
    if (key == "camera") {
      finish_record();
      std::size_t start = line.find("camera") + 6;
      while (start < line.size() && (line[start] == ' ' || line[start] == '\t')) ++start;
      std::string_view name = line.substr(std::min(start, line.size()));
      while (!name.empty() && (name.back() == ' ' || name.back() == '\t' || name.back() == '\r'))
        name.remove_suffix(1);
      if (name.empty()) throw std::runtime_error(where(line_no) + "'camera' needs an image file name");
      if (calib.views.size() == static_cast<std::size_t>(kMaxCameras))
        throw std::runtime_error(where(line_no) + "more than " + std::to_string(kMaxCameras) +
                                 " 'camera' records (the most a rig may have, kMaxCameras): "
                                 "is the file damaged, or two captures joined?");
      calib.views.emplace_back();
      calib.views.back().image = std::string(name);
      fields_seen.clear();
      record_line = line_no;
      continue;
    }
    if (calib.views.empty())
      throw std::runtime_error(where(line_no) + "'" + key + "' before the first 'camera' line");
    static const std::map<std::string, std::size_t> counts = {
        {"size", 2}, {"intrinsics", 5}, {"distortion", 5}, {"rotation", 9}, {"translation", 3}};
    auto c = counts.find(key);
    if (c == counts.end())
      throw std::runtime_error(where(line_no) + "unknown keyword '" + key +
                               "' (expected camera, size, intrinsics, distortion, rotation, "
                               "translation)");
    if (!fields_seen.emplace(key, line_no).second)
      throw std::runtime_error(where(line_no) + "second '" + key + "' line for camera '" +
                               calib.views.back().image + "'");
    if (toks.size() != c->second + 1)
      throw std::runtime_error(where(line_no) + "'" + key + "' needs " +
                               std::to_string(c->second) + " numbers, found " +
                               std::to_string(toks.size() - 1));
    double vals[9];
    for (std::size_t i = 0; i < c->second; ++i) {
      std::string_view tk = toks[i + 1];
      const char* b = tk.data();
      if (*b == '+') ++b;
      auto [p, ec] = std::from_chars(b, tk.data() + tk.size(), vals[i]);
      if (ec != std::errc() || p != tk.data() + tk.size() || !std::isfinite(vals[i]))
        throw std::runtime_error(where(line_no) + "'" + key + "' value " + std::to_string(i + 1) +
                                 " = '" + std::string(tk) + "' is not a finite number");
    }
    CameraView& v = calib.views.back();
    if (key == "size") {
      if (vals[0] != std::floor(vals[0]) || vals[1] != std::floor(vals[1]) || vals[0] < 1 ||
          vals[1] < 1 || vals[0] > 1e6 || vals[1] > 1e6)
        throw std::runtime_error(where(line_no) + "'size' needs two positive integers");
      v.width = static_cast<int>(vals[0]);
      v.height = static_cast<int>(vals[1]);
    } else if (key == "intrinsics") {
      if (auto p = focal_problem(vals[0], vals[1])) throw std::runtime_error(where(line_no) + *p);
      v.fx = vals[0], v.fy = vals[1], v.cx = vals[2], v.cy = vals[3], v.skew = vals[4];
    } else if (key == "distortion") {
      v.k1 = vals[0], v.k2 = vals[1], v.p1 = vals[2], v.p2 = vals[3], v.k3 = vals[4];
    } else if (key == "rotation") {
      for (int i = 0; i < 9; ++i) v.R(i / 3, i % 3) = vals[i];
    } else {
      v.t = Eigen::Vector3d(vals[0], vals[1], vals[2]);
    }
    if (end == text.size()) break;
  }
  if (!header) throw std::runtime_error(file + ": empty file (expected '" + kMagic + " 1')");
  finish_record();
  if (calib.views.empty()) throw std::runtime_error(file + ": no 'camera' record");
  return calib;
}

Calibration ReadCalibFile(const std::string& path) {
  // Refused before reading: the whole file is read into memory, its size bounds that.
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxCalibrationBytes)
    throw std::runtime_error(path + ": " + std::to_string(bytes) + " bytes, more than a calibration of " +
                             std::to_string(kMaxCameras) + " cameras takes (limit " +
                             std::to_string(kMaxCalibrationBytes >> 20) +
                             " MB, kMaxCalibrationBytes): is it the right file?");
  return parse_calibration(read_file(path), path);
}

}  // namespace lfm
