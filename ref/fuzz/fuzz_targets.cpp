// The parser targets and the table of every target (fuzz_targets.h). A reader that takes a
// path gets the input written to a file in the scratch folder, beside fixture files that stand
// for what a manifest names (a bundle's atlases, a kit's bundles and expected images, a case's
// mesh): with them, a manifest the fuzzer mutates from a seed gets past the existence checks to
// the fields behind them. The fixtures are empty files: each reader is run in the mode that
// checks names without decoding them (read_bundle with load_texels = false), or only checks
// that the file exists.
#include "ref/fuzz/fuzz_targets.h"

#include "raster/atomic_file.h"
#include "ref/base/matrix_io.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/manifest_arrays.h"
#include "ref/conform/conform_kit.h"
#include "ref/fuzz/fuzz_draw_list.h"
#include "ref/resampling/resample_io.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/mesh.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace fs = std::filesystem;

namespace lfm::fuzz {
namespace {

// The cases and cameras of golden/, whose files the seed manifests name (kit tests, case meshes).
const char* const kFixtureCases[] = {"bunny", "cube", "cube-adaptive", "cube-grey", "occluder", "single-triangle"};
const char* const kFixtureCameras[] = {"front",      "high-left", "close-side", "corner",    "straight",
                                       "held_out",   "view_0000", "view_0002",  "view_0004", "view_0012",
                                       "view_0150"};
const char* const kFixtureMeshes[] = {"bunny.obj", "cube.obj", "occluder.obj", "single-triangle.obj"};
// Terms 0..kFixtureTerms - 1 have their atlas files in the bundle fixture (the seeds have 1-4).
constexpr int kFixtureTerms = 8;

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  write_file_atomic(p, "");
}

void make_fixtures(const fs::path& root) {
  // Each term's atlases as a plain bundle (PNG) and a compressed one (BC1 in KTX, VQ) names them.
  for (int k = 0; k < kFixtureTerms; ++k)
    for (const char* map : {"surface", "view"})
      for (const char* sign : {"pos", "neg"})
        for (const char* ext : {".png", ".ktx", ".vq", ".lfmp"})
          touch(root / "bundle" / (std::string(map) + "_" + std::to_string(k) + "_" + sign + ext));
  for (const char* c : kFixtureCases) {
    touch(root / "kit" / "cases" / c / "bundle" / kBundleManifest);
    for (const std::string& profile : kit_profiles())
      for (const char* cam : kFixtureCameras)
        touch(root / "kit" / "expected" / profile / c / (std::string(cam) + ".png"));
  }
  for (const char* m : kFixtureMeshes) touch(root / "case" / "meshes" / m);
}

struct Scratch {
  fs::path root;
  Scratch() {
    root = fs::temp_directory_path() / ("lfm-fuzz-" + std::to_string(::getpid()));
    fs::remove_all(root);
    make_fixtures(root);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

// The input as a file at `rel` under the scratch folder; returns its path.
fs::path input_file(const std::string& rel, const std::uint8_t* data, std::size_t size) {
  const fs::path p = scratch_folder() / rel;
  write_file_atomic(p, std::string_view(reinterpret_cast<const char*>(data), size));
  return p;
}

std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

[[noreturn]] void finding(const std::string& what) { throw std::logic_error(what); }

void check_finite(double v, const char* what) {
  if (!std::isfinite(v)) finding(std::string("accepted a non-finite ") + what);
}

void check_mesh(const Mesh& m) {
  if (m.triangles.empty()) finding("accepted a mesh without triangles");
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) check_finite(v[k], "vertex coordinate");
  for (const auto& t : m.triangles)
    for (int v : t)
      if (v < 0 || static_cast<std::size_t>(v) >= m.vertices.size()) finding("accepted a triangle corner out of range");
}

void mesh_target(const char* ext, const std::uint8_t* data, std::size_t size) {
  const fs::path f = input_file(std::string("input.") + ext, data, size);
  read_or_refuse(f.string(), [&] { check_mesh(ParseSDF(f.string())); });
}

void run_mesh_obj(const std::uint8_t* d, std::size_t n) { mesh_target("obj", d, n); }
void run_mesh_off(const std::uint8_t* d, std::size_t n) { mesh_target("off", d, n); }
void run_mesh_ply(const std::uint8_t* d, std::size_t n) { mesh_target("ply", d, n); }

void run_calibration(const std::uint8_t* d, std::size_t n) {
  read_or_refuse("calibration.txt", [&] {
    const Calibration c = parse_calibration(text_of(d, n), "calibration.txt");
    for (const CameraView& v : c.views) {
      if (v.width < 1 || v.height < 1) finding("accepted an image size below 1 x 1");
      for (int i = 0; i < 3; ++i) {
        check_finite(v.t[i], "translation");
        for (int j = 0; j < 3; ++j) check_finite(v.R(i, j), "rotation");
      }
    }
  });
}

void run_case_json(const std::uint8_t* d, std::size_t n) {
  const fs::path f = input_file("case/case.json", d, n);
  read_or_refuse(f.string(), [&] { read_case(f.string()); });
}

void run_bundle_manifest(const std::uint8_t* d, std::size_t n) {
  // A compact manifest (version 3) comes with its arrays file: the input's bytes from the
  // file's magic on, which no JSON text holds (a raw newline). Both are mutated together, so
  // the arrays file's header, sizes and deflated bytes are fuzzed with the fields naming them.
  const std::string_view bytes(reinterpret_cast<const char*>(d), n);
  const std::size_t split = bytes.find(std::string_view(kManifestArraysMagic, sizeof kManifestArraysMagic - 1));
  const fs::path arrays = scratch_folder() / "bundle" / kManifestArraysFile;
  if (split == std::string_view::npos) {
    std::error_code ec;
    fs::remove(arrays, ec);
  } else {
    write_file_atomic(arrays, bytes.substr(split));
    n = split;
  }
  const fs::path f = input_file(std::string("bundle/") + kBundleManifest, d, n);
  read_or_refuse(f.string(), [&] {
    const Bundle b = read_bundle(f.parent_path(), false, false);
    for (const auto& t : b.mesh.triangles)
      for (int v : t)
        if (v < 0 || static_cast<std::size_t>(v) >= b.mesh.vertices.size())
          finding("accepted a bundle triangle corner out of range");
  });
}

void run_lfr(const std::uint8_t* d, std::size_t n) {
  const fs::path f = input_file("resampled.lfr", d, n);
  read_or_refuse(f.string(), [&] {
    const ResampledLightField lf = read_resampled(f);
    for (const auto& t : lf.mesh.triangles)
      for (int v : t)
        if (v < 0 || static_cast<std::size_t>(v) >= lf.mesh.vertices.size())
          finding("accepted an .lfr triangle corner out of range");
    if (lf.textures.size() != lf.mesh.triangles.size()) finding("accepted an .lfr without a texture per triangle");
  });
}

void run_lfmat(const std::uint8_t* d, std::size_t n) {
  const fs::path f = input_file("matrix.lfmat", d, n);
  read_or_refuse(f.string(), [&] {
    const LightFieldMatrix m = read_light_field_matrix(f);
    for (const auto& c : m.channel)
      if (c.rows() != m.row_count() || c.cols() != m.column_count()) finding("accepted an .lfmat of inconsistent size");
  });
}

void run_matrix_text(const std::uint8_t* d, std::size_t n) {
  read_or_refuse("matrix.txt", [&] {
    Eigen::MatrixXd m;
    try {
      m = parse_matrix_text(text_of(d, n), "matrix.txt");
    } catch (const std::invalid_argument& e) {  // this reader's refusal (ref/base/matrix_io.cpp)
      throw std::runtime_error(e.what());
    }
    for (Eigen::Index i = 0; i < m.size(); ++i) check_finite(m.data()[i], "matrix entry");
  });
}

void run_kit_manifest(const std::uint8_t* d, std::size_t n) {
  const fs::path f = input_file(std::string("kit/") + kKitManifestFile, d, n);
  read_or_refuse(f.string(), [&] { read_kit(f.parent_path()); });
}

void run_draw_list(const std::uint8_t* d, std::size_t n) { fuzz_draw_list_bytes(d, n); }
void run_draw_list_file(const std::uint8_t* d, std::size_t n) { fuzz_draw_list_file_bytes(d, n); }

}  // namespace

bool read_or_refuse(const std::string& file, const std::function<void()>& read) {
  try {
    read();
    return true;
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).find(file) == std::string_view::npos)
      finding("a refusal that does not name the file " + file + ": " + e.what());
    static const bool verbose = std::getenv("LFM_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
    return false;
  }
}

const fs::path& scratch_folder() {
  static const Scratch scratch;
  return scratch.root;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> all = {
      {"mesh_obj", "ParseSDF (ref/scene/mesh.h) on a .obj file", run_mesh_obj},
      {"mesh_off", "ParseSDF on an .off file (text and binary OFF)", run_mesh_off},
      {"mesh_ply", "ParseSDF on a .ply file (ASCII and binary PLY)", run_mesh_ply},
      {"calibration", "parse_calibration (ref/scene/calibration.h), what ReadCalibFile reads", run_calibration},
      {"case_json", "read_case (ref/scene/case.h)", run_case_json},
      {"bundle_manifest",
       "read_bundle (ref/bundle/bundle.h), versions 1 to 3 and the compact manifest's arrays file, atlases named, not "
       "decoded",
       run_bundle_manifest},
      {"lfr", "read_resampled (ref/resampling/resample_io.h)", run_lfr},
      {"lfmat", "read_light_field_matrix (ref/resampling/resample_io.h)", run_lfmat},
      {"matrix_text", "parse_matrix_text (ref/base/matrix_io.h), the text matrices of lfm factor", run_matrix_text},
      {"kit_manifest", "read_kit (ref/conform/conform_kit.h)", run_kit_manifest},
      {"draw_list", "the wire format (ref/gl/gl_wire.h), then both executors", run_draw_list},
      {"draw_list_file", "decode_draw_list (raster/draw_list_io.h), then both executors", run_draw_list_file},
  };
  return all;
}

const Target* find_target(std::string_view name) {
  for (const Target& t : targets())
    if (name == t.name) return &t;
  return nullptr;
}

}  // namespace lfm::fuzz
