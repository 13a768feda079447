#include "ref/scene/case.h"

#include "ref/base/files.h"
#include "ref/scene/calibration.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

namespace lfm {
namespace {

using nlohmann::json;

// Image sizes above this are refused: a typo (51200) would otherwise allocate gigabytes.
constexpr int kMaxImageSide = 16384;

struct Reader {
  std::string file;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(file + ": key '" + key + "': " + what);
  }

  void only_keys(const json& j, const std::string& key, std::set<std::string> allowed) const {
    if (!j.is_object()) fail(key, "expected an object");
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!allowed.count(it.key()))
        fail(key.empty() ? it.key() : key + "." + it.key(), "unknown key (misspelt?)");
  }

  double number(const json& j, const std::string& key) const {
    if (!j.is_number()) fail(key, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }
  double positive(const json& j, const std::string& key) const {
    const double v = number(j, key);
    if (!(v > 0)) fail(key, "expected a positive number");
    return v;
  }
  int integer(const json& j, const std::string& key, int lo, int hi) const {
    if (!j.is_number_integer()) fail(key, "expected an integer");
    const long long v = j.get<long long>();
    if (v < lo || v > hi)
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  Eigen::Vector3d vec3(const json& j, const std::string& key) const {
    if (!j.is_array() || j.size() != 3) fail(key, "expected an array of 3 numbers");
    return {number(j[0], key + "[0]"), number(j[1], key + "[1]"), number(j[2], key + "[2]")};
  }
  Eigen::Vector3d colour(const json& j, const std::string& key) const {
    Eigen::Vector3d c = j.is_number() ? Eigen::Vector3d::Constant(number(j, key)) : vec3(j, key);
    if ((c.array() < 0).any()) fail(key, "colours must not be negative");
    return c;
  }
  std::string string(const json& j, const std::string& key) const {
    if (!j.is_string()) fail(key, "expected a string");
    return j.get<std::string>();
  }
  bool boolean(const json& j, const std::string& key) const {
    if (!j.is_boolean()) fail(key, "expected true or false");
    return j.get<bool>();
  }

  CameraSpec camera(const json& j, const std::string& key, bool named) const {
    only_keys(j, key, {"name", "position", "target", "up", "fov_deg", "width", "height"});
    CameraSpec c;
    if (named) {
      if (!j.contains("name")) fail(key + ".name", "missing (render cameras need a name)");
      c.name = string(j["name"], key + ".name");
    } else if (j.contains("name")) {
      c.name = string(j["name"], key + ".name");
    }
    if (!j.contains("position")) fail(key + ".position", "missing");
    c.position = vec3(j["position"], key + ".position");
    if (j.contains("target")) c.target = vec3(j["target"], key + ".target");
    if (j.contains("up")) {
      c.up = vec3(j["up"], key + ".up");
      if (!(c.up->norm() > 0)) fail(key + ".up", "must not be the zero vector");
    }
    if (j.contains("fov_deg")) {
      c.fov_deg = number(j["fov_deg"], key + ".fov_deg");
      if (auto p = fov_problem(*c.fov_deg)) fail(key + ".fov_deg", *p);
    }
    if (j.contains("width")) c.width = integer(j["width"], key + ".width", 1, kMaxImageSide);
    if (j.contains("height")) c.height = integer(j["height"], key + ".height", 1, kMaxImageSide);
    return c;
  }
};

}  // namespace

Case read_case(const std::string& path) {
  Reader r{path};
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::exception& e) {  // a syntax error, or a number beyond double (out_of_range 406)
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
  r.only_keys(j, "", {"name", "mesh", "background", "material", "rig", "render_cameras",
                      "description", "modelling"});
  Case c;
  c.file = path;
  c.name = j.contains("name") ? r.string(j["name"], "name")
                              : std::filesystem::path(path).stem().string();
  if (!j.contains("mesh")) r.fail("mesh", "missing (path of the mesh, relative to the case file)");
  const std::filesystem::path mesh = r.string(j["mesh"], "mesh");
  c.mesh_path = (mesh.is_absolute() ? mesh : std::filesystem::path(path).parent_path() / mesh)
                    .lexically_normal()
                    .string();
  if (!std::filesystem::exists(c.mesh_path))
    r.fail("mesh", "file " + c.mesh_path + " does not exist");
  if (j.contains("background")) c.background = r.colour(j["background"], "background");

  if (!j.contains("material")) r.fail("material", "missing");
  const json& m = j["material"];
  r.only_keys(m, "material", {"albedo", "ambient", "gloss", "lights", "self_shadowing"});
  Material& mat = c.material;
  if (m.contains("albedo")) {
    const json& a = m["albedo"];
    r.only_keys(a, "material.albedo", {"pattern", "a", "b", "scale"});
    if (a.contains("pattern")) {
      try {
        mat.pattern = albedo_pattern_from_name(r.string(a["pattern"], "material.albedo.pattern"));
      } catch (const std::invalid_argument& e) {
        r.fail("material.albedo.pattern", e.what());
      }
    }
    if (a.contains("a")) mat.albedo_a = r.colour(a["a"], "material.albedo.a");
    if (a.contains("b")) mat.albedo_b = r.colour(a["b"], "material.albedo.b");
    if (a.contains("scale")) mat.pattern_scale = r.positive(a["scale"], "material.albedo.scale");
  }
  if (m.contains("ambient")) mat.ambient = r.colour(m["ambient"], "material.ambient");
  if (m.contains("gloss")) {
    const json& g = m["gloss"];
    r.only_keys(g, "material.gloss", {"model", "specular", "shininess", "roughness"});
    if (g.contains("model")) {
      try {
        mat.gloss = gloss_model_from_name(r.string(g["model"], "material.gloss.model"));
      } catch (const std::invalid_argument& e) {
        r.fail("material.gloss.model", e.what());
      }
    }
    if (g.contains("specular")) mat.specular = r.colour(g["specular"], "material.gloss.specular");
    if (g.contains("shininess"))
      mat.shininess = r.positive(g["shininess"], "material.gloss.shininess");
    if (g.contains("roughness"))
      mat.roughness = r.positive(g["roughness"], "material.gloss.roughness");
  }
  if (m.contains("lights")) {
    if (!m["lights"].is_array()) r.fail("material.lights", "expected an array");
    for (std::size_t i = 0; i < m["lights"].size(); ++i) {
      const std::string key = "material.lights[" + std::to_string(i) + "]";
      const json& l = m["lights"][i];
      r.only_keys(l, key, {"position", "intensity"});
      PointLight pl;
      if (!l.contains("position")) r.fail(key + ".position", "missing");
      pl.position = r.vec3(l["position"], key + ".position");
      if (l.contains("intensity")) pl.intensity = r.colour(l["intensity"], key + ".intensity");
      mat.lights.push_back(pl);
    }
  }
  if (m.contains("self_shadowing"))
    mat.self_shadowing = r.boolean(m["self_shadowing"], "material.self_shadowing");

  if (!j.contains("rig")) r.fail("rig", "missing");
  const json& g = j["rig"];
  r.only_keys(g, "rig", {"layout", "count", "distance", "target", "up", "fov_deg", "width",
                         "height", "cameras"});
  RigSpec& rig = c.rig;
  const std::string layout = g.contains("layout") ? r.string(g["layout"], "rig.layout") : "sphere";
  if (layout == "sphere") rig.layout = RigLayout::sphere;
  else if (layout == "hemisphere") rig.layout = RigLayout::hemisphere;
  else if (layout == "list") rig.layout = RigLayout::list;
  else r.fail("rig.layout", "expected \"sphere\", \"hemisphere\" or \"list\"");
  if (g.contains("target")) rig.target = r.vec3(g["target"], "rig.target");
  if (g.contains("up")) {
    rig.up = r.vec3(g["up"], "rig.up");
    if (!(rig.up.norm() > 0)) r.fail("rig.up", "must not be the zero vector");
    rig.up.normalize();
  }
  if (!g.contains("fov_deg")) r.fail("rig.fov_deg", "missing");
  rig.fov_deg = r.number(g["fov_deg"], "rig.fov_deg");
  if (auto p = fov_problem(rig.fov_deg)) r.fail("rig.fov_deg", *p);
  if (!g.contains("width") || !g.contains("height")) r.fail("rig.width", "width and height needed");
  rig.width = r.integer(g["width"], "rig.width", 1, kMaxImageSide);
  rig.height = r.integer(g["height"], "rig.height", 1, kMaxImageSide);
  if (rig.layout == RigLayout::list) {
    if (!g.contains("cameras") || !g["cameras"].is_array() || g["cameras"].empty())
      r.fail("rig.cameras", "layout \"list\" needs a non-empty array of cameras");
    for (std::size_t i = 0; i < g["cameras"].size(); ++i)
      rig.cameras.push_back(
          r.camera(g["cameras"][i], "rig.cameras[" + std::to_string(i) + "]", false));
    rig.count = static_cast<int>(rig.cameras.size());
  } else {
    if (g.contains("cameras")) r.fail("rig.cameras", "only for layout \"list\"");
    if (!g.contains("count")) r.fail("rig.count", "missing");
    rig.count = r.integer(g["count"], "rig.count", 1, kMaxCameras);
    if (!g.contains("distance")) r.fail("rig.distance", "missing");
    rig.distance = r.positive(g["distance"], "rig.distance");
  }
  if (j.contains("render_cameras")) {
    if (!j["render_cameras"].is_array()) r.fail("render_cameras", "expected an array");
    std::set<std::string> names;
    for (std::size_t i = 0; i < j["render_cameras"].size(); ++i) {
      const std::string key = "render_cameras[" + std::to_string(i) + "]";
      CameraSpec cs = r.camera(j["render_cameras"][i], key, true);
      if (!names.insert(cs.name).second) r.fail(key + ".name", "duplicate name '" + cs.name + "'");
      c.render_cameras.push_back(cs);
    }
  }
  if (j.contains("modelling")) {
    const json& m = j["modelling"];
    if (!m.is_object()) r.fail("modelling", "expected an object");
    r.only_keys(m, "modelling", {"target_psnr", "max_rank", "view_res", "compress"});
    if (!m.contains("target_psnr") && !m.contains("view_res") && !m.contains("compress"))
      r.fail("modelling", "needs target_psnr (adaptive rank), view_res (view-map resolution) or compress");
    if (m.contains("compress")) {
      const json& v = m["compress"];
      // The modes of ref/bundle/compress.h (a later layer, so named here again; the VQ modes
      // and quant and pack with their defaults).
      if (!v.is_string() || (v != "bc1" && v != "vq" && v != "vq+bc1" && v != "quant" && v != "pack"))
        r.fail("modelling.compress",
               "must be \"bc1\", \"vq\", \"vq+bc1\", \"quant\" or \"pack\" (lfm process --compress)");
      c.modelling.compress = v.get<std::string>();
    }
    if (m.contains("target_psnr")) {
      c.modelling.target_psnr = r.number(m["target_psnr"], "modelling.target_psnr");
      if (!(c.modelling.target_psnr > 0 && c.modelling.target_psnr <= 200))
        r.fail("modelling.target_psnr", "must be in (0, 200] dB");
    }
    if (m.contains("max_rank")) {
      if (!m.contains("target_psnr")) r.fail("modelling.max_rank", "needs target_psnr");
      c.modelling.max_rank = r.integer(m["max_rank"], "modelling.max_rank", 1, 16);
    }
    if (m.contains("view_res")) {
      const json& v = m["view_res"];
      if (v.is_string() && v.get<std::string>() == "auto") c.modelling.view_resolution = kCaseViewResolutionAuto;
      else if (v.is_number_integer() && (v == 8 || v == 16 || v == 32)) c.modelling.view_resolution = v.get<int>();
      else r.fail("modelling.view_res", "must be 8, 16, 32 or \"auto\"");
    }
  }
  return c;
}

}  // namespace lfm
