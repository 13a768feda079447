#include "ref/scanner/capture.h"

#include "raster/parallel.h"
#include "ref/base/files.h"
#include "ref/base/progress.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <new>
#include <stdexcept>
#include <utility>

namespace lfm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Ray (origin o, direction d) against triangle (a, b, c): Moller & Trumbore 1997. Returns the
// barycentrics of the hit (clamped into the triangle: the rasterizer found the sample inside,
// so only rounding can put it outside).
Eigen::Vector3d ray_barycentrics(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                 const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (det == 0) return {1.0 / 3, 1.0 / 3, 1.0 / 3};  // edge-on: any point of it
  const Eigen::Vector3d tv = o - a;
  double u = tv.dot(pv) / det;
  const Eigen::Vector3d qv = tv.cross(e1);
  double v = d.dot(qv) / det;
  u = std::clamp(u, 0.0, 1.0);
  v = std::clamp(v, 0.0, 1.0);
  if (u + v > 1) {
    const double s = u + v;
    u /= s;
    v /= s;
  }
  return {1 - u - v, u, v};
}

constexpr const char* kCaptureCalibrationFile = "calibration.txt";
// Memory of one view while it is rendered: the surface-id buffer (a triangle index and a
// double depth per sample), the double RGB image and its coverage count, then the 8-bit one.
constexpr double kViewBytesPerPixel =
    static_cast<double>(kSupersamplePattern.size()) * (sizeof(std::int32_t) + sizeof(double)) +
    3.0 * sizeof(double) + 1.0 + 3.0;

std::string view_image_name(int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "images/view_%04d.png", i);
  return buf;
}

Eigen::Vector3d rig_target(const Case& c, const Mesh& mesh) {
  return c.rig.target ? *c.rig.target : bounds(mesh).center();
}

// `what` names the camera in messages: "render camera 'front'", "rig camera 3".
CameraView spec_camera(const Case& c, const Mesh& mesh, const CameraSpec& s, const std::string& what) {
  const Eigen::Vector3d target = s.target ? *s.target : rig_target(c, mesh);
  const Eigen::Vector3d up = s.up ? *s.up : c.rig.up;
  const double fov = s.fov_deg ? *s.fov_deg : c.rig.fov_deg;
  const int w = s.width ? *s.width : c.rig.width, h = s.height ? *s.height : c.rig.height;
  if (auto p = look_at_problem(s.position, target, up, fov, w, h))
    throw std::runtime_error(c.file + ": " + what + ": " + p->what);
  return look_at_camera(s.position, target, up, fov, w, h);
}

std::string rig_camera_name(const CameraSpec& s, std::size_t i) {
  return "rig camera " + std::to_string(i) + (s.name.empty() ? "" : " ('" + s.name + "')");
}

}  // namespace

Scene make_scene(const Case& c, MeshReport* mesh_report) {
  Scene s;
  s.mesh = ParseSDF(c.mesh_path, mesh_report);
  s.frames = GenVerInfo(s.mesh);
  s.material = c.material;
  s.background = c.background;
  if (c.material.self_shadowing && !c.material.lights.empty())
    s.shadows = std::make_shared<OcclusionTester>(s.mesh);
  s.shadow_offset = kShadowRayOffset * bounds(s.mesh).diagonal();
  return s;
}

EncodedImage render_view(const Scene& scene, const CameraView& view, PixelSampling sampling) {
  if (view.has_distortion())
    throw std::runtime_error("render_view: camera '" + view.image +
                             "' has lens distortion; the scanner renders pinhole cameras only");
  thread_local SurfaceIdBuffer ids;  // scratch only: fully rewritten for every view
  const std::span<const std::array<double, 2>> pattern =
      sampling == PixelSampling::supersampled
          ? std::span<const std::array<double, 2>>(kSupersamplePattern)
          : std::span<const std::array<double, 2>>(kPixelCentrePattern);
  render_surface_ids(scene.mesh, view, pattern, ids);
  const Eigen::Vector3d C = view.center();
  const Eigen::Matrix3d Rt = view.R.transpose();
  const Mesh& m = scene.mesh;
  const std::size_t nl = scene.material.lights.size();
  std::vector<char> lit(nl, 1);
  EncodedImage img;
  img.width = view.width;
  img.height = view.height;
  img.rgb.resize(static_cast<std::size_t>(view.width) * view.height * 3);
  img.samples = ids.samples;
  img.coverage.assign(static_cast<std::size_t>(view.width) * view.height, 0);
  // A pixel whose samples all miss the mesh (most of a photograph) gets the background,
  // averaged and encoded exactly as the loop below would: computed once per view.
  std::array<double, 3> background_encoded{};
  {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int s = 0; s < ids.samples; ++s) sum += scene.background;
    const Eigen::Vector3d avg = sum / ids.samples;
    for (int k = 0; k < 3; ++k) background_encoded[k] = srgb_encode(avg[k]);
  }
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      double* out = &img.rgb[(static_cast<std::size_t>(y) * view.width + x) * 3];
      const std::int32_t* pixel_ids = &ids.triangle[ids.index(x, y, 0)];
      if (std::all_of(pixel_ids, pixel_ids + ids.samples, [](std::int32_t t) { return t < 0; })) {
        for (int k = 0; k < 3; ++k) out[k] = background_encoded[k];
        continue;
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int s = 0; s < ids.samples; ++s) {
        const std::int32_t t = ids.triangle[ids.index(x, y, s)];
        if (t < 0) {
          sum += scene.background;
          continue;
        }
        ++img.coverage[static_cast<std::size_t>(y) * view.width + x];
        const double yn = (y + pattern[s][1] - view.cy) / view.fy;
        const double xn = (x + pattern[s][0] - view.cx - view.skew * yn) / view.fx;
        const Eigen::Vector3d d = Rt * Eigen::Vector3d(xn, yn, 1.0);
        const auto& tri = m.triangles[t];
        const Eigen::Vector3d b =
            ray_barycentrics(C, d, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]);
        const Eigen::Vector3d P =
            b[0] * m.vertices[tri[0]] + b[1] * m.vertices[tri[1]] + b[2] * m.vertices[tri[2]];
        Eigen::Vector3d n = b[0] * scene.frames.normals[tri[0]] +
                            b[1] * scene.frames.normals[tri[1]] +
                            b[2] * scene.frames.normals[tri[2]];
        Eigen::Vector3d fn = scene.frames.face_normals[t];
        const Eigen::Vector3d to_cam = (C - P).normalized();
        if (fn.dot(to_cam) < 0) {  // the back side: a two-sided surface
          n = -n;
          fn = -fn;
        }
        const double len = n.norm();
        n = len > 0 ? Eigen::Vector3d(n / len) : fn;
        if (scene.shadows) {
          for (std::size_t i = 0; i < nl; ++i) {
            const Eigen::Vector3d& L = scene.material.lights[i].position;
            const double side = fn.dot(L - P) >= 0 ? 1.0 : -1.0;
            lit[i] = !scene.shadows->segment_blocked(P + side * scene.shadow_offset * fn, L);
          }
        }
        sum += shade(scene.material, P, n, to_cam, lit);
      }
      const Eigen::Vector3d avg = sum / ids.samples;
      for (int k = 0; k < 3; ++k) out[k] = srgb_encode(avg[k]);
    }
  return img;
}

ImageU8 EncodedImage::to_u8() const {
  ImageU8 q{width, height, 3, {}};
  q.pixels.resize(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    // std::lround of v in [0, 255] (round half away from zero), without the library call:
    // v - floor(v) is exact for such v.
    const double v = std::clamp(rgb[i], 0.0, 1.0) * 255.0;
    const int whole = static_cast<int>(v);
    q.pixels[i] = static_cast<std::uint8_t>(whole + (v - whole >= 0.5 ? 1 : 0));
  }
  return q;
}

Image EncodedImage::to_float() const {
  Image f{width, height, 3, {}};
  f.pixels.resize(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) f.pixels[i] = static_cast<float>(rgb[i]);
  return f;
}

std::vector<CameraView> rig_cameras(const Case& c, const Mesh& mesh) {
  std::vector<CameraView> views;
  const RigSpec& rig = c.rig;
  if (rig.layout == RigLayout::list) {
    for (std::size_t i = 0; i < rig.cameras.size(); ++i)
      views.push_back(spec_camera(c, mesh, rig.cameras[i], rig_camera_name(rig.cameras[i], i)));
  } else {
    const Eigen::Vector3d target = rig_target(c, mesh);
    const Eigen::Vector3d up = rig.up;
    const Eigen::Vector3d e1 = tangent_for_normal(up, 0);
    const Eigen::Vector3d e2 = up.cross(e1);
    const double golden = kPi * (3 - std::sqrt(5.0));
    const int n = rig.count;
    for (int i = 0; i < n; ++i) {
      const double z = rig.layout == RigLayout::sphere ? 1 - (2.0 * i + 1) / n : 1 - (i + 0.5) / n;
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      const double phi = golden * i;
      const Eigen::Vector3d dir = r * std::cos(phi) * e1 + r * std::sin(phi) * e2 + z * up;
      views.push_back(look_at_camera(target + rig.distance * dir, target, up, rig.fov_deg,
                                     rig.width, rig.height));
    }
  }
  for (std::size_t i = 0; i < views.size(); ++i) views[i].image = view_image_name(static_cast<int>(i));
  return views;
}

CameraView find_camera(const Case& c, const Mesh& mesh, const std::string& key) {
  for (const auto& s : c.render_cameras)
    if (s.name == key) {
      CameraView v = spec_camera(c, mesh, s, "render camera '" + s.name + "'");
      v.image = s.name;
      return v;
    }
  if (!key.empty() && std::all_of(key.begin(), key.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    const long long i = std::stoll(key);
    if (i < c.rig.count) return rig_cameras(c, mesh)[static_cast<std::size_t>(i)];
    throw std::runtime_error(c.file + ": rig camera index " + key + " out of range (the rig has " +
                             std::to_string(c.rig.count) + " cameras)");
  }
  std::string names;
  for (const auto& s : c.render_cameras) names += (names.empty() ? "" : ", ") + s.name;
  throw std::runtime_error(c.file + ": no render camera named '" + key + "' (render_cameras: " +
                           (names.empty() ? std::string("none") : names) +
                           "; or give a rig camera index 0.." + std::to_string(c.rig.count - 1) +
                           ")");
}

void check_case_cameras(const Case& c, const Mesh& mesh) {
  rig_cameras(c, mesh);
  for (const auto& s : c.render_cameras) find_camera(c, mesh, s.name);
}

CaptureStats capture(const Case& c, const std::string& out_dir, int threads, bool progress) {
  return capture(make_scene(c), c, out_dir, threads, progress);
}

CaptureStats capture(const Scene& scene, const Case& c, const std::string& out_dir, int threads,
                     bool progress, std::vector<ImageU8>* photographs) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  if (threads < 1) throw std::invalid_argument("capture: --threads must be at least 1");
  // Every camera first (render cameras too: a case with a bad one is refused before any work).
  check_case_cameras(c, scene.mesh);
  const std::vector<CameraView> views = rig_cameras(c, scene.mesh);
  const fs::path dir(out_dir);
  CreatedFolder created(dir);  // removed again, with what it holds, if the capture fails
  {
    // calibration.txt marks a complete capture: an old one goes first, so that a capture that
    // fails part way never looks complete.
    fs::remove(dir / kCaptureCalibrationFile);
    fs::create_directories(dir / "images");
    write_obj(scene.mesh, (dir / "mesh.obj").string());
    if (photographs) photographs->assign(views.size(), ImageU8{});
    Progress bar("capture", static_cast<long>(views.size()), "views", progress);
    parallel_for(static_cast<int>(views.size()), threads, [&](int i) {
      try {
        ImageU8 q = render_view(scene, views[i]).to_u8();
        write_image((dir / views[i].image).string(), q);
        if (photographs) (*photographs)[i] = std::move(q);  // each view its own slot
      } catch (const std::bad_alloc&) {
        const CameraView& v = views[i];
        const double mb = static_cast<double>(v.width) * v.height * kViewBytesPerPixel / (1 << 20);
        char what[256];
        std::snprintf(what, sizeof what,
                      "out of memory rendering view %d: %dx%d pixels need about %.0f MB per view "
                      "and thread (threads: %d); lower rig.width and rig.height, or --threads",
                      i, v.width, v.height, mb, threads);
        throw std::runtime_error(c.file + ": " + what);
      }
    }, [&](int done) { bar.update(done); });
    Calibration calib;
    calib.views = views;
    WriteCalibFile(calib, (dir / kCaptureCalibrationFile).string());
  }
  created.keep();
  CaptureStats st;
  st.views = static_cast<int>(views.size());
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

void write_truth(const Scene& scene, const CameraView& view, const std::string& path,
                 PixelSampling sampling) {
  const EncodedImage img = render_view(scene, view, sampling);
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == ".exr" || ext == ".hdr" || ext == ".tif" || ext == ".tiff")
    write_image(path, img.to_float());
  else
    write_image(path, img.to_u8());
}

}  // namespace lfm
