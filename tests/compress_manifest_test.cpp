// The compact manifest of a compressed bundle (ref/bundle/manifest_arrays.h): the arrays out
// of manifest.json into manifest_arrays.bin and back, the bundle read back equal to the one
// written, the full text recovered byte for byte (what lfm view embeds), and a damaged
// sidecar or arrays object refused naming the file and the field, never a crash.
#include "raster/atomic_file.h"
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/manifest_arrays.h"
#include "ref/bundle/tiling.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "grid_bundle.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <tuple>
#include <utility>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

lfm::Bundle make_bundle(int rank, const char* mode) {
  lfm::Bundle b = lfm::test::grid_bundle(rank);
  lfm::compress_bundle(b, mode, 1);
  return b;
}

using lfm::test::bundle_read_error;

}  // namespace

TEST_CASE("compact manifest: the arrays move to manifest_arrays.bin, the bundle and the full text come back") {
  TempDir t("compact_rw");
  for (const char* mode : {"bc1", "vq"}) {
    CAPTURE(mode);
    const lfm::Bundle b = make_bundle(2, mode);
    lfm::write_bundle(b, t.path / "full", false, 1);
    lfm::write_bundle_compact_manifest(b, t.path / "compact", 1);
    lfm::write_bundle_compact_manifest(b, t.path / "compact3", 3);
    const json m = json::parse(lfm::read_file(t.path / "compact" / "manifest.json"));
    REQUIRE(m.contains("arrays"));
    CHECK(m["arrays"]["file"] == "manifest_arrays.bin");
    CHECK(!m["mesh"].contains("vertices"));
    CHECK(!m["owners"].contains("frames"));
    CHECK(!m["surface_maps"].contains("blocks"));
    CHECK(m["version"] == lfm::kBundleVersionCompressed);
    // Same bytes for any thread count; smaller than the full manifest.
    for (const char* f : {"manifest.json", "manifest_arrays.bin"})
      CHECK(lfm::read_file(t.path / "compact" / f) == lfm::read_file(t.path / "compact3" / f));
    const lfm::BundleBytes full = lfm::bundle_bytes(t.path / "full"), compact = lfm::bundle_bytes(t.path / "compact");
    CHECK(compact.manifest < full.manifest);
    CHECK(compact.surface == full.surface);
    CHECK(compact.total == compact.manifest + compact.surface + compact.view);
    // The full text, recovered: byte for byte the full manifest.
    CHECK(lfm::manifest_json_text(t.path / "compact" / "manifest.json") == lfm::read_file(t.path / "full" / "manifest.json"));
    CHECK(lfm::manifest_json_text(t.path / "full" / "manifest.json") == lfm::read_file(t.path / "full" / "manifest.json"));
    const lfm::Bundle r = lfm::read_bundle(t.path / "compact"), s = lfm::read_bundle(t.path / "full");
    CHECK(r.mesh.vertices == s.mesh.vertices);
    CHECK(r.mesh.triangles == s.mesh.triangles);
    REQUIRE(r.frames.size() == s.frames.size());
    for (std::size_t o = 0; o < r.frames.size(); ++o) {
      CHECK(r.frames[o].x == s.frames[o].x);
      CHECK(r.frames[o].z == s.frames[o].z);
    }
    CHECK(r.view_tiles == s.view_tiles);
    CHECK(r.surface_blocks == s.surface_blocks);
    CHECK(r.triangle_size == s.triangle_size);
    CHECK(r.terms[0].view[0].rgb == s.terms[0].view[0].rgb);
    // The folder is a bundle: it can be replaced by another write.
    lfm::check_bundle_folder(t.path / "compact");
  }
  // Only a compressed bundle has a compact manifest.
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 31, true);
  const lfm::Bundle plain =
      lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), lfm::test::factor_field(lf, lfm::factor::Method::svd, 1));
  CHECK_THROWS_AS(lfm::write_bundle_compact_manifest(plain, t.path / "plain", 1), std::logic_error);
}

TEST_CASE("compact manifest: the bytes counted without writing equal the files, and compressed_layout's equal the coded bundle's") {
  TempDir t("compact_count");
  const lfm::Bundle plain = lfm::test::grid_bundle(2);
  lfm::write_bundle(plain, t.path / "plain", false, 1);
  CHECK(lfm::manifest_bytes_as_written(plain, false) == lfm::bundle_bytes(t.path / "plain").manifest);
  CHECK_THROWS_AS(lfm::manifest_bytes_as_written(plain, true), std::logic_error);
  for (const char* mode : {"bc1", "vq", "vq+bc1"}) {
    CAPTURE(mode);
    lfm::CompressOptions o;
    o.mode = mode;
    const lfm::Bundle layout = lfm::compressed_layout(plain, o);
    lfm::Bundle b = plain;
    lfm::compress_bundle(b, o, 1);
    CHECK(layout.surface_atlas_width == b.surface_atlas_width);
    CHECK(layout.terms[0].view[0].file == b.terms[0].view[0].file);
    for (const bool compact : {false, true}) {
      CAPTURE(compact);
      const fs::path dir = t.path / (std::string(compact ? "c" : "f") + (mode[0] == 'b' ? "bc1" : mode[2] ? "vqb" : "vq"));
      if (compact) lfm::write_processed_bundle(b, dir, false, 1);  // lfm process's form
      else lfm::write_bundle(b, dir, false, 1);
      CHECK(fs::exists(dir / lfm::kManifestArraysFile) == compact);
      const long long on_disk = lfm::bundle_bytes(dir).manifest;
      CHECK(lfm::manifest_bytes_as_written(b, compact) == on_disk);
      CHECK(lfm::manifest_bytes_as_written(layout, compact) == on_disk);
    }
  }
}

TEST_CASE("compact manifest: a damaged sidecar or arrays object is refused naming the file and the field") {
  TempDir t("compact_bad");
  const lfm::Bundle b = make_bundle(1, "bc1");
  const fs::path dir = t.path / "b";
  lfm::write_bundle_compact_manifest(b, dir, 1);
  const std::string manifest = lfm::read_file(dir / "manifest.json");
  const std::string side = lfm::read_file(dir / "manifest_arrays.bin");
  REQUIRE(bundle_read_error(dir).empty());
  auto with_side = [&](const std::string& bytes) {
    lfm::write_file_atomic(dir / "manifest_arrays.bin", bytes);
    return bundle_read_error(dir);
  };
  CHECK(with_side(side.substr(0, 10)).find("manifest_arrays.bin") != std::string::npos);
  std::string bad = side;
  bad[0] = 'X';
  CHECK(with_side(bad).find("magic") != std::string::npos);
  bad = side;
  bad[8] ^= 1;
  CHECK(with_side(bad).find("plain_bytes") != std::string::npos);
  bad = side;
  bad[12] ^= 1;
  CHECK(with_side(bad).find("payload_bytes") != std::string::npos);
  CHECK(with_side(side + std::string(1 << 20, 'x')).find("more than") != std::string::npos);
  // Random damage to the deflated bytes: an error or a bundle the reader accepts, never a crash.
  std::mt19937 rng(7);
  for (int i = 0; i < 40; ++i) {
    bad = side;
    bad[16 + rng() % (side.size() - 16)] = static_cast<char>(rng());
    (void)with_side(bad);
  }
  lfm::write_file_atomic(dir / "manifest_arrays.bin", side);
  REQUIRE(bundle_read_error(dir).empty());

  const json m = json::parse(manifest);
  auto with = [&](const json& j) {
    lfm::write_file_atomic(dir / "manifest.json", lfm::json_text(j));
    return bundle_read_error(dir);
  };
  json j = m;
  j["arrays"]["file"] = "../manifest_arrays.bin";
  CHECK(with(j).find("arrays.file") != std::string::npos);
  j = m;
  j["arrays"]["fields"][0]["field"] = "version";
  CHECK(with(j).find("not an array a compact manifest moves") != std::string::npos);
  j = m;
  j["arrays"]["fields"][0]["shape"][0] = 1 << 30;
  CHECK(with(j).find("arrays.fields[0].shape") != std::string::npos);
  j = m;
  j["arrays"]["fields"][1] = j["arrays"]["fields"][0];
  CHECK(with(j).find("described twice") != std::string::npos);
  j = m;
  j["mesh"]["vertices"] = json::array();
  CHECK(with(j).find("in the manifest too") != std::string::npos);
  j = m;
  j["version"] = 2;
  j.erase("compression");
  CHECK(with(j).find("arrays") != std::string::npos);
  fs::remove(dir / "manifest_arrays.bin");
  CHECK(with(m).find("manifest_arrays.bin") != std::string::npos);
}

TEST_CASE("compact manifest: narrow integers, deltas, null rows and derived frames come back exactly") {
  TempDir t("compact_codec");
  lfm::write_bundle(make_bundle(2, "bc1"), t.path / "full", false, 1);
  const json full = json::parse(lfm::read_file(t.path / "full" / "manifest.json"));
  // Splits `m`, writes the sidecar, joins it back: the descriptions, and the joined manifest.
  auto round_trip = [&](const json& m) {
    json c = m;
    lfm::write_file_atomic(t.path / "full" / lfm::kManifestArraysFile, lfm::split_manifest_arrays(c));
    json d = c["arrays"]["fields"];
    lfm::join_manifest_arrays(c, t.path / "full", "manifest.json");
    return std::make_pair(d, c);
  };
  auto described = [](const json& fields, const std::string& name) {
    for (const json& f : fields)
      if (f["field"] == name) return f;
    return json();
  };
  auto [fields, back] = round_trip(full);
  CHECK(back == full);
  // GenVerInfo's frames are not stored; the grid's small integers are bytes, the origins deltas.
  CHECK(described(fields, "owners.frames")["derived"] == "GenVerInfo");
  CHECK(described(fields, "mesh.triangles")["type"] == "u8");
  CHECK(described(fields, "surface_maps.blocks")["delta"] == true);
  CHECK(described(fields, "view_maps.tiles")["delta"] == true);
  CHECK_FALSE(described(fields, "mesh.triangles").contains("delta"));

  // Null rows and groups (rank-0 owners): no deltas, the null code, back as null.
  json m = full;
  m["view_maps"]["tiles"][1] = nullptr;
  m["surface_maps"]["blocks"][0][1] = nullptr;
  std::tie(fields, back) = round_trip(m);
  CHECK(back == m);
  CHECK_FALSE(described(fields, "view_maps.tiles").contains("delta"));
  // A frame GenVerInfo does not give (one bit off): the frames are stored, and come back.
  m = full;
  m["owners"]["frames"][2][4] = std::nextafter(m["owners"]["frames"][2][4].get<double>(), 2.0);
  std::tie(fields, back) = round_trip(m);
  CHECK(back == m);
  CHECK_FALSE(described(fields, "owners.frames").contains("derived"));
  // Values beyond 16 bits, and negative ones: 32-bit integers.
  m = full;
  m["surface_maps"]["triangle_size"][0] = 70000;
  m["surface_maps"]["blocks"][1][0][0] = -5;
  std::tie(fields, back) = round_trip(m);
  CHECK(back == m);
  CHECK(described(fields, "surface_maps.triangle_size")["type"] == "i32");
  CHECK(described(fields, "surface_maps.blocks")["type"] == "i32");
  CHECK(described(fields, "mesh.triangles")["type"] == "u8");

  // A damaged description is refused naming the field: a derivation for another array or by
  // another rule, more frames than the mesh has owners, an unknown type, a delta on doubles,
  // an unknown key; and the first form's file by its magic.
  lfm::write_bundle_compact_manifest(make_bundle(2, "bc1"), t.path / "c", 1);
  const json cm = json::parse(lfm::read_file(t.path / "c" / "manifest.json"));
  auto with = [&](const json& j) {
    lfm::write_file_atomic(t.path / "c" / "manifest.json", lfm::json_text(j));
    return bundle_read_error(t.path / "c");
  };
  REQUIRE(with(cm).empty());
  int frames_at = -1, vertices_at = -1;
  for (std::size_t i = 0; i < cm["arrays"]["fields"].size(); ++i) {
    if (cm["arrays"]["fields"][i]["field"] == "owners.frames") frames_at = static_cast<int>(i);
    if (cm["arrays"]["fields"][i]["field"] == "mesh.vertices") vertices_at = static_cast<int>(i);
  }
  REQUIRE(frames_at >= 0);
  REQUIRE(vertices_at >= 0);
  const std::string fa = "arrays.fields[" + std::to_string(frames_at) + "]";
  json j = cm;
  j["arrays"]["fields"][frames_at]["derived"] = "cross";
  CHECK(with(j).find(fa + ".derived") != std::string::npos);
  j = cm;
  j["arrays"]["fields"][frames_at]["shape"][0] = j["arrays"]["fields"][frames_at]["shape"][0].get<int>() + 1;
  CHECK(with(j).find("frames described") != std::string::npos);
  j = cm;
  j["arrays"]["fields"][0]["type"] = "u64";
  CHECK(with(j).find("arrays.fields[0].type") != std::string::npos);
  j = cm;
  j["arrays"]["fields"][vertices_at]["delta"] = true;
  CHECK(with(j).find(".delta") != std::string::npos);
  j = cm;
  j["arrays"]["fields"][0]["order"] = "rows";
  CHECK(with(j).find("arrays.fields[0].order") != std::string::npos);
  REQUIRE(with(cm).empty());
  std::string side = lfm::read_file(t.path / "c" / lfm::kManifestArraysFile);
  side.replace(0, 8, lfm::kManifestArraysMagicV1, 8);
  lfm::write_file_atomic(t.path / "c" / lfm::kManifestArraysFile, side);
  CHECK(bundle_read_error(t.path / "c").find("LFMARR1") != std::string::npos);
}
