#include "ref/bundle/bundle.h"

#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/base/json_text.h"
#include "ref/bundle/atlas_files.h"
#include "ref/bundle/manifest_arrays.h"

#include <nlohmann/json.hpp>

#include "raster/atomic_file.h"
#include "raster/parallel.h"

#include <algorithm>
#include <cmath>
#include <regex>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

std::string_view to_string(Sign s) { return s == Sign::pos ? "pos" : "neg"; }

namespace {

const char* blend_name(raster::Blend b) {
  switch (b) {
    case raster::Blend::none: return "none";
    case raster::Blend::add: return "add";
    case raster::Blend::reverse_subtract: return "reverse_subtract";
  }
  return "none";
}

json camera_json(const NamedCamera& c) {
  const CameraView& v = c.view;
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.push_back(v.R(i, j));
  return {{"name", c.name}, {"width", v.width}, {"height", v.height}, {"fx", v.fx},
          {"fy", v.fy},     {"cx", v.cx},       {"cy", v.cy},         {"skew", v.skew},
          {"rotation", r},  {"translation", {v.t.x(), v.t.y(), v.t.z()}}};
}

// float/NAME.exr for NAME.png, NAME.ktx, NAME.vq, NAME.vqbc1 and NAME.lfmp alike.
std::string float_name(const std::string& atlas) { return "float/" + with_extension(atlas, ".exr"); }

// One file of an atlas: its PNG (float_file false) or its float/*.exr twin. The bytes of a
// compressed atlas are written as they are (a quant atlas's PNG too, Atlas::stored).
void write_atlas_file(const Atlas& a, const fs::path& dir, bool float_file) {
  if (!float_file && (a.format != AtlasFormat::png || !a.stored.empty())) {
    write_file_atomic(dir / a.file, a.format == AtlasFormat::bc1 ? ktx_bc1_bytes(a.width, a.height, a.bc1) : a.stored);
    return;
  }
  // The atlas's own texels, not a copy (the surface atlases are the largest images written).
  if (!float_file) {
    write_image((dir / a.file).string(), a.width, a.height, 3, a.rgb.data());
    return;
  }
  if (a.values.empty())
    throw std::runtime_error("write_bundle: " + a.file + " has no float values to write");
  write_image((dir / float_name(a.file)).string(), a.width, a.height, 3, a.values.data());
}

// Reading with the manifest's name in every message.
struct Reader {
  std::string file;
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw std::runtime_error(file + ": " + field + ": " + what);
  }
  const json& get(const json& j, const char* key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key)) fail(where + key, "missing");
    return j.at(key);
  }
  int integer(const json& j, const std::string& field, int lo, int hi) const {
    if (!j.is_number_integer()) fail(field, "expected an integer");
    const long long v = j.get<long long>();
    if (v < lo || v > hi)
      fail(field, std::to_string(v) + " outside [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  double number(const json& j, const std::string& field) const {
    if (!j.is_number()) fail(field, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(field, "not finite");
    return v;
  }
  std::string text(const json& j, const std::string& field) const {
    if (!j.is_string()) fail(field, "expected a string");
    return j.get<std::string>();
  }
  const json& array(const json& j, const std::string& field, std::size_t n = SIZE_MAX) const {
    if (!j.is_array()) fail(field, "expected an array");
    if (n != SIZE_MAX && j.size() != n)
      fail(field, "has " + std::to_string(j.size()) + " entries, expected " + std::to_string(n));
    return j;
  }
};

Atlas read_atlas(const Reader& rd, const json& name, const std::string& field, const fs::path& dir,
                 int w, int h, bool load_float, bool load_texels, const std::string& mode) {
  Atlas a;
  if (name.is_null()) return a;
  a.file = rd.text(name, field);
  // The path rule (ref/base/files.h): inside the bundle, no symbolic link out of it.
  const fs::path path = path_inside(dir, a.file, rd.file + ": " + field + " (a file name inside the bundle)");
  if (!fs::exists(path)) rd.fail(field, a.file + " does not exist in the bundle folder");
  // Every atlas of a bundle has the extension of its compression (compress.h), and only that.
  const std::string ext = atlas_extension(mode);
  if (with_extension(a.file, ext.c_str()) != a.file)
    rd.fail(field, a.file + ": the atlases of " +
                       (mode.empty() ? std::string("an uncompressed bundle") : "a " + mode + " bundle") + " are " + ext +
                       " files" + (mode.empty() ? " (a compressed one is version 3, with its compression)" : ""));
  a.width = w;
  a.height = h;
  a.format = atlas_format(mode);
  if (!load_texels) return a;
  if (a.format == AtlasFormat::bc1) {
    read_bc1_atlas(a, path, rd.file + ": " + field);
  } else if (a.format == AtlasFormat::pack) {
    a.stored = read_file(path);  // decoded once the layout is read (unpack_bundle_atlases)
  } else if (a.format != AtlasFormat::png) {
    read_vq_atlas(a, path, rd.file + ": " + field);
  } else {
    const Image img = read_image(path.string());
    if (img.width != w || img.height != h || img.channels < 3)
      rd.fail(field, a.file + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                         " with " + std::to_string(img.channels) + " channels, expected " +
                         std::to_string(w) + "x" + std::to_string(h) + " RGB");
    a.width = w;
    a.height = h;
    a.rgb.resize(static_cast<std::size_t>(w) * h * 3);
    for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
      for (int c = 0; c < 3; ++c)
        a.rgb[p * 3 + c] = static_cast<std::uint8_t>(
            std::lround(std::clamp(img.pixels[p * img.channels + c], 0.0f, 1.0f) * 255.0f));
  }
  if (load_float) {
    const std::string fname = float_name(a.file);
    if (!fs::exists(path_inside(dir, fname, rd.file + ": " + field)))
      rd.fail(field, fname + " is missing (the bundle was written with --no-float-atlases; "
                             "rerun lfm process without it to render with --float)");
    const Image f = read_image((dir / fname).string());
    if (f.width != w || f.height != h || f.channels < 3)
      rd.fail(field, fname + " does not match " + a.file + "'s size");
    a.values.resize(a.rgb.size());
    for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
      for (int c = 0; c < 3; ++c) a.values[p * 3 + c] = f.pixels[p * f.channels + c];
  }
  return a;
}

// `dir` without a trailing separator ("out/" -> "out"): Temporary puts its folder beside it.
fs::path folder_name(const fs::path& dir) {
  fs::path d = dir.lexically_normal();
  if (!d.has_filename() && d.has_parent_path()) d = d.parent_path();
  return d;
}

bool bundle_entry(const std::string& name, bool is_dir) {
  if (name.find(".tmp.") != std::string::npos) return true;  // an lfm temporary, left by a crash
  if (is_dir) return name == "float" || name == kBundleCaptureFolder;
  if (name == kBundleManifest || name == kManifestArraysFile) return true;
  static const std::regex atlas(R"((surface|view)_[0-9]+_(pos|neg)\.(png|ktx|vq|vqbc1|lfmp))");
  return std::regex_match(name, atlas);
}

}  // namespace

const OutputFolderRule& bundle_folder_rule() {
  static const OutputFolderRule rule{"a bundle folder", [](const fs::path& dir) -> std::string {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      // lfm writes no link into a bundle; one (capture/ to another folder) would make the
      // capture write there (the path rule).
      if (e.is_symlink()) return "it holds " + name + ", a symbolic link, which lfm never writes into a bundle";
      if (!bundle_entry(name, e.is_directory()))
        return "it holds " + name + ", which is not part of a bundle";
    }
    return "";
  }};
  return rule;
}

void check_bundle_folder(const fs::path& dir_in) { check_output_folder(folder_name(dir_in), bundle_folder_rule()); }

namespace {

// The manifest as write_bundle_files writes it (before a compact manifest splits its arrays):
// one builder, so that the bytes manifest_bytes_as_written counts are the bytes written.
json manifest_json(const Bundle& b, bool float_atlases) {
  json terms = json::array();
  for (const BundleTerm& t : b.terms) {
    auto names = [](const std::array<Atlas, 2>& a) {
      json j;
      j["pos"] = a[0].present() ? json(a[0].file) : json(nullptr);
      j["neg"] = a[1].present() ? json(a[1].file) : json(nullptr);
      return j;
    };
    json term = {{"rgb_scale", t.rgb_scale}, {"surface", names(t.surface)}, {"view", names(t.view)}};
    if (b.adaptive()) {
      term["surface_atlas"] = {t.surface_size[0], t.surface_size[1]};
      term["view_atlas"] = {t.view_size[0], t.view_size[1]};
    }
    terms.push_back(term);
  }
  json vertices = json::array(), triangles = json::array();
  for (const auto& v : b.mesh.vertices) vertices.push_back({v.x(), v.y(), v.z()});
  for (const auto& t : b.mesh.triangles) triangles.push_back({t[0], t[1], t[2]});
  json frames = json::array();
  for (const OwnerFrame& f : b.frames)
    frames.push_back({f.x.x(), f.x.y(), f.x.z(), f.y.x(), f.y.y(), f.y.z(), f.z.x(), f.z.y(),
                      f.z.z()});
  json tiles = json::array();
  for (std::size_t o = 0; o < b.view_tiles.size(); ++o)
    tiles.push_back(b.owner_rank(static_cast<int>(o)) == 0 ? json(nullptr)
                                                            : json({b.view_tiles[o][0], b.view_tiles[o][1]}));
  json blocks = json::array();
  for (std::size_t t = 0; t < b.surface_blocks.size(); ++t) {
    json slots = json::array();
    for (int j = 0; j < b.slots; ++j)
      slots.push_back(b.owner_rank(b.slot_owner(static_cast<int>(t), j)) == 0
                          ? json(nullptr)
                          : json({b.surface_blocks[t][j][0], b.surface_blocks[t][j][1]}));
    blocks.push_back(slots);
  }
  json passes = json::array();
  for (const BundlePass& p : b.passes) {
    if (p.kind == BundlePass::Kind::depth) {
      passes.push_back({{"kind", "depth"}});
      continue;
    }
    json pass = {{"kind", "term"},
                 {"term", p.term},
                 {"slot", p.slot},
                 {"surface", std::string(to_string(p.surface_sign))},
                 {"view", std::string(to_string(p.view_sign))},
                 {"blend", blend_name(p.blend)}};
    if (b.adaptive()) pass["triangles"] = pass_triangles(b, p.term, p.slot).size();
    passes.push_back(pass);
  }
  json cameras = json::array();
  for (const NamedCamera& c : b.cameras) cameras.push_back(camera_json(c));
  json view_maps = {{"resolution", b.view_resolution}};
  if (b.adaptive()) {  // version 2: every owner's own N, its tile (N + 2)^2
    json res = json::array();
    for (std::size_t o = 0; o < b.frames.size(); ++o) res.push_back(b.owner_view_resolution(static_cast<int>(o)));
    view_maps["resolutions"] = res;
  } else {
    view_maps["tile"] = b.view_resolution + 2;
  }
  view_maps["atlas"] = {b.view_atlas_width, b.view_atlas_height};
  view_maps["tiles"] = tiles;
  json m = {
      {"format", "lfm-bundle"},
      {"version", b.compression.active() ? kBundleVersionCompressed
                  : b.adaptive()         ? kBundleVersionAdaptive
                                         : kBundleVersionFixed},
      {"name", b.name},
      {"method", b.method},
      {"rank", b.rank},
      {"partition", b.partition},
      {"slots", b.slots},
      {"background", {b.background[0], b.background[1], b.background[2]}},
      {"mesh", {{"vertices", vertices}, {"triangles", triangles}}},
      {"owners", b.adaptive() ? json{{"count", b.frames.size()}, {"frames", frames},
                                     {"ranks", b.owner_ranks}, {"rank_target", b.rank_target}}
                              : json{{"count", b.frames.size()}, {"frames", frames}}},
      {"view_maps", view_maps},
      {"surface_maps",
       {{"sizes", b.sizes},
        {"atlas", {b.surface_atlas_width, b.surface_atlas_height}},
        {"triangle_size", b.triangle_size},
        {"blocks", blocks}}},
      {"terms", terms},
      {"passes", passes},
      {"cameras", cameras},
      {"float_atlases", float_atlases},
      {"stats",
       {{"factor_rel_error", b.factor_rel_error},
        {"clamped_values", b.clamped_values},
        {"clamped_extrapolated", b.clamped_extrapolated}}},
  };
  if (b.compression.active()) m["compression"] = compression_json(b.compression);
  return m;
}

void write_bundle_files(const Bundle& b, const fs::path& dir, bool float_atlases, int threads, bool compact) {
  if (float_atlases) fs::create_directories(dir / "float");
  // Every atlas file is independent of the others (PNG and EXR encoding is most of the
  // writing time), so they are written in parallel; the bytes do not depend on the order.
  std::vector<std::pair<const Atlas*, bool>> files;
  for (const BundleTerm& t : b.terms)
    for (int s = 0; s < 2; ++s)
      for (const Atlas* a : {&t.surface[s], &t.view[s]})
        if (a->present())
          for (int f = 0; f < (float_atlases ? 2 : 1); ++f) files.push_back({a, f == 1});
  // Largest first (the bytes to deflate: 12 per texel for an EXR, 3 for a PNG), so that the
  // last file a thread takes is a small one and the threads finish together (the bunny's
  // surface EXRs are 11 times its view PNGs).
  auto bytes = [](const std::pair<const Atlas*, bool>& f) {
    return static_cast<double>(f.first->width) * f.first->height * (f.second ? 12 : 3);
  };
  std::stable_sort(files.begin(), files.end(),
                   [&](const auto& x, const auto& y) { return bytes(x) > bytes(y); });
  parallel_for(static_cast<int>(files.size()), threads,
               [&](int i) { write_atlas_file(*files[i].first, dir, files[i].second); });
  json m = manifest_json(b, float_atlases);
  if (compact && !b.compression.active())
    throw std::logic_error("write_bundle: a compact manifest is a compressed bundle's (version 3)");
  if (compact) write_file_atomic((dir / kManifestArraysFile).string(), split_manifest_arrays(m));
  write_file_atomic((dir / kBundleManifest).string(), json_text(m, 1) + "\n");
}

void write_bundle_in(const Bundle& b, const fs::path& dir_in, bool float_atlases, int threads, bool compact) {
  const fs::path dir = folder_name(dir_in);
  // The new bundle, built beside the old one and swapped in whole; the output rule (the folder
  // is absent, empty or a bundle) is checked and the folder locked first.
  Temporary staging(dir, bundle_folder_rule());
  write_bundle_files(b, staging.path(), float_atlases, threads, compact);
  // The capture a run of `lfm process` made into DIR/capture moves into the new folder.
  const fs::path capture = dir / kBundleCaptureFolder, moved = staging.path() / kBundleCaptureFolder;
  const bool carry = fs::is_directory(capture);
  if (carry) fs::rename(capture, moved);
  try {
    staging.commit();
  } catch (...) {
    std::error_code ec;
    if (carry) fs::rename(moved, capture, ec);
    throw;
  }
}

}  // namespace

void write_bundle(const Bundle& b, const fs::path& dir, bool float_atlases, int threads) {
  write_bundle_in(b, dir, float_atlases, threads, false);
}
void write_bundle_compact_manifest(const Bundle& b, const fs::path& dir, int threads, bool float_atlases) {
  write_bundle_in(b, dir, float_atlases, threads, true);
}
long long manifest_bytes_as_written(const Bundle& b, bool compact) {
  json m = manifest_json(b, false);
  if (compact && !b.compression.active()) throw std::logic_error("manifest_bytes_as_written: not a compressed bundle");
  const long long arrays = compact ? static_cast<long long>(split_manifest_arrays(m).size()) : 0;
  return arrays + static_cast<long long>(json_text(m, 1).size()) + 1;  // + the text's newline
}

Bundle read_bundle(const fs::path& dir, bool load_float, bool load_texels) {
  const fs::path mpath = dir / kBundleManifest;
  Reader rd{mpath.string()};
  std::ifstream in(mpath, std::ios::binary);
  if (!in)
    throw std::runtime_error(mpath.string() +
                             ": cannot open (is this a bundle folder written by lfm process?)");
  std::stringstream ss;
  ss << in.rdbuf();
  json m;
  try {
    m = json::parse(ss.str());
  } catch (const std::exception& e) {
    throw std::runtime_error(mpath.string() + ": not valid JSON: " + e.what());
  }
  if (!m.is_object() || !m.contains("format") || m.at("format") != "lfm-bundle")
    rd.fail("format", "expected \"lfm-bundle\"");
  const int version = rd.integer(rd.get(m, "version", ""), "version", 1, 1 << 20);
  if (version < kBundleVersionFixed || version > kBundleVersionCompressed)
    rd.fail("version", "this lfm reads versions " + std::to_string(kBundleVersionFixed) + " to " +
                           std::to_string(kBundleVersionCompressed) + ", not " + std::to_string(version));
  Bundle b;
  // Version 3 (compressed) carries version 2's per-owner fields when owners.ranks is there.
  const bool compressed = version == kBundleVersionCompressed;
  if (compressed) b.compression = read_compression_json(rd.get(m, "compression", ""), rd.file);
  if (compressed) join_manifest_arrays(m, dir, rd.file);  // a compact manifest's arrays, back in place
  else if (m.contains("arrays")) rd.fail("arrays", "a compact manifest belongs to a compressed bundle (version 3)");
  const bool adaptive = version == kBundleVersionAdaptive ||
                        (compressed && m.contains("owners") && m["owners"].is_object() && m["owners"].contains("ranks"));
  b.name = rd.text(rd.get(m, "name", ""), "name");
  b.method = rd.text(rd.get(m, "method", ""), "method");
  b.rank = rd.integer(rd.get(m, "rank", ""), "rank", 1, 1024);
  b.partition = rd.text(rd.get(m, "partition", ""), "partition");
  if (b.partition != "vertex-centred" && b.partition != "triangle-centred")
    rd.fail("partition", "expected vertex-centred or triangle-centred");
  b.slots = rd.integer(rd.get(m, "slots", ""), "slots", 1, 3);
  if (b.slots != (b.partition == "vertex-centred" ? 3 : 1))
    rd.fail("slots", "does not match the partition");
  const json& bg = rd.array(rd.get(m, "background", ""), "background", 3);
  for (int c = 0; c < 3; ++c) b.background[c] = static_cast<std::uint8_t>(rd.integer(bg[c], "background", 0, 255));

  const json& mesh = rd.get(m, "mesh", "");
  const json& verts = rd.array(rd.get(mesh, "vertices", "mesh."), "mesh.vertices");
  for (std::size_t i = 0; i < verts.size(); ++i) {
    const std::string f = "mesh.vertices[" + std::to_string(i) + "]";
    const json& v = rd.array(verts[i], f, 3);
    b.mesh.vertices.emplace_back(rd.number(v[0], f), rd.number(v[1], f), rd.number(v[2], f));
  }
  const int nv = static_cast<int>(b.mesh.vertices.size());
  const json& tris = rd.array(rd.get(mesh, "triangles", "mesh."), "mesh.triangles");
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const std::string f = "mesh.triangles[" + std::to_string(i) + "]";
    const json& t = rd.array(tris[i], f, 3);
    b.mesh.triangles.push_back({rd.integer(t[0], f, 0, nv - 1), rd.integer(t[1], f, 0, nv - 1),
                                rd.integer(t[2], f, 0, nv - 1)});
  }
  const int nt = static_cast<int>(b.mesh.triangles.size());
  const int owners = b.slots == 3 ? nv : nt;

  const json& ow = rd.get(m, "owners", "");
  const json& frames = rd.array(rd.get(ow, "frames", "owners."), "owners.frames", owners);
  for (int o = 0; o < owners; ++o) {
    const std::string f = "owners.frames[" + std::to_string(o) + "]";
    const json& a = rd.array(frames[o], f, 9);
    OwnerFrame fr;
    double v[9];
    for (int k = 0; k < 9; ++k) v[k] = rd.number(a[k], f);
    fr.x = {v[0], v[1], v[2]};
    fr.y = {v[3], v[4], v[5]};
    fr.z = {v[6], v[7], v[8]};
    b.frames.push_back(fr);
  }
  if (adaptive) {
    const json& ranks = rd.array(rd.get(ow, "ranks", "owners."), "owners.ranks", owners);
    for (int o = 0; o < owners; ++o)
      b.owner_ranks.push_back(rd.integer(ranks[o], "owners.ranks[" + std::to_string(o) + "]", 0, b.rank));
    if (ow.contains("rank_target")) b.rank_target = rd.text(ow.at("rank_target"), "owners.rank_target");
  }

  const json& vm = rd.get(m, "view_maps", "");
  b.view_resolution = rd.integer(rd.get(vm, "resolution", "view_maps."), "view_maps.resolution", 1, 1024);
  const json& va = rd.array(rd.get(vm, "atlas", "view_maps."), "view_maps.atlas", 2);
  b.view_atlas_width = rd.integer(va[0], "view_maps.atlas", 1, raster::kMaxTextureSize);
  b.view_atlas_height = rd.integer(va[1], "view_maps.atlas", 1, raster::kMaxTextureSize);
  if (adaptive) {  // version 2: per owner, N_o in {1, 8, 16, 32}, at most view_maps.resolution
    const json& res = rd.array(rd.get(vm, "resolutions", "view_maps."), "view_maps.resolutions", owners);
    for (int o = 0; o < owners; ++o) {
      const std::string f = "view_maps.resolutions[" + std::to_string(o) + "]";
      const int n = rd.integer(res[o], f, 1, b.view_resolution);
      if (n != 1 && n != 8 && n != 16 && n != 32) rd.fail(f, "must be 1, 8, 16 or 32");
      b.owner_view_resolutions.push_back(n);
    }
  }
  const json& tiles = rd.array(rd.get(vm, "tiles", "view_maps."), "view_maps.tiles", owners);
  for (int o = 0; o < owners; ++o) {
    const std::string f = "view_maps.tiles[" + std::to_string(o) + "]";
    if (b.owner_rank(o) == 0) {  // version 2: an owner of rank 0 has no tile
      if (!tiles[o].is_null()) rd.fail(f, "must be null: owner " + std::to_string(o) + " has rank 0");
      b.view_tiles.push_back({-1, -1});
      continue;
    }
    const json& t = rd.array(tiles[o], f, 2);
    const int tile = b.owner_view_resolution(o) + 2;
    b.view_tiles.push_back({rd.integer(t[0], f, 0, b.view_atlas_width - tile),
                            rd.integer(t[1], f, 0, b.view_atlas_height - tile)});
  }

  const json& sm = rd.get(m, "surface_maps", "");
  const json& sizes = rd.array(rd.get(sm, "sizes", "surface_maps."), "surface_maps.sizes");
  for (const json& s : sizes) b.sizes.push_back(rd.integer(s, "surface_maps.sizes", 2, 1024));
  const json& sa = rd.array(rd.get(sm, "atlas", "surface_maps."), "surface_maps.atlas", 2);
  b.surface_atlas_width = rd.integer(sa[0], "surface_maps.atlas", 1, raster::kMaxTextureSize);
  b.surface_atlas_height = rd.integer(sa[1], "surface_maps.atlas", 1, raster::kMaxTextureSize);
  const json& ts = rd.array(rd.get(sm, "triangle_size", "surface_maps."), "surface_maps.triangle_size", nt);
  const json& bl = rd.array(rd.get(sm, "blocks", "surface_maps."), "surface_maps.blocks", nt);
  b.surface_blocks.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const std::string f = "surface_maps.triangle_size[" + std::to_string(t) + "]";
    const int S = rd.integer(ts[t], f, 2, 1024);
    b.triangle_size.push_back(S);
    const std::string fb = "surface_maps.blocks[" + std::to_string(t) + "]";
    const json& slots = rd.array(bl[t], fb, b.slots);
    for (int j = 0; j < b.slots; ++j) {
      if (b.owner_rank(b.slot_owner(t, j)) == 0) {  // version 2: no block for a rank-0 owner
        if (!slots[j].is_null()) rd.fail(fb, "slot " + std::to_string(j) + " must be null: its owner has rank 0");
        b.surface_blocks[t][j] = {-1, -1};
        continue;
      }
      const json& o = rd.array(slots[j], fb, 2);
      // The block spans [origin - 1, origin + S] on both axes.
      b.surface_blocks[t][j] = {rd.integer(o[0], fb, 1, b.surface_atlas_width - S - 1),
                                rd.integer(o[1], fb, 1, b.surface_atlas_height - S - 1)};
    }
  }

  const json& terms = rd.array(rd.get(m, "terms", ""), "terms", b.rank);
  const bool floats = load_float;
  for (int k = 0; k < b.rank; ++k) {
    const std::string f = "terms[" + std::to_string(k) + "]";
    BundleTerm term;
    term.rgb_scale = rd.integer(rd.get(terms[k], "rgb_scale", f + "."), f + ".rgb_scale", 1, 4);
    if (term.rgb_scale == 3) rd.fail(f + ".rgb_scale", "must be 1, 2 or 4");
    const json& s = rd.get(terms[k], "surface", f + ".");
    const json& v = rd.get(terms[k], "view", f + ".");
    term.surface_size = {b.surface_atlas_width, b.surface_atlas_height};
    term.view_size = {b.view_atlas_width, b.view_atlas_height};
    if (adaptive) {  // the same width, at most term 0's height (0: no owner has the term)
      auto size = [&](const char* key, int w, int h) -> std::array<int, 2> {
        const std::string fs = f + "." + key;
        const json& a = rd.array(rd.get(terms[k], key, f + "."), fs, 2);
        const int aw = rd.integer(a[0], fs, w, w);
        return {aw, rd.integer(a[1], fs, 0, h)};
      };
      term.surface_size = size("surface_atlas", b.surface_atlas_width, b.surface_atlas_height);
      term.view_size = size("view_atlas", b.view_atlas_width, b.view_atlas_height);
    }
    const char* sign_names[2] = {"pos", "neg"};
    for (int sg = 0; sg < 2; ++sg) {
      term.surface[sg] = read_atlas(rd, rd.get(s, sign_names[sg], f + ".surface."),
                                    f + ".surface." + sign_names[sg], dir, term.surface_size[0],
                                    term.surface_size[1], floats, load_texels, b.compression.mode);
      term.view[sg] = read_atlas(rd, rd.get(v, sign_names[sg], f + ".view."),
                                 f + ".view." + sign_names[sg], dir, term.view_size[0],
                                 term.view_size[1], floats, load_texels, b.compression.mode);
    }
    b.terms.push_back(std::move(term));
  }
  if (adaptive) {
    // Owner o's tile and blocks lie in every term it has: inside term k_o - 1's atlases.
    for (int o = 0; o < owners; ++o) {
      const int r = b.owner_rank(o), tile_side = b.owner_view_resolution(o) + 2;
      if (r > 0 && b.view_tiles[o][1] + tile_side > b.terms[r - 1].view_size[1])
        rd.fail("view_maps.tiles[" + std::to_string(o) + "]",
                "lies below terms[" + std::to_string(r - 1) + "].view_atlas (owner rank " + std::to_string(r) + ")");
    }
    for (int t = 0; t < nt; ++t)
      for (int j = 0; j < b.slots; ++j) {
        const int r = b.owner_rank(b.slot_owner(t, j));
        if (r > 0 && b.surface_blocks[t][j][1] + b.triangle_size[t] + 1 > b.terms[r - 1].surface_size[1])
          rd.fail("surface_maps.blocks[" + std::to_string(t) + "]",
                  "slot " + std::to_string(j) + " lies below terms[" + std::to_string(r - 1) + "].surface_atlas");
      }
  }

  // (every core: the texels do not depend on it)
  if (load_texels) unpack_bundle_atlases(b, rd.file, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));

  const json& passes = rd.array(rd.get(m, "passes", ""), "passes");
  for (std::size_t i = 0; i < passes.size(); ++i) {
    const std::string f = "passes[" + std::to_string(i) + "]";
    const std::string kind = rd.text(rd.get(passes[i], "kind", f + "."), f + ".kind");
    BundlePass p;
    if (kind == "depth") {
      p.kind = BundlePass::Kind::depth;
      p.blend = raster::Blend::none;
      b.passes.push_back(p);
      continue;
    }
    if (kind != "term") rd.fail(f + ".kind", "expected depth or term");
    p.term = rd.integer(rd.get(passes[i], "term", f + "."), f + ".term", 0, b.rank - 1);
    p.slot = rd.integer(rd.get(passes[i], "slot", f + "."), f + ".slot", 0, b.slots - 1);
    auto sign = [&](const char* key) {
      const std::string s = rd.text(rd.get(passes[i], key, f + "."), f + "." + key);
      if (s == "pos") return Sign::pos;
      if (s == "neg") return Sign::neg;
      rd.fail(f + "." + key, "expected pos or neg");
    };
    p.surface_sign = sign("surface");
    p.view_sign = sign("view");
    const std::string blend = rd.text(rd.get(passes[i], "blend", f + "."), f + ".blend");
    if (blend == "add") p.blend = raster::Blend::add;
    else if (blend == "reverse_subtract") p.blend = raster::Blend::reverse_subtract;
    else rd.fail(f + ".blend", "expected add or reverse_subtract");
    if (!b.terms[p.term].surface[static_cast<int>(p.surface_sign)].present() ||
        !b.terms[p.term].view[static_cast<int>(p.view_sign)].present())
      rd.fail(f, "uses an atlas the term does not have");
    if (adaptive) {
      const std::size_t n = pass_triangles(b, p.term, p.slot).size();
      if (rd.integer(rd.get(passes[i], "triangles", f + "."), f + ".triangles", 0, INT32_MAX) !=
          static_cast<int>(n))
        rd.fail(f + ".triangles", "expected " + std::to_string(n) +
                                      " (the triangles whose slot owner has a rank above the term)");
    }
    b.passes.push_back(p);
  }
  if (b.passes.empty() || b.passes[0].kind != BundlePass::Kind::depth)
    rd.fail("passes", "must start with the depth pass");

  if (m.contains("cameras")) {
    const json& cams = rd.array(m.at("cameras"), "cameras");
    for (std::size_t i = 0; i < cams.size(); ++i) {
      const std::string f = "cameras[" + std::to_string(i) + "]";
      NamedCamera c;
      c.name = rd.text(rd.get(cams[i], "name", f + "."), f + ".name");
      CameraView& v = c.view;
      v.width = rd.integer(rd.get(cams[i], "width", f + "."), f + ".width", 1, raster::kMaxFramebufferSize);
      v.height = rd.integer(rd.get(cams[i], "height", f + "."), f + ".height", 1, raster::kMaxFramebufferSize);
      v.fx = rd.number(rd.get(cams[i], "fx", f + "."), f + ".fx");
      v.fy = rd.number(rd.get(cams[i], "fy", f + "."), f + ".fy");
      v.cx = rd.number(rd.get(cams[i], "cx", f + "."), f + ".cx");
      v.cy = rd.number(rd.get(cams[i], "cy", f + "."), f + ".cy");
      v.skew = rd.number(rd.get(cams[i], "skew", f + "."), f + ".skew");
      const json& r = rd.array(rd.get(cams[i], "rotation", f + "."), f + ".rotation", 9);
      for (int k = 0; k < 9; ++k) v.R(k / 3, k % 3) = rd.number(r[k], f + ".rotation");
      const json& t = rd.array(rd.get(cams[i], "translation", f + "."), f + ".translation", 3);
      for (int k = 0; k < 3; ++k) v.t[k] = rd.number(t[k], f + ".translation");
      // The calibration reader's rule (calibration.h camera_problem): a camera the renderer
      // cannot use is refused here, naming it, rather than drawn as garbage.
      if (auto p = camera_problem(v)) {
        const char* key = p->part == CameraPart::focal ? ".fx"
                          : p->part == CameraPart::size ? ".width"
                          : p->part == CameraPart::translation ? ".translation"
                                                               : ".rotation";
        rd.fail(f + key, "camera '" + c.name + "': " + p->what);
      }
      b.cameras.push_back(c);
    }
  }
  if (m.contains("stats") && m["stats"].is_object()) {
    const json& st = m["stats"];
    if (st.contains("factor_rel_error")) b.factor_rel_error = rd.number(st["factor_rel_error"], "stats.factor_rel_error");
    if (st.contains("clamped_values")) b.clamped_values = rd.integer(st["clamped_values"], "stats.clamped_values", 0, INT32_MAX);
    if (st.contains("clamped_extrapolated"))
      b.clamped_extrapolated = rd.integer(st["clamped_extrapolated"], "stats.clamped_extrapolated", 0, INT32_MAX);
  }
  return b;
}

const CameraView& bundle_camera(const Bundle& b, const std::string& name) {
  std::string names;
  for (const NamedCamera& c : b.cameras) {
    if (c.name == name) return c.view;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  throw std::runtime_error("bundle has no camera '" + name + "' (it has: " +
                           (names.empty() ? std::string("none") : names) +
                           "); use --look-at for any other view");
}

BundleBytes bundle_bytes(const fs::path& dir) {
  BundleBytes n;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    const long long size = static_cast<long long>(e.file_size());
    if (name == kBundleManifest || name == kManifestArraysFile) n.manifest += size;
    else if (!std::regex_match(name, std::regex(R"((surface|view)_[0-9]+_(pos|neg)\.(png|ktx|vq|vqbc1|lfmp))"))) continue;
    else if (name.rfind("surface_", 0) == 0) n.surface += size;
    else if (name.rfind("view_", 0) == 0) n.view += size;
    else continue;
    n.total += size;
  }
  return n;
}

std::vector<std::uint32_t> pass_triangles(const Bundle& b, int term, int slot) {
  std::vector<std::uint32_t> out;
  const int nt = static_cast<int>(b.mesh.triangles.size());
  for (int t = 0; t < nt; ++t)
    if (b.owner_rank(b.slot_owner(t, slot)) > term) out.push_back(static_cast<std::uint32_t>(t));
  return out;
}

long long term_pass_triangles(const Bundle& b) {
  long long n = 0;
  for (const BundlePass& p : b.passes)
    if (p.kind == BundlePass::Kind::term)
      n += static_cast<long long>(pass_triangles(b, p.term, p.slot).size());
  return n;
}

int term_pass_count(const Bundle& b) {
  int term_passes = 0;
  for (const auto& p : b.passes) term_passes += p.kind == BundlePass::Kind::term;
  return term_passes;
}

json bundle_summary_json(const Bundle& b) {
  json scales = json::array();
  for (const auto& t : b.terms) scales.push_back(t.rgb_scale);
  return {{"name", b.name},
          {"method", b.method},
          {"rank", b.rank},
          {"partition", b.partition},
          {"triangles", b.mesh.triangles.size()},
          {"owners", b.frames.size()},
          {"surface_atlas", {b.surface_atlas_width, b.surface_atlas_height}},
          {"view_atlas", {b.view_atlas_width, b.view_atlas_height}},
          {"passes", b.passes.size()},
          {"term_passes", term_pass_count(b)},
          {"rgb_scales", scales},
          {"factor_rel_error", b.factor_rel_error},
          {"clamped_values", b.clamped_values},
          {"clamped_extrapolated", b.clamped_extrapolated},
          {"adaptive", b.adaptive()},
          {"rank_target", b.rank_target},
          {"term_pass_triangles", term_pass_triangles(b)}};
}

}  // namespace lfm
