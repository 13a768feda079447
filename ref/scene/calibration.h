// Stage ReadCalibFile: the cameras that took the photographs, one record per image.
//
// Camera convention (used by every stage, OpenCV's, since the distortion model is OpenCV's):
//   world -> camera:  X_cam = R * X_world + t     (camera centre C = -R^T t)
//   the camera looks down +z_cam; x_cam points right in the image, y_cam down.
//   normalized coordinates (x, y) = (X_cam.x / X_cam.z, X_cam.y / X_cam.z)
//   lens distortion (Brown-Conrady as in OpenCV / Bouguet's toolbox), r^2 = x^2 + y^2:
//     radial = 1 + k1 r^2 + k2 r^4 + k3 r^6
//     xd = x radial + 2 p1 x y + p2 (r^2 + 2 x^2)
//     yd = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y
//   pixel coordinates: u = fx xd + skew yd + cx,  v = fy yd + cy
//     (skew in pixels: Bouguet's alpha_c equals skew / fx)
//   pixel (i, j) (column i, row j, row 0 at the top of the file) has its centre at (u, v) =
//   (i, j); the image covers [-0.5, W - 0.5] x [-0.5, H - 0.5].
//
// File format (text, UTF-8, '#' starts a comment line, blank lines ignored):
//   lfm-calibration 1
//   camera <image file name, rest of the line; relative to the calibration file's folder>
//   size <width> <height>
//   intrinsics <fx> <fy> <cx> <cy> <skew>
//   distortion <k1> <k2> <p1> <p2> <k3>
//   rotation <r00> <r01> <r02> <r10> <r11> <r12> <r20> <r21> <r22>     (row-major R)
//   translation <tx> <ty> <tz>
//   camera ...                                     (next record)
// Each record has all five keyword lines once, in any order, after its `camera` line. The
// writer prints doubles with %.17g, which the reader (std::from_chars) parses back to the same
// bits, so write -> read is exact.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// |R^T R - I| entries above this reject a record: the writer prints 17 digits, so a real
// rotation is orthonormal to ~1e-15; 1e-6 still accepts rotations printed with 7 digits.
inline constexpr double kRotationOrthonormalTolerance = 1e-6;

// The most cameras a rig may have: a case's rig.count, calibration.txt's records, the views of
// a resampled light field. More is not a capture the later stages can hold in memory.
inline constexpr int kMaxCameras = 100000;
// The largest calibration.txt ReadCalibFile reads (checked before reading it): kMaxCameras
// records of the writer's ~650 bytes each, with room for long names and comments.
inline constexpr std::uintmax_t kMaxCalibrationBytes = std::uintmax_t{256} << 20;

struct CameraView {
  std::string image;  // as written in the file (relative to the calibration file's folder)
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, skew = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d center() const { return -R.transpose() * t; }
  Eigen::Vector3d to_camera(const Eigen::Vector3d& X) const { return R * X + t; }
  bool has_distortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  // Normalized (undistorted) coordinates -> distorted normalized coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;
  // Inverse of distort by fixed-point iteration (OpenCV's cvUndistortPoints scheme).
  Eigen::Vector2d undistort(const Eigen::Vector2d& xyd) const;
  // Normalized (undistorted) coordinates -> pixel coordinates, distortion applied.
  Eigen::Vector2d pixel_from_normalized(const Eigen::Vector2d& xy) const;
  // Pixel -> normalized (undistorted) coordinates.
  Eigen::Vector2d normalized_from_pixel(const Eigen::Vector2d& uv) const;
  // World point -> pixel; nullopt when the point is not in front of the camera (z <= 0).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& X) const;
  // Unit world-space direction of the ray through pixel (u, v).
  Eigen::Vector3d ray_direction(const Eigen::Vector2d& uv) const;
};

struct Calibration {
  std::vector<CameraView> views;
};

// Throws std::runtime_error naming the file and line (and what is wrong) on any bad input,
// also for more than kMaxCameras records or a file above kMaxCalibrationBytes.
Calibration ReadCalibFile(const std::string& path);
Calibration parse_calibration(const std::string& text, const std::string& file_name);
std::string format_calibration(const Calibration& calib);
// Atomic (temporary name, then rename).
void WriteCalibFile(const Calibration& calib, const std::string& path);

// ---- The camera checks every reader and every command applies ------------------------------
// The calibration reader, the case reader, the bundle reader and the commands that take a
// camera on the command line (render, export-draws: --look-at, --fov, --size) refuse the same
// cameras through these functions; each says which part is wrong, so that the caller can name
// its own line, key or option.

// A look-at camera's horizontal field of view must lie in (0, kMaxFovDeg) degrees (at 180 the
// focal length is 0).
inline constexpr double kMaxFovDeg = 179;

enum class CameraPart : std::uint8_t {
  position,  // the eye (and the target): they coincide, or are not finite
  up,        // the up vector: zero, not finite, or parallel to the view direction
  fov,       // the field of view
  size,      // width or height below 1
  focal,     // fx or fy not positive, or an intrinsic not finite
  rotation,  // R not orthonormal with determinant +1 (kRotationOrthonormalTolerance)
  translation  // t not finite
};
std::string_view to_string(CameraPart part);  // "position", "up", "fov", ...

struct CameraProblem {
  CameraPart part = CameraPart::position;
  std::string what;  // e.g. "the up vector is parallel to the view direction"
};

// Why look_at_camera(eye, target, up, fov_x_deg, width, height) would be no usable camera.
std::optional<CameraProblem> look_at_problem(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                             const Eigen::Vector3d& up, double fov_x_deg,
                                             int width, int height);
// Why a camera (as read from a file) is no usable camera: its size, intrinsics, rotation or
// translation (distortion is any finite set of coefficients).
std::optional<CameraProblem> camera_problem(const CameraView& view);
// The parts of camera_problem on their own: empty when fine.
std::optional<std::string> fov_problem(double fov_x_deg);
std::optional<std::string> focal_problem(double fx, double fy);
std::optional<std::string> rotation_problem(const Eigen::Matrix3d& R);

// A distortion-free pinhole camera at `eye` looking at `target`, image up along `up`
// (projected), horizontal field of view `fov_x_deg` across the full image width; principal
// point at the image centre ((W - 1) / 2, (H - 1) / 2), square pixels, no skew. Throws
// std::invalid_argument with look_at_problem's text for a camera it cannot make.
CameraView look_at_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up, double fov_x_deg, int width, int height);

}  // namespace lfm
