// lfm process on a capture folder as a real scanner leaves one (ref/pipeline/pipeline.h
// kCaptureFolderText): the mesh may be mesh.obj, mesh.off, mesh.ply or the folder's one
// .obj/.off/.ply file; two meshes, no mesh, no calibration.txt or a photograph missing are
// refused with a message that describes the folder (and names `lfm capture` only as the way
// to make an emulated one). And the summary line `lfm process` prints for both bundle
// versions (pipeline.h bundle_model_text).
#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/pipeline/pipeline.h"
#include "ref/scene/mesh.h"
#include "temp_dir.h"

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;

namespace {

const std::string kExe = LFM_EXE;
const std::string kCube = std::string(LFM_SOURCE_DIR) + "/cases/cube.json";

struct Run {
  int status = -1;
  std::string out, err;
};

Run run_lfm(const TempDir& t, const std::string& args) {
  const std::string out = t.file("stdout.txt"), err = t.file("stderr.txt");
  const int rc = std::system((kExe + " " + args + " > '" + out + "' 2> '" + err + "'").c_str());
  Run r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

// What every refusal of a capture folder says: the folder a real capture needs, and lfm
// capture as the way to an emulated one (not as the fix).
void check_describes_capture_folder(const std::string& err) {
  CHECK(contains(err, "A capture folder holds calibration.txt"));
  CHECK(contains(err, "the photographs it names"));
  CHECK(contains(err, "mesh.obj, mesh.off or mesh.ply"));
  CHECK(contains(err, "makes an emulated one"));
  CHECK_FALSE(contains(err, "first"));  // no "run lfm capture first"
}

// The cube's mesh as an OFF file (the OFF reader of ParseSDF, mesh.h).
std::string off_of(const lfm::Mesh& m) {
  std::string s = "OFF\n" + std::to_string(m.vertices.size()) + " " + std::to_string(m.triangles.size()) + " 0\n";
  char buf[128];
  for (const auto& v : m.vertices) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", v.x(), v.y(), v.z());
    s += buf;
  }
  for (const auto& t : m.triangles) s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}

}  // namespace

TEST_CASE("a capture folder's one mesh is found whatever its name, and two or none are refused") {
  TempDir t("capture-folder");
  const fs::path base = t.path / "base";
  REQUIRE(run_lfm(t, "capture '" + kCube + "' --out '" + base.string() + "' --threads 2").status == 0);
  // The emulated capture (mesh.obj) gives the reference bundle.
  const std::string flags = " --view-res 8 --threads 2 --out ";
  REQUIRE(run_lfm(t, "process '" + base.string() + "'" + flags + "'" + t.file("ref") + "'").status == 0);
  const std::string manifest = slurp(t.path / "ref" / "manifest.json");
  REQUIRE_FALSE(manifest.empty());
  const lfm::Mesh mesh = lfm::ParseSDF((base / "mesh.obj").string());

  // Each case on its own copy of the capture; `process` returns lfm process's run on it.
  int n = 0;
  fs::path cap, out;
  auto fresh = [&] {
    cap = t.path / ("cap" + std::to_string(n));
    out = t.path / ("b" + std::to_string(n++));
    fs::copy(base, cap, fs::copy_options::recursive);
  };
  auto process = [&] { return run_lfm(t, "process '" + cap.string() + "'" + flags + "'" + out.string() + "'"); };

  {  // a scanner's own name for the one mesh: the same bundle
    fresh();
    fs::rename(cap / "mesh.obj", cap / "scan_0412.OBJ");
    CHECK(lfm::capture_mesh_file(cap) == cap / "scan_0412.OBJ");
    const Run r = process();
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(slurp(out / "manifest.json") == manifest);
  }
  {  // mesh.off
    fresh();
    spit(cap / "mesh.off", off_of(mesh));
    fs::remove(cap / "mesh.obj");
    CHECK(lfm::capture_mesh_file(cap) == cap / "mesh.off");
    const Run r = process();
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(contains(r.out, "12 triangles"));
    CHECK(lfm::read_bundle(out, false, false).mesh.triangles.size() == 12);
  }
  {  // mesh.obj wins over other mesh files (a scanner's raw scan beside it)
    fresh();
    fs::copy_file(cap / "mesh.obj", cap / "raw_scan.ply");
    CHECK(lfm::capture_mesh_file(cap) == cap / "mesh.obj");
  }
  {  // two named meshes: refused, naming both, before any output
    fresh();
    spit(cap / "mesh.off", off_of(mesh));
    const Run r = process();
    CHECK(r.status == 3);
    CHECK(contains(r.err, cap.string() + " holds 2 meshes (mesh.obj, mesh.off)"));
    check_describes_capture_folder(r.err);
    CHECK_FALSE(fs::exists(out));
  }
  {  // two unnamed meshes: refused, listing them
    fresh();
    fs::rename(cap / "mesh.obj", cap / "b.obj");
    fs::copy_file(cap / "b.obj", cap / "a.obj");
    const Run r = process();
    CHECK(r.status == 3);
    CHECK(contains(r.err, "holds 2 mesh files (a.obj, b.obj) and none is named mesh.obj, mesh.off or mesh.ply"));
    check_describes_capture_folder(r.err);
  }
  {  // no mesh; lfm resample reads the folder the same way
    fresh();
    fs::remove(cap / "mesh.obj");
    const Run r = process();
    CHECK(r.status == 3);
    CHECK(contains(r.err, cap.string() + " has no mesh (no .obj, .off or .ply file)"));
    check_describes_capture_folder(r.err);
    const Run s = run_lfm(t, "resample '" + cap.string() + "' --out '" + t.file("rs") + "'");
    CHECK(s.status == 3);
    CHECK(contains(s.err, "has no mesh"));
  }
  {  // no calibration.txt
    fresh();
    fs::remove(cap / "calibration.txt");
    const Run r = process();
    CHECK(r.status == 3);
    CHECK(contains(r.err, cap.string() + " is not a capture folder: it has no calibration.txt"));
    check_describes_capture_folder(r.err);
  }
  {  // a photograph the calibration names is missing: refused before any work, naming it
    fresh();
    fs::remove(cap / "images" / "view_0007.png");
    const Run r = process();
    CHECK(r.status == 3);
    CHECK(contains(r.err, "calibration.txt names the photograph images/view_0007.png, which is not in " + cap.string()));
    check_describes_capture_folder(r.err);
  }
}

TEST_CASE("lfm process --help and lfm resample --help describe the capture folder") {
  TempDir t("capture-help");
  for (const char* cmd : {"process", "resample"}) {
    const Run r = run_lfm(t, std::string(cmd) + " --help");
    CAPTURE(cmd);
    CHECK(r.status == 0);
    CHECK(contains(r.out, lfm::kCaptureFolderText));
  }
}

TEST_CASE("lfm process's summary line says how the bundle models the light field, in both versions") {
  TempDir t("process-summary");
  {  // version 1: one rank, one view resolution
    const Run r = run_lfm(t, "process '" + kCube + "' --rank 2 --view-res 8 --threads 2 --out '" + t.file("v1") + "'");
    REQUIRE(r.status == 0);
    CHECK(contains(r.out, ": svd K=2, view maps 8x8, 12 triangles, "));
  }
  {  // version 2, adaptive rank: the ranks' range and mean, and the target that chose them
    const Run r = run_lfm(t, "process '" + kCube + "' --target-psnr 30 --max-rank 3 --view-res 8 --threads 2 --out '" +
                                 t.file("v2") + "'");
    REQUIRE(r.status == 0);
    const lfm::Bundle b = lfm::read_bundle(t.path / "v2", false, false);
    REQUIRE(b.adaptive());
    CHECK(contains(r.out, " per vertex (mean "));
    CHECK(contains(r.out, ", target psnr=30), view maps 8x8, 12 triangles, "));
    CHECK_FALSE(contains(r.out, ", ,"));
    CHECK(r.out.find(lfm::bundle_model_text(b)) != std::string::npos);
  }
  // Version 2 by view resolution alone (--view-res auto giving owners different N; every rank
  // K): the case that printed "svd K=3 at most, , 12 triangles".
  lfm::Bundle b;
  b.method = "svd";
  b.rank = 3;
  b.slots = 3;
  b.frames.resize(4);
  b.owner_ranks = {3, 3, 3, 0};  // the last owner is seen by no view: it stores nothing
  b.view_resolution = 16;
  b.owner_view_resolutions = {8, 16, 16, 1};
  CHECK(lfm::bundle_model_text(b) == "svd K=3, view maps 8x8 to 16x16 per vertex");
  b.owner_ranks = {1, 3, 2, 0};
  b.rank_target = "error=0.02";
  CHECK(lfm::bundle_model_text(b) == "svd K=1..3 per vertex (mean 2.00, target error=0.02), view maps 8x8 to 16x16 per vertex");
  // A fixed bundle: version 1.
  lfm::Bundle f;
  f.method = "nmf";
  f.rank = 4;
  f.frames.resize(2);
  f.view_resolution = 32;
  CHECK(lfm::bundle_model_text(f) == "nmf K=4, view maps 32x32");
}

namespace {

void check_same_factors(const lfm::LightFieldFactors& a, const lfm::LightFieldFactors& b) {
  REQUIRE(a.owners.size() == b.owners.size());
  CHECK(a.rel_error == b.rel_error);
  CHECK(a.flops == b.flops);
  CHECK(a.not_converged == b.not_converged);
  CHECK(a.fallbacks == b.fallbacks);
  for (std::size_t o = 0; o < a.owners.size(); ++o) {
    CHECK(a.owners[o].rank == b.owners[o].rank);
    for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
      CHECK(a.owners[o].surface[c] == b.owners[o].surface[c]);
      CHECK(a.owners[o].view[c] == b.owners[o].view[c]);
      CHECK(a.owners[o].error[c] == b.owners[o].error[c]);
    }
  }
}

}  // namespace

TEST_CASE("resample_and_factor in chunks of one owner gives the factors and bundle of resample_input then factor_light_field") {
  TempDir t("stream");
  lfm::ProcessOptions po;
  po.factor.rank = 2;
  po.resample.threads = 2;
  // The reference: the whole light field resampled, then factorized (from the capture's files).
  const lfm::PipelineInput in = lfm::read_input(kCube, t.path / "cap", 2, false);
  REQUIRE(in.photographs);
  lfm::ResampledLightField whole = lfm::resample_input(lfm::read_capture(t.path / "cap"), po.resample);
  const lfm::LightFieldFactors expected = lfm::factor_light_field(whole, po);
  // Streamed from the held photographs, one owner per chunk (a budget of one byte), on 2 and 1
  // threads.
  const lfm::ResampledFactors streamed = lfm::resample_and_factor(in, po, nullptr, 1);
  check_same_factors(expected, streamed.factors);
  CHECK(streamed.lf.value_min == whole.value_min);
  CHECK(streamed.lf.value_max == whole.value_max);
  for (const lfm::TriangleTexture& tex : streamed.lf.textures) CHECK(tex.samples.empty());
  CHECK(!in.photographs->held(0));  // released after the last chunk
  po.resample.threads = 1;
  const lfm::ResampledFactors one = lfm::resample_and_factor(lfm::read_capture(t.path / "cap"), po);
  check_same_factors(expected, one.factors);
  // The tiled bundles are the same too.
  const lfm::Bundle a = lfm::tile_light_field(whole, in, expected, po);
  const lfm::Bundle b = lfm::tile_light_field(streamed.lf, in, streamed.factors, po);
  REQUIRE(a.terms.size() == b.terms.size());
  for (std::size_t k = 0; k < a.terms.size(); ++k)
    for (int s = 0; s < 2; ++s) {
      CHECK(a.terms[k].surface[s].rgb == b.terms[k].surface[s].rgb);
      CHECK(a.terms[k].surface[s].values == b.terms[k].surface[s].values);
      CHECK(a.terms[k].view[s].rgb == b.terms[k].view[s].rgb);
    }
}

TEST_CASE("process --crease-angle and --ring-split: the bundle of the split mesh, whose visibility is computed once") {
  TempDir t("splits");
  lfm::ProcessOptions po;
  po.factor.rank = 2;
  po.resample.threads = 2;
  po.float_atlases = false;
  po.ring_share = lfm::kRingShareFraction;
  const lfm::ProcessResult r = lfm::process(kCube, t.path / "cap", t.path / "out", po);
  // By hand from the capture it wrote: the same split, then the stages with the visibility
  // computed again on the split mesh (the triangles are the same, so it must be the same).
  lfm::PipelineInput in = lfm::read_capture(t.path / "cap");
  const std::size_t as_read = in.mesh.vertices.size();
  lfm::RingSplitReport rep;
  (void)lfm::split_input_ring_views(in, po.resample, po.ring_share, nullptr, &rep);
  CHECK(rep.vertices_added > 0);  // the cube's corners: three faces at 90 degrees share few views
  lfm::ProcessOptions plain = po;
  plain.ring_share = 0;
  const lfm::ResampledFactors rf = lfm::resample_and_factor(in, plain);
  const lfm::Bundle b = lfm::tile_light_field(rf.lf, in, rf.factors, plain);
  REQUIRE(r.bundle.frames.size() == as_read + rep.vertices_added);
  CHECK(b.frames.size() == r.bundle.frames.size());
  CHECK(r.bundle.mesh.triangles == b.mesh.triangles);
  REQUIRE(b.terms.size() == r.bundle.terms.size());
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (int s = 0; s < 2; ++s) {
      CHECK(b.terms[k].surface[s].rgb == r.bundle.terms[k].surface[s].rgb);
      CHECK(b.terms[k].view[s].rgb == r.bundle.terms[k].view[s].rgb);
    }
  // The crease split at 60 degrees gives each of the cube's 8 corners one vertex per face.
  po.ring_share = 0;
  po.crease_angle_deg = 60;
  const lfm::ProcessResult c = lfm::process(kCube, t.path / "cap60", t.path / "out60", po);
  CHECK(c.bundle.frames.size() == 24);
}
