// The model library (issue 16): the verdict on a mesh (every skip reason), the case derived
// from a mesh alone, the library run's tables (equal whatever the thread count, and equal to
// the merge of its shards byte for byte), merge's refusals and the growth fit.
#include "ref/scene/auto_case.h"
#include "ref/studies/eval_score.h"
#include "ref/studies/library.h"

#include <nlohmann/json.hpp>

#include <doctest/doctest.h>

#include "temp_dir.h"
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

const std::string kExe = LFM_EXE;
const std::string kSource = LFM_SOURCE_DIR;

// A tetrahedron, outward-facing, as OFF, with extra faces appended.
std::string tetra_off(const std::string& faces = "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n", int extra_vertices = 0,
                      const std::string& vertices_extra = "") {
  const int faces_count = static_cast<int>(std::count(faces.begin(), faces.end(), '\n'));
  return "OFF\n" + std::to_string(4 + extra_vertices) + " " + std::to_string(faces_count) +
         " 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n" + vertices_extra + faces;
}

const std::string kOctahedron =
    "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
    "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";

lfm::MeshVerdict verdict_of(const TempDir& t, const std::string& name, const std::string& text,
                            std::size_t max_triangles = 1000) {
  spit(t.path / name, text);
  return lfm::mesh_verdict(t.path / name, max_triangles);
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// Three small meshes (two used, one skipped) and a file that is no mesh.
fs::path small_library(const TempDir& t) {
  const fs::path dir = t.path / "meshes";
  fs::create_directories(dir);
  fs::copy_file(fs::path(kSource) / "cases/meshes/cube.obj", dir / "cube.obj");
  fs::copy_file(fs::path(kSource) / "cases/meshes/single-triangle.obj", dir / "single-triangle.obj");
  spit(dir / "octahedron.off", kOctahedron);
  spit(dir / "README.txt", "not a mesh: ignored\n");
  return dir;
}

lfm::LibraryOptions small_options(const fs::path& meshes, const fs::path& out) {
  lfm::LibraryOptions o;
  o.meshes = meshes;
  o.out = out;
  o.case_options.views = 12;
  o.case_options.size = 48;
  return o;
}

}  // namespace

TEST_CASE("mesh_verdict: every reason ParseSDF gives to skip a mesh, and the repairs it notes") {
  TempDir t("verdict");
  const auto ok = verdict_of(t, "tetra.off", tetra_off());
  CHECK(ok.usable);
  CHECK(ok.reason.empty());
  CHECK(ok.notes.empty());

  const auto open = verdict_of(t, "open.off", tetra_off("3 0 2 1\n3 0 1 3\n3 0 3 2\n"));
  CHECK_FALSE(open.usable);
  CHECK(open.reason == "open: 3 boundary edges");

  // Two tetrahedra sharing the edge 0-1: four triangles on it, no boundary.
  const auto nm = verdict_of(t, "nm.off",
                             tetra_off("3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 4 1\n3 0 1 5\n3 0 5 4\n3 1 4 5\n",
                                       2, "0 0 -1\n0 -1 0\n"));
  CHECK_FALSE(nm.usable);
  CHECK(nm.reason.rfind("non-manifold:", 0) == 0);

  const auto flipped = verdict_of(t, "flip.off", tetra_off("3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"));
  CHECK_FALSE(flipped.usable);
  CHECK(flipped.reason == "inconsistently oriented: 3 edges");

  const auto degenerate = verdict_of(t, "deg.off", tetra_off("3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 0 0 1\n"));
  CHECK_FALSE(degenerate.usable);
  CHECK(degenerate.reason == "degenerate: 1 zero-area and 0 duplicate triangles removed");

  const auto large = verdict_of(t, "large.off", tetra_off(), 3);
  CHECK_FALSE(large.usable);
  CHECK(large.reason == "too large: 4 triangles, more than 3");

  const auto bad = verdict_of(t, "bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  CHECK_FALSE(bad.usable);
  CHECK(bad.reason.rfind("unreadable: ", 0) == 0);
  CHECK(bad.reason.find("bad.off") != std::string::npos);
  CHECK(bad.reason.find(t.path.string()) == std::string::npos);  // no folder: tables travel

  // Inside out (closed, consistent, negative volume): used, every triangle turned around.
  const auto inside = verdict_of(t, "inside.off", tetra_off("3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n"));
  CHECK(inside.usable);
  CHECK(inside.notes == "inside out: every triangle turned around");
  CHECK(inside.mesh.triangles[0] == std::array<int, 3>{0, 2, 1});

  // Quads (cube_quad-like) are only noted.
  const auto quads = verdict_of(t, "quads.off",
                                "OFF\n8 6 0\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n"
                                "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 3 7 6 2\n4 0 4 7 3\n4 1 2 6 5\n");
  CHECK(quads.usable);
  CHECK(quads.notes == "6 polygons fan-triangulated");
}

TEST_CASE("auto_case: the unit sphere, the rig and the held-out cameras come from the mesh alone") {
  TempDir t("case");
  const auto v = verdict_of(t, "tetra.off", tetra_off());
  lfm::Mesh big = v.mesh;
  for (auto& p : big.vertices) p = p * 1000.0 + Eigen::Vector3d(5e3, -2e3, 7);
  const lfm::Mesh n = lfm::normalize_mesh(big);
  double r = 0;
  for (const auto& p : n.vertices) r = std::max(r, p.norm());
  CHECK(r == doctest::Approx(1).epsilon(1e-12));
  CHECK(lfm::bounds(n).center().norm() < 1e-12);

  lfm::AutoCaseOptions o;
  o.views = 40;
  o.size = 64;
  const lfm::Case c = lfm::auto_case(big, "tetra", t.path / "case", o);
  CHECK(c.name == "tetra");
  CHECK(c.rig.count == 40);
  CHECK(c.rig.width == 64);
  CHECK(c.rig.distance ==
        doctest::Approx(1 / (lfm::kAutoFrameFill * std::sin(lfm::kAutoFovDeg / 2 * std::numbers::pi / 180))));
  REQUIRE(c.render_cameras.size() == 3);
  CHECK(c.render_cameras[0].name == "front");
  CHECK(c.material.lights.size() == 2);
  CHECK(fs::exists(t.path / "case/case.json"));
  CHECK(lfm::ParseSDF((t.path / "case/mesh.obj").string()).vertices.size() == 4);

  // --material: a case material from a file; errors name the file.
  spit(t.path / "grey.json", R"({"albedo": {"pattern": "constant", "a": [0.5, 0.5, 0.5]},
                                  "lights": [{"position": [3, 3, 3], "intensity": 20}]})");
  o.material_file = t.path / "grey.json";
  CHECK(lfm::auto_case(big, "grey", t.path / "grey", o).material.lights.size() == 1);
  spit(t.path / "bad.json", R"({"albedo": {"pattern": "plaid"}})");
  o.material_file = t.path / "bad.json";
  CHECK_THROWS_WITH(lfm::auto_case(big, "bad", t.path / "bad", o),
                    doctest::Contains(((t.path / "bad.json").string() + " (--material)").c_str()));
  spit(t.path / "notjson.json", "albedo: grey");
  o.material_file = t.path / "notjson.json";
  CHECK_THROWS_WITH(lfm::auto_case_material(o), doctest::Contains("not JSON"));
}

TEST_CASE("library: shards merge into the one run's tables byte for byte, whatever the threads") {
  TempDir t("run");
  const fs::path meshes = small_library(t);
  CHECK(lfm::library_mesh_files(meshes) ==
        std::vector<std::string>{"cube.obj", "octahedron.off", "single-triangle.obj"});

  lfm::LibraryOptions o = small_options(meshes, t.path / "one");
  o.threads = 2;
  const lfm::LibraryResult one = lfm::run_library(o);
  REQUIRE(one.results.size() == 3);
  CHECK(one.results[0].status == "ok");
  CHECK(one.results[1].status == "ok");
  CHECK(one.results[2].status == "skipped");
  CHECK(one.results[2].reason == "open: 3 boundary edges");
  for (const auto& m : {one.results[0], one.results[1]}) {
    REQUIRE(m.runs.size() == 2);
    CHECK(m.runs[0].psnr_db > 8);  // 48 x 48 photographs: silhouettes weigh heavily
    CHECK(m.runs[1].factor_rel_error <= m.runs[0].factor_rel_error);
    CHECK(m.runs[0].bundle_bytes > 0);
    // eval's definitions (studies/eval.h): the like-for-like regions, the budget's rows.
    CHECK(m.runs[1].like[1] > 8);
    CHECK(m.ceiling[1] > 8);
    CHECK(m.photographs[1] > m.ceiling[1]);
    CHECK_FALSE(m.runs[1].costliest.empty());
    CHECK(m.runs[1].fragments_per_frame > 0);
    CHECK(m.unseen_pixels == 0);
    CHECK(m.runs[1].unseen_db == lfm::kInfinitePsnr);  // no pixel: reported as 999, "-" in the table
    CHECK_FALSE(m.view_maps.empty());
    // The ladder of adaptive bundles, then the cap, each scored and measured.
    REQUIRE(m.adaptive.size() == lfm::library_adaptive_ladder().size() + 1);
    CHECK(m.adaptive.back().target == 0);
    CHECK(m.adaptive.back().max_rank == lfm::kLibraryAdaptiveMaxRank);
    for (const auto& a : m.adaptive) CHECK(a.bytes > 0);
    CHECK(m.adaptive.front().mean_rank <= m.adaptive.back().mean_rank);
  }
  const std::string csv = slurp(t.path / "one/library.csv"), md = slurp(t.path / "one/library.md");
  CHECK(csv.find("capture") == std::string::npos);  // no time in the compared tables
  CHECK(md.find("| single-triangle.obj | 1 | open: 3 boundary edges |") != std::string::npos);
  CHECK(md.find("## What each mesh needs") != std::string::npos);
  CHECK(md.find("## Anomalies") != std::string::npos);
  CHECK(md.find("| cube.obj | 12 | ") != std::string::npos);
  for (const char* f : {"times.csv", "times.md", "results.json", "accuracy.svg", "bytes.svg", "times.svg"})
    CHECK_MESSAGE(fs::exists(t.path / "one" / f), f);

  o.threads = 1;
  o.out = t.path / "one-thread";
  lfm::run_library(o);
  CHECK(slurp(t.path / "one-thread/library.csv") == csv);
  CHECK(slurp(t.path / "one-thread/library.md") == md);

  o.shards = 2;
  for (int i = 0; i < 2; ++i) {
    o.shard = i;
    o.out = t.path / ("shard" + std::to_string(i));
    CHECK(lfm::run_library(o).results.size() == (i == 0 ? 2u : 1u));
  }
  lfm::merge_library({t.path / "shard1", t.path / "shard0"}, t.path / "merged");
  CHECK(slurp(t.path / "merged/library.csv") == csv);
  CHECK(slurp(t.path / "merged/library.md") == md);

  // Refusals: a shard missing, a shard twice, shards of another run.
  CHECK_THROWS_WITH(lfm::merge_library({t.path / "shard0"}, t.path / "m2"),
                    doctest::Contains("shard 1/2 is missing"));
  CHECK_THROWS_WITH(lfm::merge_library({t.path / "shard0", t.path / "shard0"}, t.path / "m3"),
                    doctest::Contains("again"));
  o.shard = 1;
  o.case_options.views = 13;
  o.out = t.path / "other1";
  lfm::run_library(o);
  CHECK_THROWS_WITH(lfm::merge_library({t.path / "shard0", t.path / "other1"}, t.path / "m4"),
                    doctest::Contains("another library run"));
  CHECK_THROWS_WITH(lfm::merge_library({t.path / "nothing"}, t.path / "m5"),
                    doctest::Contains("results.json"));

  // A bad --material stops the run before any mesh, naming the file; nothing is written.
  spit(t.path / "plaid.json", R"({"albedo": {"pattern": "plaid"}})");
  lfm::LibraryOptions bad = small_options(meshes, t.path / "bad-material");
  bad.case_options.material_file = t.path / "plaid.json";
  CHECK_THROWS_WITH(lfm::run_library(bad), doctest::Contains("plaid.json (--material)"));
  CHECK_FALSE(fs::exists(t.path / "bad-material"));

  // --count takes the first meshes of the order.
  lfm::LibraryOptions c = small_options(meshes, t.path / "count");
  c.count = 1;
  CHECK(lfm::run_library(c).meshes == std::vector<std::string>{"cube.obj"});
}

TEST_CASE("library --out follows the output rule: a foreign library.csv is refused, not overwritten") {
  TempDir t("out_rule");
  const fs::path meshes = small_library(t);
  // A canary: a library.csv lfm did not write, beside a file of the user's.
  const fs::path out = t.path / "out";
  fs::create_directories(out);
  spit(out / "library.csv", "my own table, keep me\n");
  spit(out / "meshes.txt", "cube.obj\n");
  lfm::LibraryOptions o = small_options(meshes, out);
  o.count = 1;
  CHECK_THROWS_WITH(lfm::run_library(o), doctest::Contains("library.csv that lfm library did not write"));
  CHECK(slurp(out / "library.csv") == "my own table, keep me\n");
  CHECK_FALSE(fs::exists(out / "results.json"));
  // The command: exit status 3, the folder named, the canary intact.
  const std::string err = (t.path / "err.txt").string();
  CHECK(run(kExe + " library --meshes '" + meshes.string() + "' --count 1 --views 12 --size 48 --out '" +
            out.string() + "' 2>'" + err + "'") == 3);
  CHECK(slurp(err).find(out.string()) != std::string::npos);
  CHECK(slurp(out / "library.csv") == "my own table, keep me\n");
  // A merge into it is refused the same way.
  fs::create_directories(t.path / "run");
  o.out = t.path / "run";
  lfm::run_library(o);
  CHECK_THROWS_WITH(lfm::merge_library({t.path / "run"}, out), doctest::Contains("library.csv"));
  CHECK(slurp(out / "library.csv") == "my own table, keep me\n");
  // A folder lfm library wrote is written again; the user's other files stay.
  spit(t.path / "run" / "meshes.txt", "cube.obj\n");
  lfm::run_library(o);
  CHECK(slurp(t.path / "run" / "meshes.txt") == "cube.obj\n");
  CHECK(slurp(t.path / "run" / "library.csv").rfind("mesh,status,", 0) == 0);
  // Its own files with another's content (a results.json of something else) are refused too.
  spit(t.path / "run" / "results.json", "{\"format\": \"not lfm\"}\n");
  CHECK_THROWS_WITH(lfm::run_library(o), doctest::Contains("results.json"));
}

TEST_CASE("library growth: the least-squares exponent on log-log") {
  lfm::LibraryResult r;
  r.settings = {{"svd", 1}};
  for (int k = 0; k < 5; ++k) {
    lfm::LibraryMesh m;
    m.status = "ok";
    m.triangles = 1000LL << k;
    m.views = 100;
    m.texels = 10 * m.triangles;
    m.capture_s = 1e-6 * m.triangles * m.views;                     // linear
    m.visibility_s = 1e-9 * std::pow(double(m.triangles * m.views), 1.5);  // super-linear
    m.load_s = m.resample_s = 1;
    lfm::LibraryRun run;
    run.method = "svd";
    run.rank = 1;
    run.psnr_db = 30;
    run.factor_rel_error = 0.1;
    run.term_passes = 6;
    run.bundle_bytes = 1000;
    run.factor_s = run.tile_s = run.write_s = 0.5;
    m.runs.push_back(run);
    r.results.push_back(m);
  }
  const auto g = lfm::library_growth(r);
  REQUIRE(g.size() >= 4);
  CHECK(g[0].stage == "capture");
  CHECK(g[0].exponent == doctest::Approx(1));
  CHECK(g[0].r2 == doctest::Approx(1));
  CHECK(g[0].points == 5);
  CHECK(g[0].points_large == 4);  // 2000 triangles and more
  CHECK(g[0].exponent_texels == doctest::Approx(1));
  CHECK(g[1].stage == "visibility");
  CHECK(g[1].exponent == doctest::Approx(1.5));
  CHECK(g[2].stage == "resample");
  CHECK(g[2].exponent == doctest::Approx(0));  // constant time
}

TEST_CASE("lfm library: usage errors exit 2, a missing results file exits 3 naming it") {
  TempDir t("cli");
  const fs::path meshes = small_library(t);
  const std::string base = kExe + " library --meshes '" + meshes.string() + "' --out '" + (t.path / "o").string() + "'";
  CHECK(run(base + " --shard 2/2 2>/dev/null") == 2);
  CHECK(run(base + " --shard x 2>/dev/null") == 2);
  CHECK(run(base + " --settings svd:0 2>/dev/null") == 2);
  CHECK(run(base + " --settings foo:1 2>/dev/null") == 2);
  CHECK(run(kExe + " library --out x 2>/dev/null") == 2);
  CHECK_FALSE(fs::exists(t.path / "o"));
  const std::string err = (t.path / "err.txt").string();
  CHECK(run(kExe + " library merge '" + (t.path / "none").string() + "' --out '" + (t.path / "m").string() +
            "' 2>'" + err + "'") == 3);
  CHECK(slurp(err).find((t.path / "none/results.json").string()) != std::string::npos);
  CHECK(run(kExe + " library --meshes '" + (t.path / "none").string() + "' --out '" + (t.path / "o").string() +
            "' 2>'" + err + "'") == 3);
  CHECK(slurp(err).find("not a folder") != std::string::npos);
}

TEST_CASE("lfm library edges: the octahedron's 12 edges lie 70.5 degrees apart in normal") {
  TempDir t("edges");
  spit(t.path / "octahedron.off", kOctahedron);
  const std::string mesh = (t.path / "octahedron.off").string(), out = (t.path / "e.json").string();
  REQUIRE(run(kExe + " library edges '" + mesh + "' --between 60,90 --json > '" + out + "'") == 0);
  const nlohmann::json j = nlohmann::json::parse(slurp(out));
  CHECK(j["triangles"] == 8);
  CHECK(j["edges"] == 12);
  CHECK(j["two_faced"] == 12);
  CHECK(j["count"] == 12);
  REQUIRE(run(kExe + " library edges '" + mesh + "' --json > '" + out + "'") == 0);  // 40,60
  CHECK(nlohmann::json::parse(slurp(out))["count"] == 0);
  CHECK(run(kExe + " library edges '" + (t.path / "nosuch.off").string() + "' 2>/dev/null") == 3);
  CHECK(run(kExe + " library edges '" + mesh + "' --between 60 2>/dev/null") == 2);
}
