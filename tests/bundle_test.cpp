// The bundle (bundle.h): write_bundle / read_bundle round trip, the write order that makes a
// folder with a manifest complete, and corrupted manifests, each refused with a message that
// names manifest.json and the field (never a crash).
#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/tiling.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "synthetic_light_field.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("lfm_bundle_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A vertex-centred svd bundle of the synthetic grid (tests/synthetic_light_field.h) with
// negative parts, an owner without views, a background and two cameras (one with skew and an
// off-centre principal point).
lfm::Bundle make_bundle(int rank = 2, std::uint64_t seed = 31) {
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, seed, true);
  const lfm::LightFieldFactors f = lfm::test::factor_field(lf, lfm::factor::Method::svd, rank);
  lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
  b.name = "grid";
  b.background = {12, 34, 56};
  lfm::CameraView c0 = lfm::look_at_camera({1.5, -3, 4}, {1.5, 1, 0}, {0, 0, 1}, 45, 40, 30);
  lfm::CameraView c1 = lfm::look_at_camera({-2, 5, 3}, {1.5, 1, 0}, {0, 0, 1}, 30, 64, 48);
  c1.skew = 0.37;
  c1.cx += 3.25;
  c1.cy -= 1.5;
  b.cameras = {{"front", c0}, {"side", c1}};
  return b;
}

void check_atlas_equal(const lfm::Atlas& a, const lfm::Atlas& r, bool floats) {
  CHECK(r.file == a.file);
  CHECK(r.width == a.width);
  CHECK(r.height == a.height);
  CHECK(r.present() == a.present());
  CHECK(r.rgb == a.rgb);  // byte-identical
  if (floats && a.present()) CHECK(r.values == a.values);  // float32 EXR: exact
  if (!floats) CHECK(r.values.empty());
}

void check_bundle_equal(const lfm::Bundle& a, const lfm::Bundle& r, bool floats) {
  CHECK(r.name == a.name);
  CHECK(r.method == a.method);
  CHECK(r.rank == a.rank);
  CHECK(r.partition == a.partition);
  CHECK(r.slots == a.slots);
  CHECK(r.mesh.vertices == a.mesh.vertices);
  CHECK(r.mesh.triangles == a.mesh.triangles);
  REQUIRE(r.frames.size() == a.frames.size());
  for (std::size_t o = 0; o < a.frames.size(); ++o) {
    CHECK(r.frames[o].x == a.frames[o].x);
    CHECK(r.frames[o].y == a.frames[o].y);
    CHECK(r.frames[o].z == a.frames[o].z);
  }
  CHECK(r.view_resolution == a.view_resolution);
  CHECK(r.view_tiles == a.view_tiles);
  CHECK(r.view_atlas_width == a.view_atlas_width);
  CHECK(r.view_atlas_height == a.view_atlas_height);
  CHECK(r.sizes == a.sizes);
  CHECK(r.triangle_size == a.triangle_size);
  REQUIRE(r.surface_blocks.size() == a.surface_blocks.size());
  for (std::size_t t = 0; t < a.surface_blocks.size(); ++t)
    for (int j = 0; j < a.slots; ++j) CHECK(r.surface_blocks[t][j] == a.surface_blocks[t][j]);
  CHECK(r.surface_atlas_width == a.surface_atlas_width);
  CHECK(r.surface_atlas_height == a.surface_atlas_height);
  REQUIRE(r.terms.size() == a.terms.size());
  for (std::size_t k = 0; k < a.terms.size(); ++k) {
    INFO("term " << k);
    CHECK(r.terms[k].rgb_scale == a.terms[k].rgb_scale);
    for (int s = 0; s < 2; ++s) {
      check_atlas_equal(a.terms[k].surface[s], r.terms[k].surface[s], floats);
      check_atlas_equal(a.terms[k].view[s], r.terms[k].view[s], floats);
    }
  }
  REQUIRE(r.passes.size() == a.passes.size());
  for (std::size_t i = 0; i < a.passes.size(); ++i) {
    INFO("pass " << i);
    CHECK(r.passes[i].kind == a.passes[i].kind);
    CHECK(r.passes[i].blend == a.passes[i].blend);
    if (a.passes[i].kind == lfm::BundlePass::Kind::depth) continue;
    CHECK(r.passes[i].term == a.passes[i].term);
    CHECK(r.passes[i].slot == a.passes[i].slot);
    CHECK(r.passes[i].surface_sign == a.passes[i].surface_sign);
    CHECK(r.passes[i].view_sign == a.passes[i].view_sign);
  }
  CHECK(r.background == a.background);
  REQUIRE(r.cameras.size() == a.cameras.size());
  for (std::size_t i = 0; i < a.cameras.size(); ++i) {
    const lfm::CameraView &x = a.cameras[i].view, &y = r.cameras[i].view;
    CHECK(r.cameras[i].name == a.cameras[i].name);
    CHECK(y.width == x.width);
    CHECK(y.height == x.height);
    CHECK(y.fx == x.fx);
    CHECK(y.fy == x.fy);
    CHECK(y.cx == x.cx);
    CHECK(y.cy == x.cy);
    CHECK(y.skew == x.skew);
    CHECK(y.R == x.R);
    CHECK(y.t == x.t);
  }
  CHECK(r.factor_rel_error == a.factor_rel_error);
  CHECK(r.clamped_values == a.clamped_values);
  CHECK(r.clamped_extrapolated == a.clamped_extrapolated);
}

// The message of read_bundle's error ("" when it reads); an exception of another type than
// the documented std::runtime_error is returned tagged, so that checks on it fail visibly.
std::string read_error(const fs::path& dir, bool load_float = false) {
  try {
    lfm::read_bundle(dir, load_float);
  } catch (const std::runtime_error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("[not a std::runtime_error] ") + e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("write_bundle: the files do not depend on the number of writing threads") {
  const fs::path dir = temp_dir("threads");
  const lfm::Bundle b = make_bundle();
  lfm::write_bundle(b, dir / "one", true, 1);
  lfm::write_bundle(b, dir / "two", true, 2);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "one")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "one");
    CAPTURE(rel.string());
    REQUIRE(fs::exists(dir / "two" / rel));
    CHECK(lfm::read_file(e.path()) == lfm::read_file(dir / "two" / rel));
    ++files;
  }
  CHECK(files > 4);  // the manifest, PNG atlases and their EXR twins
}

TEST_CASE("write_bundle / read_bundle: every field survives, atlases byte-identical, floats exact") {
  const fs::path dir = temp_dir("roundtrip");
  const lfm::Bundle b = make_bundle();
  // The fixture has what the format must carry: negative parts, absent parts, skew.
  REQUIRE(b.terms[1].view[1].present());
  REQUIRE_FALSE(b.terms[0].view[1].present());
  lfm::write_bundle(b, dir / "b", true);
  CHECK(fs::exists(dir / "b" / lfm::kBundleManifest));
  for (const lfm::BundleTerm& t : b.terms)
    for (int s = 0; s < 2; ++s)
      for (const lfm::Atlas* a : {&t.surface[s], &t.view[s]}) {
        if (!a->present()) continue;
        CHECK(fs::exists(dir / "b" / a->file));
        CHECK(fs::exists(dir / "b" / "float" / (a->file.substr(0, a->file.size() - 4) + ".exr")));
      }
  SUBCASE("with the float atlases") { check_bundle_equal(b, lfm::read_bundle(dir / "b", true), true); }
  SUBCASE("without them") { check_bundle_equal(b, lfm::read_bundle(dir / "b", false), false); }
  SUBCASE("written without float atlases: --float is refused, naming what to do") {
    lfm::write_bundle(b, dir / "nf", false);
    CHECK_FALSE(fs::exists(dir / "nf" / "float"));
    check_bundle_equal(b, lfm::read_bundle(dir / "nf"), false);
    const std::string e = read_error(dir / "nf", true);
    CHECK(e.find("float/surface_0_pos.exr") != std::string::npos);
    CHECK(e.find("--no-float-atlases") != std::string::npos);
  }
  SUBCASE("a bundle without float values cannot be written with them") {
    lfm::Bundle nf = b;
    for (lfm::BundleTerm& t : nf.terms)
      for (int s = 0; s < 2; ++s) t.surface[s].values.clear();
    CHECK_THROWS_AS(lfm::write_bundle(nf, dir / "x", true), std::runtime_error);
    CHECK_FALSE(fs::exists(dir / "x" / lfm::kBundleManifest));
  }
  SUBCASE("bundle_camera finds cameras by name and lists them otherwise") {
    const lfm::Bundle r = lfm::read_bundle(dir / "b");
    CHECK(lfm::bundle_camera(r, "side").skew == 0.37);
    try {
      lfm::bundle_camera(r, "top");
      FAIL("no error");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("front, side") != std::string::npos);
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("write_bundle: the manifest comes last, so a folder with a manifest is complete") {
  const fs::path dir = temp_dir("atomic");
  const lfm::Bundle b = make_bundle();
  SUBCASE("a folder without a manifest is not a bundle") {
    lfm::write_bundle(b, dir, false);
    fs::remove(dir / lfm::kBundleManifest);
    const std::string e = read_error(dir);
    CHECK(e.find("manifest.json") != std::string::npos);
    CHECK(e.find("cannot open") != std::string::npos);
  }
  SUBCASE("a write that fails part way leaves the old bundle as it was, and no temporary") {
    // Bundle one (K = 1) is complete; bundle two cannot write its last atlas (its name points
    // into a folder that does not exist): the new bundle is built beside the old one and only
    // swapped in when complete, so the old one stays whole.
    const lfm::Bundle one = make_bundle(1, 77);
    lfm::write_bundle(one, dir, false);
    lfm::Bundle two = b;
    two.terms.back().view[1].file = "no_such_folder/view.png";
    CHECK_THROWS(lfm::write_bundle(two, dir, false));
    CHECK(lfm::read_bundle(dir).rank == 1);
    for (const auto& e : fs::directory_iterator(dir.parent_path()))
      CHECK(e.path().filename().string().rfind(dir.filename().string() + ".tmp.", 0) != 0);
  }
  SUBCASE("a bundle rewritten with fewer terms leaves none of the old atlases; capture/ is kept") {
    lfm::write_bundle(b, dir, false);
    REQUIRE(fs::exists(dir / "surface_1_pos.png"));
    fs::create_directories(dir / lfm::kBundleCaptureFolder);
    lfm::write_file_atomic(dir / lfm::kBundleCaptureFolder / "calibration.txt", "kept");
    lfm::write_bundle(make_bundle(1, 77), dir, false);
    CHECK(lfm::read_bundle(dir).rank == 1);
    CHECK_FALSE(fs::exists(dir / "surface_1_pos.png"));
    CHECK(lfm::read_file(dir / lfm::kBundleCaptureFolder / "calibration.txt") == "kept");
  }
  SUBCASE("a folder holding other files is refused and left as it was") {
    fs::create_directories(dir);
    lfm::write_file_atomic(dir / "notes.txt", "mine");
    const std::string e = [&] {
      try {
        lfm::write_bundle(b, dir, false);
      } catch (const std::runtime_error& ex) {
        return std::string(ex.what());
      }
      return std::string();
    }();
    CHECK(e.find("notes.txt") != std::string::npos);
    CHECK(lfm::read_file(dir / "notes.txt") == "mine");
    CHECK_FALSE(fs::exists(dir / lfm::kBundleManifest));
  }
  SUBCASE("a bundle rewritten without float atlases leaves none of the old ones") {
    const lfm::Bundle one = make_bundle(2, 77);
    lfm::write_bundle(one, dir, true);
    lfm::write_bundle(b, dir, false);
    // --float must not read the first bundle's float atlases as if they were this one's.
    CHECK(read_error(dir, true).find("--no-float-atlases") != std::string::npos);
  }
  SUBCASE("no temporary files are left behind") {
    lfm::write_bundle(b, dir, true);
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.is_directory()) continue;
      const std::string n = e.path().filename().string();
      const bool known = n == "manifest.json" || n.ends_with(".png") || n.ends_with(".exr");
      INFO(e.path());
      CHECK(known);
      CHECK(n.find("tmp") == std::string::npos);
    }
  }
  fs::remove_all(dir);
}

namespace {

struct Corruption {
  const char* what;
  std::function<void(json&)> change;
  std::vector<std::string> message;  // substrings the error must contain
};

// Index of the first pass whose view part is `sign`.
int first_pass_with_view(const json& m, const char* sign) {
  for (std::size_t i = 0; i < m["passes"].size(); ++i)
    if (m["passes"][i].value("view", "") == sign) return static_cast<int>(i);
  return -1;
}

}  // namespace

TEST_CASE("read_bundle: a corrupted manifest is refused naming manifest.json and the field") {
  const fs::path dir = temp_dir("corrupt");
  const lfm::Bundle b = make_bundle();
  lfm::write_bundle(b, dir, false);
  const std::string good = lfm::read_file(dir / lfm::kBundleManifest);
  const json m0 = json::parse(good);
  const int nv = static_cast<int>(b.mesh.vertices.size());
  const int T = b.view_resolution + 2;
  const int neg_view_pass = first_pass_with_view(m0, "neg");
  REQUIRE(neg_view_pass > 0);
  const int neg_term = m0["passes"][neg_view_pass]["term"];
  const std::string p = "passes[" + std::to_string(neg_view_pass) + "]";
  const std::vector<Corruption> cases = {
      {"wrong version", [](json& m) { m["version"] = 4; }, {"version", "reads versions 1 to 3, not 4"}},
      {"version 3 without its compression", [](json& m) { m["version"] = 3; }, {"compression", "missing"}},
      {"version 2 without ranks", [](json& m) { m["version"] = 2; }, {"owners.ranks", "missing"}},
      {"wrong format", [](json& m) { m["format"] = "lfm-other"; }, {"format", "lfm-bundle"}},
      {"format not a string", [](json& m) { m["format"] = 5; }, {"format"}},
      {"root not an object", [](json& m) { m = json::array({1, 2}); }, {"format"}},
      {"missing rank", [](json& m) { m.erase("rank"); }, {"rank: missing"}},
      {"missing view tiles", [](json& m) { m["view_maps"].erase("tiles"); }, {"view_maps.tiles: missing"}},
      {"missing sign key", [](json& m) { m["terms"][0]["surface"].erase("neg"); }, {"terms[0].surface.neg: missing"}},
      {"rank of the wrong type", [](json& m) { m["rank"] = "two"; }, {"rank: expected an integer"}},
      {"rank and terms disagree", [](json& m) { m["terms"].erase(1); }, {"terms: has 1 entries, expected 2"}},
      {"vertex index out of range", [nv](json& m) { m["mesh"]["triangles"][0][1] = nv; }, {"mesh.triangles[0]", "outside"}},
      {"vertex with two coordinates", [](json& m) { m["mesh"]["vertices"][1] = json::array({0, 0}); }, {"mesh.vertices[1]", "expected 3"}},
      {"too few frames", [](json& m) { m["owners"]["frames"].erase(0); }, {"owners.frames", "expected"}},
      {"pass term out of range", [](json& m) { m["passes"][1]["term"] = 2; }, {"passes[1].term", "outside [0, 1]"}},
      {"pass slot out of range", [](json& m) { m["passes"][1]["slot"] = 3; }, {"passes[1].slot", "outside [0, 2]"}},
      {"pass blend unknown", [](json& m) { m["passes"][1]["blend"] = "multiply"; }, {"passes[1].blend"}},
      {"pass sign unknown", [](json& m) { m["passes"][1]["surface"] = "zero"; }, {"passes[1].surface", "pos or neg"}},
      {"pass kind unknown", [](json& m) { m["passes"][1]["kind"] = "clear"; }, {"passes[1].kind"}},
      {"no depth pass first", [](json& m) { m["passes"].erase(0); }, {"passes", "depth pass"}},
      {"pass using an absent atlas", [neg_term](json& m) { m["terms"][neg_term]["view"]["neg"] = nullptr; },
       {p, "uses an atlas the term does not have"}},
      {"view tile outside the atlas", [&](json& m) { m["view_maps"]["tiles"][2] = json::array({b.view_atlas_width - T + 1, 0}); },
       {"view_maps.tiles[2]", "outside"}},
      {"surface block outside the atlas",
       [&](json& m) { m["surface_maps"]["blocks"][1][2] = json::array({1, b.surface_atlas_height - b.triangle_size[1]}); },
       {"surface_maps.blocks[1]", "outside"}},
      {"surface block in the gutter's place", [](json& m) { m["surface_maps"]["blocks"][0][0] = json::array({0, 1}); },
       {"surface_maps.blocks[0]", "outside"}},
      {"size class out of range", [](json& m) { m["surface_maps"]["triangle_size"][3] = 1; }, {"surface_maps.triangle_size[3]"}},
      {"rgb_scale 3", [](json& m) { m["terms"][0]["rgb_scale"] = 3; }, {"terms[0].rgb_scale", "1, 2 or 4"}},
      {"atlas file outside the bundle", [](json& m) { m["terms"][0]["surface"]["pos"] = "../surface_0_pos.png"; },
       {"terms[0].surface.pos", "inside the bundle"}},
      {"atlas file missing", [](json& m) { m["terms"][0]["view"]["pos"] = "view_9_pos.png"; }, {"view_9_pos.png", "does not exist"}},
      {"atlas of the wrong size", [](json& m) { m["terms"][1]["surface"]["pos"] = "view_1_pos.png"; },
       {"terms[1].surface.pos", "view_1_pos.png is"}},
      {"partition unknown", [](json& m) { m["partition"] = "vertex"; }, {"partition"}},
      {"slots and partition disagree", [](json& m) { m["slots"] = 1; }, {"slots", "partition"}},
      {"background out of range", [](json& m) { m["background"][2] = 256; }, {"background", "outside [0, 255]"}},
      {"view resolution 0", [](json& m) { m["view_maps"]["resolution"] = 0; }, {"view_maps.resolution"}},
      {"camera focal length not a number", [](json& m) { m["cameras"][1]["fx"] = "x"; }, {"cameras[1].fx", "expected a number"}},
      {"camera rotation of 8 numbers", [](json& m) { m["cameras"][0]["rotation"].erase(8); }, {"cameras[0].rotation"}},
  };
  const std::string mpath = (dir / lfm::kBundleManifest).string();
  for (const Corruption& c : cases) {
    json m = m0;
    c.change(m);
    lfm::write_file_atomic(dir / lfm::kBundleManifest, m.dump(1));
    INFO(std::string(c.what));
    const std::string e = read_error(dir);
    INFO("message: " << e);
    REQUIRE_FALSE(e.empty());
    CHECK(e.find("[not a std::runtime_error]") == std::string::npos);
    CHECK(e.find(mpath) != std::string::npos);
    for (const std::string& s : c.message) CHECK(e.find(s) != std::string::npos);
  }
  SUBCASE("not JSON at all") {
    lfm::write_file_atomic(dir / lfm::kBundleManifest, good.substr(0, good.size() / 2));
    const std::string e = read_error(dir);
    CHECK(e.find(mpath + ": not valid JSON") != std::string::npos);
  }
  SUBCASE("the unchanged manifest still reads") {
    lfm::write_file_atomic(dir / lfm::kBundleManifest, good);
    CHECK(lfm::read_bundle(dir).passes.size() == b.passes.size());
  }
  fs::remove_all(dir);
}

// Every index and position field at its bounds, for every element: lo - 1 and hi + 1 are
// refused naming the field and its range, lo and hi are read (issue 30's mutant 2: a reader
// that accepted a triangle's third corner equal to the vertex count passed the suite, whose
// damage test tried only corner 1 of triangle 0, with a value far out).
TEST_CASE("read_bundle: every index field at its boundary values (-1, n, n - 1, 0), every element and corner") {
  const fs::path dir = temp_dir("bounds");
  const lfm::Bundle b = make_bundle();
  lfm::write_bundle(b, dir, false);
  const json m0 = json::parse(lfm::read_file(dir / lfm::kBundleManifest));
  const std::string mpath = (dir / lfm::kBundleManifest).string();
  struct Field {
    json::json_pointer at;
    std::string name;  // as the reader names it
    int lo, hi;
    bool check_accepted;  // lo and hi are valid on their own (no other rule involved)
  };
  std::vector<Field> fields;
  const int nv = static_cast<int>(b.mesh.vertices.size()), nt = static_cast<int>(b.mesh.triangles.size());
  for (int t = 0; t < nt; ++t)
    for (int c = 0; c < 3; ++c)
      fields.push_back({json::json_pointer("/mesh/triangles/" + std::to_string(t) + "/" + std::to_string(c)),
                        "mesh.triangles[" + std::to_string(t) + "]", 0, nv - 1, true});
  for (std::size_t i = 0; i < m0["passes"].size(); ++i) {
    if (m0["passes"][i]["kind"] != "term") continue;
    const std::string f = "passes[" + std::to_string(i) + "]";
    // A pass's term must also have the pass's atlases: only the refusals are checked.
    fields.push_back({json::json_pointer("/passes/" + std::to_string(i) + "/term"), f + ".term", 0, b.rank - 1, false});
    fields.push_back({json::json_pointer("/passes/" + std::to_string(i) + "/slot"), f + ".slot", 0, b.slots - 1, true});
  }
  const int tile = b.view_resolution + 2;
  for (int o = 0; o < static_cast<int>(b.view_tiles.size()); ++o)
    for (int axis = 0; axis < 2; ++axis)
      fields.push_back({json::json_pointer("/view_maps/tiles/" + std::to_string(o) + "/" + std::to_string(axis)),
                        "view_maps.tiles[" + std::to_string(o) + "]", 0,
                        (axis ? b.view_atlas_height : b.view_atlas_width) - tile, true});
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < b.slots; ++j)
      for (int axis = 0; axis < 2; ++axis)
        fields.push_back({json::json_pointer("/surface_maps/blocks/" + std::to_string(t) + "/" + std::to_string(j) +
                                             "/" + std::to_string(axis)),
                          "surface_maps.blocks[" + std::to_string(t) + "]", 1,
                          (axis ? b.surface_atlas_height : b.surface_atlas_width) - b.triangle_size[t] - 1, true});
  REQUIRE(fields.size() > 3 * static_cast<std::size_t>(nt));
  int refused = 0, accepted = 0;
  for (const Field& f : fields) {
    REQUIRE_MESSAGE(m0.contains(f.at), f.at.to_string());
    const std::string range = "outside [" + std::to_string(f.lo) + ", " + std::to_string(f.hi) + "]";
    for (int v : {f.lo - 1, f.hi + 1, f.lo, f.hi}) {
      const bool inside = v >= f.lo && v <= f.hi;
      if (inside && !f.check_accepted) continue;
      json m = m0;
      m[f.at] = v;
      lfm::write_file_atomic(dir / lfm::kBundleManifest, m.dump(1));
      std::string e;
      try {
        lfm::read_bundle(dir, false, false);
      } catch (const std::exception& x) {
        e = x.what();
      }
      INFO(f.at.to_string() << " = " << v << ": " << e);
      if (inside) {
        CHECK(e.empty());
        accepted += e.empty();
      } else {
        CHECK(e.find(mpath + ": " + f.name) != std::string::npos);
        CHECK(e.find(std::to_string(v) + " " + range) != std::string::npos);
        refused += !e.empty();
      }
    }
  }
  MESSAGE(fields.size() << " index fields: " << refused << " out-of-range values refused, " << accepted
                        << " boundary values read");
  fs::remove_all(dir);
}

TEST_CASE("read_bundle: random damage to any field is an error, never a crash") {
  // Every node of the manifest, in turn erased or replaced by a value of another kind; the
  // reader must return a bundle or throw std::runtime_error (the documented error).
  const fs::path dir = temp_dir("fuzz");
  lfm::write_bundle(make_bundle(), dir, false);
  const json m0 = json::parse(lfm::read_file(dir / lfm::kBundleManifest));
  std::vector<json::json_pointer> nodes;
  std::function<void(const json&, const json::json_pointer&)> walk = [&](const json& j, const json::json_pointer& at) {
    if (!at.empty()) nodes.push_back(at);
    if (j.is_object())
      for (auto it = j.begin(); it != j.end(); ++it) walk(it.value(), at / it.key());
    else if (j.is_array())
      for (std::size_t i = 0; i < j.size(); ++i) walk(j[i], at / i);
  };
  walk(m0, json::json_pointer());
  const std::vector<json> replacements = {nullptr, "x", -1, 1e9, 2.5, json::array(), json::object(), true};
  std::mt19937_64 g(4242);
  constexpr int kTrials = 400;
  int refused = 0, other_exceptions = 0;
  std::string first_other;
  for (int n = 0; n < kTrials; ++n) {
    json m = m0;
    const json::json_pointer at = nodes[g() % nodes.size()];
    const int kind = static_cast<int>(g() % (replacements.size() + 1));
    if (kind == static_cast<int>(replacements.size())) {
      json& parent = m[at.parent_pointer()];
      if (parent.is_object()) parent.erase(at.back());
      else parent.erase(static_cast<std::size_t>(std::stoul(at.back())));
    } else {
      m[at] = replacements[kind];
    }
    lfm::write_file_atomic(dir / lfm::kBundleManifest, m.dump());
    try {
      lfm::read_bundle(dir);
    } catch (const std::runtime_error&) {
      ++refused;
    } catch (const std::exception& e) {
      ++other_exceptions;
      if (first_other.empty()) first_other = at.to_string() + " -> " + std::string(e.what());
    }
  }
  INFO("first exception that is not std::runtime_error: " << first_other);
  CHECK(other_exceptions == 0);
  CHECK(refused > kTrials / 2);  // most damage is detected (some hits statistics or names)
  fs::remove_all(dir);
}
