#include "ref/scene/material.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfm {
namespace {
constexpr double kPi = 3.14159265358979323846;
// Checker cells are shifted by these fractions of a cell so that their boundaries do not lie
// on planes at round coordinates (z = 0, z = 1), where rounding of the surface point would
// pick either cell at random and speckle a flat face.
const Eigen::Vector3d kCheckerOffset(0.2763932, 0.3090170, 0.1708204);
}

Eigen::Vector3d albedo_at(const Material& m, const Eigen::Vector3d& p) {
  switch (m.pattern) {
    case AlbedoPattern::constant:
      return m.albedo_a;
    case AlbedoPattern::sines: {
      const double w = 2 * kPi / m.pattern_scale;
      const double t =
          0.5 + 0.5 * std::sin(w * p.x()) * std::sin(w * p.y()) * std::sin(w * p.z());
      return m.albedo_a + t * (m.albedo_b - m.albedo_a);
    }
    case AlbedoPattern::checker: {
      const Eigen::Vector3d q = p / m.pattern_scale + kCheckerOffset;
      const long long c = static_cast<long long>(std::floor(q.x())) +
                          static_cast<long long>(std::floor(q.y())) +
                          static_cast<long long>(std::floor(q.z()));
      return (c & 1) ? m.albedo_b : m.albedo_a;
    }
  }
  return m.albedo_a;
}

Eigen::Vector3d shade(const Material& m, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                      const Eigen::Vector3d& v, const std::vector<char>& light_visible) {
  const Eigen::Vector3d albedo = albedo_at(m, p);
  Eigen::Vector3d out = m.ambient.cwiseProduct(albedo);
  // No facing test here: the caller shades the side of the surface it sees (the geometric
  // normal decides). n . v may be <= 0 on that side near a silhouette, where the interpolated
  // normal turns away; only Ward's normalization uses it, clamped (kMinViewCosine).
  const double nv = std::max(n.dot(v), kMinViewCosine);
  for (std::size_t i = 0; i < m.lights.size(); ++i) {
    if (!light_visible.empty() && !light_visible[i]) continue;
    const Eigen::Vector3d d = m.lights[i].position - p;
    const double dist2 = d.squaredNorm();
    if (!(dist2 > 0)) continue;
    const Eigen::Vector3d l = d / std::sqrt(dist2);
    const double nl = n.dot(l);
    if (!(nl > 0)) continue;
    double spec = 0.0;
    if (m.gloss != GlossModel::none) {
      const Eigen::Vector3d h = (l + v).normalized();
      const double nh = std::max(0.0, n.dot(h));
      if (m.gloss == GlossModel::blinn_phong) {
        spec = (m.shininess + 8) / (8 * kPi) * std::pow(nh, m.shininess);
      } else {
        const double a2 = m.roughness * m.roughness;
        const double nh2 = nh * nh;
        // tan^2(theta_h) = (1 - cos^2) / cos^2; the lobe is 0 where h is perpendicular to n.
        const double tan2 = nh2 > 0 ? (1 - nh2) / nh2 : 0;
        spec = nh2 > 0 ? std::exp(-tan2 / a2) / (4 * kPi * a2 * std::sqrt(nl * nv)) : 0.0;
      }
    }
    const Eigen::Vector3d brdf = albedo / kPi + spec * m.specular;
    out += (nl / dist2) * m.lights[i].intensity.cwiseProduct(brdf);
  }
  return out;
}

AlbedoPattern albedo_pattern_from_name(const std::string& s) {
  if (s == "constant") return AlbedoPattern::constant;
  if (s == "sines") return AlbedoPattern::sines;
  if (s == "checker") return AlbedoPattern::checker;
  throw std::invalid_argument("unknown albedo pattern '" + s + "' (use sines, checker or constant)");
}

GlossModel gloss_model_from_name(const std::string& s) {
  if (s == "none") return GlossModel::none;
  if (s == "blinn-phong") return GlossModel::blinn_phong;
  if (s == "ward") return GlossModel::ward;
  throw std::invalid_argument("unknown gloss model '" + s + "' (use none, blinn-phong or ward)");
}

}  // namespace lfm
