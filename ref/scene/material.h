// Analytic, view-dependent materials for the emulated scanner and for ground truth: the light
// field of a captured object is this function evaluated at each surface point and direction.
//
//   L(p, v) = ambient * albedo(p)
//           + sum over lights i visible from p:  E_i(p) * (n . l_i) * (albedo(p) / pi + f_s(l_i, v))
//   E_i(p)  = intensity_i / |light_i - p|^2            (point light, inverse-square falloff)
//
// in linear radiance (the scanner encodes to sRGB afterwards, see image_io.h). Lights are fixed
// to the object (object coordinates), so the light field is static, as LFM requires.
//
// Glossy lobes f_s (n = unit shading normal, l = unit direction to the light, v = unit
// direction to the camera, h = normalize(l + v)):
//   none:         0
//   blinn-phong:  ks * (e + 8) / (8 pi) * (n . h)^e       (energy-normalized Blinn-Phong,
//                 Akenine-Moller et al., Real-Time Rendering 3rd ed., eq. 7.49)
//   ward:         ks / (4 pi a^2 sqrt((n . l)(n . v))) * exp(-tan^2(theta_h) / a^2)
//                 (isotropic Ward 1992, "Measuring and modeling anisotropic reflection", eq. 4)
// Facing (which side of the surface is lit and seen) is decided on the geometric normal: the
// caller passes the shading normal n of the side the camera sees (the scanner flips the
// interpolated normal with the face, capture.h). The interpolated normal's dot products are
// then clamped, never tested: a light with n . l <= 0 contributes nothing (n . l clamped at
// 0, so radiance falls continuously to the shading terminator), and n . v, which can be <= 0
// near a silhouette where the interpolated normal turns away from the camera although the
// face looks at it, is used only in Ward's normalization, clamped at kMinViewCosine. So the
// radiance is continuous up to the silhouette: there is no dark rim where the interpolated
// normal crosses n . v = 0 (an earlier rule returned ambient light only there, a modelling
// discontinuity of the ground truth that no light field can follow; issue 11).
//
// Procedural albedo (a function of the object-space position p, so it sticks to the surface):
//   sines:    t = 0.5 + 0.5 sin(2 pi x / s) sin(2 pi y / s) sin(2 pi z / s);  albedo = a + t (b - a)
//   checker:  3D checkerboard of cell size s: with q = p / s + o, floor(qx) + floor(qy) + floor(qz)
//             even -> a, odd -> b; o = (0.2763932, 0.3090170, 0.1708204) keeps cell boundaries
//             off planes at round coordinates
//   constant: a
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace lfm {

// Lower bound of n . v in Ward's 1 / sqrt((n . l)(n . v)) (which diverges at grazing view):
// cos 84.3 degrees, where the lobe's normalization reaches about 3x its normal-incidence value.
inline constexpr double kMinViewCosine = 0.1;

struct PointLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // object coordinates
  Eigen::Vector3d intensity = Eigen::Vector3d::Ones();  // RGB, linear
};

enum class AlbedoPattern { constant, sines, checker };
enum class GlossModel { none, blinn_phong, ward };

struct Material {
  AlbedoPattern pattern = AlbedoPattern::sines;
  Eigen::Vector3d albedo_a{0.6, 0.6, 0.6}, albedo_b{0.2, 0.2, 0.2};
  double pattern_scale = 1.0;                    // s above, object units
  Eigen::Vector3d ambient{0.0, 0.0, 0.0};        // RGB radiance multiplier
  GlossModel gloss = GlossModel::none;
  Eigen::Vector3d specular{0.0, 0.0, 0.0};       // ks, RGB
  double shininess = 32.0;                       // Blinn-Phong exponent e
  double roughness = 0.2;                        // Ward alpha a
  std::vector<PointLight> lights;
  bool self_shadowing = false;                   // lights blocked by the object itself
};

Eigen::Vector3d albedo_at(const Material& m, const Eigen::Vector3d& p);

// Linear RGB radiance leaving point p (unit normal n) toward unit direction `to_camera`.
// light_visible[i] says whether light i reaches p (all true without self-shadowing); pass an
// empty vector for "all visible".
Eigen::Vector3d shade(const Material& m, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                      const Eigen::Vector3d& to_camera, const std::vector<char>& light_visible);

// Names used by case files ("sines", "checker", "constant"; "none", "blinn-phong", "ward").
AlbedoPattern albedo_pattern_from_name(const std::string& name);
GlossModel gloss_model_from_name(const std::string& name);

}  // namespace lfm
