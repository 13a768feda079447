// Compressed bundles (ref/bundle/compress.h): BC1 encoding independent of the thread count,
// the padding rule, the KTX file written and read back byte for byte, every damaged header
// field refused naming the file and the field, version 3 marking the bundle, and the draw
// list carrying the blocks so that each profile decodes them (render.h).
#include "raster/bc1.h"
#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/tiling.h"
#include "ref/render/bc1_faults.h"
#include "ref/render/render.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "grid_bundle.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <random>
#include <tuple>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

lfm::Bundle make_bundle(int rank = 2) { return lfm::test::grid_bundle(rank); }

using lfm::test::bundle_read_error;

std::vector<std::uint8_t> random_rgb(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> v(static_cast<std::size_t>(w) * h * 3);
  for (auto& x : v) x = static_cast<std::uint8_t>(rng() & 0xFF);
  return v;
}

// Writes `one` to d1 on one thread and `three` to d3 on two: every file the same bytes.
void check_written_alike(const lfm::Bundle& one, const lfm::Bundle& three, const fs::path& d1, const fs::path& d3) {
  lfm::write_bundle(one, d1, false, 1);
  lfm::write_bundle(three, d3, false, 2);
  for (const auto& e : fs::directory_iterator(d1)) {
    CAPTURE(e.path().string());
    CHECK(lfm::read_file(e.path()) == lfm::read_file(d3 / e.path().filename()));
  }
}

}  // namespace

TEST_CASE("encode_bc1: the blocks do not depend on the thread count, and padding is ignored") {
  const int w = 24, h = 16;
  const auto rgb = random_rgb(w, h, 7);
  const auto one = lfm::encode_bc1(rgb.data(), w, h, w, h, 1);
  CHECK(one.size() == static_cast<std::size_t>(w / 4 * h / 4 * 8));
  CHECK(lfm::encode_bc1(rgb.data(), w, h, w, h, 3) == one);
  // Padding texels (x >= 22) carry no weight: changing them changes no block.
  auto changed = rgb;
  for (int y = 0; y < h; ++y)
    for (int x = 22; x < w; ++x) changed[(y * w + x) * 3] ^= 0x80;
  CHECK(lfm::encode_bc1(changed.data(), w, h, 22, h, 2) == lfm::encode_bc1(rgb.data(), w, h, 22, h, 1));
  CHECK(lfm::encode_bc1(changed.data(), w, h, w, h, 1) != one);
  // A block of one colour that RGB565 holds exactly decodes to it exactly.
  std::vector<std::uint8_t> flat(16 * 3);
  // (255, 130, 0) is RGB565 (31, 32, 0) expanded by bit replication: 130 = (32 << 2) | (32 >> 4).
  for (int t = 0; t < 16; ++t) flat[3 * t] = 255, flat[3 * t + 1] = 130, flat[3 * t + 2] = 0;
  const auto block = lfm::encode_bc1(flat.data(), 4, 4, 4, 4, 1);
  const auto dec = lfm::raster::decode_bc1(block.data(), 4, 4, lfm::raster::Bc1Decode::ext_spec);
  CHECK(dec == flat);
}

TEST_CASE("compress_bundle: atlases padded to multiples of 4, texels the ext_spec decode of the blocks") {
  lfm::Bundle b = make_bundle();
  const int sw = b.surface_atlas_width, sh = b.surface_atlas_height;
  const lfm::Bundle plain = b;
  lfm::compress_bundle(b, "bc1", 2);
  CHECK(b.compression.active());
  CHECK(b.compression.encoder == "libsquish");
  CHECK(b.surface_atlas_width == lfm::bc1_padded(sw));
  CHECK(b.surface_atlas_height == lfm::bc1_padded(sh));
  CHECK(b.surface_atlas_width % 4 == 0);
  CHECK(b.view_atlas_height % 4 == 0);
  int atlases = 0;
  double se = 0;
  long long n = 0;
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (int s = 0; s < 2; ++s)
      for (auto [a, p] : {std::pair{&b.terms[k].surface[s], &plain.terms[k].surface[s]},
                          std::pair{&b.terms[k].view[s], &plain.terms[k].view[s]}}) {
        if (!a->present()) continue;
        ++atlases;
        CHECK(a->format == lfm::AtlasFormat::bc1);
        CHECK(a->file.substr(a->file.size() - 4) == ".ktx");
        CHECK(a->bc1.size() == static_cast<std::size_t>(a->width / 4) * (a->height / 4) * 8);
        CHECK(a->rgb == lfm::raster::decode_bc1(a->bc1.data(), a->width, a->height, lfm::raster::Bc1Decode::ext_spec));
        for (int y = 0; y < p->height; ++y)
          for (int x = 0; x < p->width * 3; ++x) {
            const double d = double(a->rgb[(y * a->width) * 3 + x]) - p->rgb[(y * p->width) * 3 + x];
            se += d * d;
            ++n;
          }
      }
  CHECK(atlases > 2);
  // BC1 spends 4 bits per texel: the error is that of a lossy code, but a small one.
  const double rms = std::sqrt(se / n);
  CAPTURE(rms);
  CHECK(rms < 12.0);
  CHECK_THROWS(lfm::compress_bundle(b, "bc1", 1));  // already compressed
  CHECK_THROWS_AS(lfm::check_compress_mode("dxt9"), std::invalid_argument);
}

TEST_CASE("write_bundle / read_bundle: a BC1 bundle is version 3, its KTX blocks and texels survive") {
  TempDir t("compress_rw");
  lfm::Bundle b = make_bundle();
  lfm::compress_bundle(b, "bc1", 1);
  lfm::write_bundle(b, t.path / "one", false, 1);
  lfm::write_bundle(b, t.path / "two", false, 3);
  const json m = json::parse(lfm::read_file(t.path / "one" / "manifest.json"));
  CHECK(m["version"] == lfm::kBundleVersionCompressed);
  CHECK(m["compression"]["mode"] == "bc1");
  CHECK(m["compression"]["encoder_flags"] == json({"kDxt1", "kColourIterativeClusterFit"}));
  for (const auto& e : fs::directory_iterator(t.path / "one")) {
    CAPTURE(e.path().string());
    CHECK(lfm::read_file(e.path()) == lfm::read_file(t.path / "two" / e.path().filename()));
    CHECK(e.path().extension() != ".png");
  }
  const lfm::Bundle r = lfm::read_bundle(t.path / "one");
  CHECK(r.compression.mode == "bc1");
  CHECK(r.surface_atlas_width == b.surface_atlas_width);
  for (std::size_t k = 0; k < b.terms.size(); ++k)
    for (int s = 0; s < 2; ++s) {
      CHECK(r.terms[k].surface[s].bc1 == b.terms[k].surface[s].bc1);
      CHECK(r.terms[k].surface[s].rgb == b.terms[k].surface[s].rgb);
      CHECK(r.terms[k].view[s].bc1 == b.terms[k].view[s].bc1);
      CHECK(r.terms[k].view[s].rgb == b.terms[k].view[s].rgb);
    }
  const std::string ktx = lfm::read_file(t.path / "one" / b.terms[0].view[0].file);
  CHECK(ktx.size() == 64 + 28 + 4 + b.terms[0].view[0].bc1.size());
  CHECK(ktx.substr(64 + 4, 14) == "KTXorientation");
  const auto bytes = lfm::bundle_bytes(t.path / "one");
  CHECK(bytes.surface > 0);
  CHECK(bytes.view > 0);
}

TEST_CASE("read_bundle: a damaged KTX atlas or compression field is refused naming the file and field") {
  TempDir t("compress_bad");
  lfm::Bundle b = make_bundle(1);
  lfm::compress_bundle(b, "bc1", 1);
  const fs::path dir = t.path / "b";
  lfm::write_bundle(b, dir, false, 1);
  const std::string file = b.terms[0].surface[0].file;
  const std::string good = lfm::read_file(dir / file);
  const std::string manifest = lfm::read_file(dir / "manifest.json");
  struct Damage {
    std::size_t at;
    const char* field;
  };
  for (const Damage d : {Damage{0, "identifier"}, Damage{12, "endianness"}, Damage{16, "glType"},
                         Damage{28, "glInternalFormat"}, Damage{32, "glBaseInternalFormat"},
                         Damage{36, "pixelWidth"}, Damage{40, "pixelHeight"}, Damage{52, "numberOfFaces"},
                         Damage{56, "numberOfMipmapLevels"}, Damage{60, "bytesOfKeyValueData"},
                         Damage{64 + 28, "imageSize"}}) {
    std::string bad = good;
    bad[d.at] = static_cast<char>(bad[d.at] ^ 0x11);
    lfm::write_file_atomic(dir / file, bad);
    const std::string e = bundle_read_error(dir);
    CAPTURE(d.field);
    CAPTURE(e);
    CHECK(e.find(file) != std::string::npos);
    CHECK(e.find(d.field) != std::string::npos);
  }
  lfm::write_file_atomic(dir / file, good.substr(0, good.size() - 1));
  CHECK(bundle_read_error(dir).find("size") != std::string::npos);
  lfm::write_file_atomic(dir / file, good + std::string(1 << 17, 'x'));
  CHECK(bundle_read_error(dir).find("more than") != std::string::npos);
  lfm::write_file_atomic(dir / file, good.substr(0, 20));
  CHECK(bundle_read_error(dir).find("header") != std::string::npos);
  lfm::write_file_atomic(dir / file, good);
  CHECK(bundle_read_error(dir).empty());

  // The manifest: version 3 needs its compression; an unknown mode is refused; a version-1
  // manifest naming a .ktx atlas is refused (it would otherwise be decoded as a PNG).
  json m = json::parse(manifest);
  auto with = [&](const json& j) { lfm::write_file_atomic(dir / "manifest.json", j.dump()); return bundle_read_error(dir); };
  json no_comp = m;
  no_comp.erase("compression");
  CHECK(with(no_comp).find("compression") != std::string::npos);
  json vq = m;
  vq["compression"]["mode"] = "astc";
  CHECK(with(vq).find("compression.mode") != std::string::npos);
  json v1 = m;
  v1["version"] = 1;
  v1.erase("compression");
  CHECK(with(v1).find("uncompressed bundle are .png files") != std::string::npos);
  json v4 = m;
  v4["version"] = 4;
  CHECK(with(v4).find("version") != std::string::npos);
  lfm::write_file_atomic(dir / "manifest.json", manifest);
  CHECK(bundle_read_error(dir).empty());
}

TEST_CASE("build_draw_list: BC1 atlases go in as blocks, and under exact they render as their ext_spec texels") {
  lfm::Bundle b = make_bundle();
  lfm::compress_bundle(b, "bc1", 1);
  const lfm::CameraView& cam = lfm::bundle_camera(b, "front");
  const lfm::raster::DrawList L = lfm::build_draw_list(b, cam);
  int bc1 = 0;
  for (const auto& t : L.textures)
    if (t.format == lfm::raster::TextureFormat::bc1) {
      ++bc1;
      CHECK(t.texels.size() == static_cast<std::size_t>(t.width / 4) * (t.height / 4) * 8);
    }
  CHECK(bc1 > 2);
  // The same bundle with its decoded texels as plain RGB8 atlases: under a profile whose
  // decode is the EXT formula the frames are identical.
  lfm::Bundle plain = b;
  for (auto& term : plain.terms)
    for (int s = 0; s < 2; ++s)
      for (lfm::Atlas* a : {&term.surface[s], &term.view[s]}) {
        a->format = lfm::AtlasFormat::png;
        a->bc1.clear();
      }
  const lfm::raster::Profile& exact = lfm::raster::profile_exact();
  REQUIRE(exact.bc1_decode == lfm::raster::Bc1Decode::ext_spec);
  const auto f1 = lfm::render_frame(b, cam, exact, lfm::RenderFault::none, 1);
  const auto f2 = lfm::render_frame(plain, cam, exact, lfm::RenderFault::none, 1);
  CHECK(f1.pixels == f2.pixels);
}

TEST_CASE("bc1_faults: without a fault the EXT formula itself, and every bc1 fault changes the texels") {
  // Random blocks (half in the 3-colour mode, some with equal endpoints) on a 16 x 8 texture.
  std::mt19937 rng(11);
  const int w = 16, h = 8;
  std::vector<std::uint8_t> blocks(static_cast<std::size_t>(w / 4) * (h / 4) * 8);
  for (std::size_t b = 0; b < blocks.size() / 8; ++b) {
    for (int i = 0; i < 8; ++i) blocks[8 * b + i] = static_cast<std::uint8_t>(rng() & 0xFF);
    if (b % 4 == 3) blocks[8 * b + 2] = blocks[8 * b], blocks[8 * b + 3] = blocks[8 * b + 1];  // equal
  }
  CHECK(lfm::faulty_bc1_texels(blocks.data(), w, h, lfm::Bc1Fault::none) ==
        lfm::raster::decode_bc1(blocks.data(), w, h, lfm::raster::Bc1Decode::ext_spec));
  // 65,536 random endpoint pairs (both modes), every texel at index 2, then at index 3.
  for (int n = 0; n < 65536; ++n) {
    std::uint8_t blk[8];
    const std::uint32_t r = rng();
    for (int i = 0; i < 4; ++i) blk[i] = static_cast<std::uint8_t>(r >> (8 * i));
    for (int i = 4; i < 8; ++i) blk[i] = static_cast<std::uint8_t>(n % 2 ? 0xAA : 0xFF);  // index 2 / 3
    const auto a = lfm::faulty_bc1_texels(blk, 4, 4, lfm::Bc1Fault::none);
    const auto b = lfm::raster::decode_bc1(blk, 4, 4, lfm::raster::Bc1Decode::ext_spec);
    if (a != b) {
      CAPTURE(n);
      REQUIRE(a == b);
    }
  }
  for (lfm::RenderFault f : {lfm::RenderFault::bc1_thirds_rounding, lfm::RenderFault::bc1_no_three_colour,
                             lfm::RenderFault::bc1_blocks_transposed}) {
    CAPTURE(lfm::to_string(f));
    REQUIRE(lfm::is_bc1_fault(f));
    CHECK(lfm::faulty_bc1_texels(blocks.data(), w, h, lfm::bc1_fault_of(f)) !=
          lfm::faulty_bc1_texels(blocks.data(), w, h, lfm::Bc1Fault::none));
  }
  // A bundle without BC1 atlases refuses the bc1 faults.
  const lfm::Bundle b = make_bundle(1);
  CHECK_THROWS_AS(lfm::build_draw_list(b, lfm::bundle_camera(b, "front"), lfm::RenderFault::bc1_no_three_colour),
                  std::invalid_argument);
}

TEST_CASE("vq and vq+bc1 bundles: exact integer texels read back, any thread count, damage refused by field") {
  TempDir t("compress_vq");
  for (const char* mode : {"vq", "vq+bc1"}) {
    CAPTURE(mode);
    lfm::CompressOptions o;
    o.mode = mode;
    o.vq.codebook_size = 16;
    lfm::Bundle one = make_bundle(), three = make_bundle();
    lfm::compress_bundle(one, o, 1);
    lfm::compress_bundle(three, o, 3);
    const fs::path d1 = t.path / (std::string(mode) == "vq" ? "vq1" : "vb1"), d3 = t.path / (std::string(mode) == "vq" ? "vq3" : "vb3");
    check_written_alike(one, three, d1, d3);
    const lfm::Bundle r = lfm::read_bundle(d1);
    CHECK(r.compression.mode == mode);
    CHECK(r.compression.vq_codebook_size == 16);
    const bool bc1 = std::string(mode) == "vq+bc1";
    for (std::size_t k = 0; k < one.terms.size(); ++k)
      for (int s = 0; s < 2; ++s)
        for (auto [a, b] : {std::pair{&one.terms[k].surface[s], &r.terms[k].surface[s]},
                            std::pair{&one.terms[k].view[s], &r.terms[k].view[s]}}) {
          if (!a->present()) continue;
          CHECK(b->rgb == a->rgb);
          CHECK(b->bc1 == a->bc1);
          CHECK(b->format == (bc1 ? lfm::AtlasFormat::vq_bc1 : lfm::AtlasFormat::vq));
          if (bc1) {
            CHECK(b->width % 4 == 0);
            CHECK(b->rgb == lfm::raster::decode_bc1(b->bc1.data(), b->width, b->height, lfm::raster::Bc1Decode::ext_spec));
          }
        }
    // The draw list: BC1 blocks for vq+bc1, RGB8 texels for vq.
    const lfm::raster::DrawList L = lfm::build_draw_list(r, lfm::bundle_camera(r, "front"));
    CHECK(L.textures.back().format == (bc1 ? lfm::raster::TextureFormat::bc1 : lfm::raster::TextureFormat::rgb8));
  }
  // A damaged .vqbc1 file: each header field and an index out of range.
  const lfm::Bundle b = lfm::read_bundle(t.path / "vb1");
  const std::string file = b.terms[0].view[0].file;
  const std::string good = lfm::read_file(t.path / "vb1" / file);
  for (auto [at, field] : {std::pair{0, "magic"}, std::pair{8, "width"}, std::pair{12, "height"},
                           std::pair{18, "codewords"}, std::pair{20, "index_bytes"}}) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x40);
    lfm::write_file_atomic(t.path / "vb1" / file, bad);
    const std::string e = bundle_read_error(t.path / "vb1");
    CAPTURE(field);
    CAPTURE(e);
    CHECK(e.find(file) != std::string::npos);
    CHECK(e.find(field) != std::string::npos);
  }
  std::string bad = good;
  bad.back() = static_cast<char>(0xFF);  // an index past the 16 codewords
  lfm::write_file_atomic(t.path / "vb1" / file, bad);
  CHECK(bundle_read_error(t.path / "vb1").find("indices[") != std::string::npos);
  lfm::write_file_atomic(t.path / "vb1" / file, good);
  CHECK(bundle_read_error(t.path / "vb1").empty());
  lfm::CompressOptions wrong;
  wrong.mode = "vq+bc1";
  wrong.vq.block = 2;
  CHECK_THROWS_AS(lfm::check_compress_options(wrong), std::invalid_argument);
}

TEST_CASE("quant_byte: every byte and step, the nearest multiple, ties to the even multiple, no bias over a period") {
  for (int step = 1; step <= lfm::kQuantMaxStep; ++step) {
    CAPTURE(step);
    const int top = 255 / step * step;
    long long bias = 0;
    const int period = 2 * step, whole = 256 / period * period;  // the bytes of whole periods
    for (int v = 0; v < 256; ++v) {
      const int q = lfm::quant_byte(static_cast<std::uint8_t>(v), step);
      REQUIRE(q % step == 0);
      REQUIRE(q <= top);
      if (v >= top) {
        REQUIRE(q == top);  // above the largest multiple: clipped to it
        continue;
      }
      const int r = v % step;
      REQUIRE(std::abs(q - v) <= step / 2);
      if (2 * r == step) REQUIRE((q / step) % 2 == 0);  // a tie: the even multiple
      if (v < whole && whole <= top) bias += q - v;
    }
    CHECK(lfm::quant_byte(0, step) == 0);
    if (2 * step <= top) CHECK(bias == 0);
  }
  // Step 1 leaves every byte.
  for (int v = 0; v < 256; ++v) CHECK(lfm::quant_byte(static_cast<std::uint8_t>(v), 1) == v);
  CHECK(lfm::quant_step({}, 3) == 1);
  CHECK(lfm::quant_step({1, 16}, 0) == 1);
  CHECK(lfm::quant_step({1, 16}, 1) == 16);
  CHECK(lfm::quant_step({1, 16}, 5) == 16);
  CHECK(lfm::quant_step({2, 8, 4}, 2) == 4);
}

TEST_CASE("quant bundles: each term's texels rounded to its step, PNG files any reader reads, any thread count, damage refused") {
  TempDir t("compress_quant");
  const lfm::Bundle plain = make_bundle(3);
  lfm::CompressOptions o;
  o.mode = "quant";
  o.quant_steps = {1, 4, 16};
  lfm::Bundle one = plain, three = plain;
  lfm::compress_bundle(one, o, 1);
  lfm::compress_bundle(three, o, 3);
  CHECK(one.compression.mode == "quant");
  CHECK(one.compression.quant_steps == std::vector<int>{1, 4, 16});
  int changed = 0;
  for (std::size_t k = 0; k < plain.terms.size(); ++k)
    for (int s = 0; s < 2; ++s)
      for (auto [p, q, q3] : {std::tuple{&plain.terms[k].surface[s], &one.terms[k].surface[s], &three.terms[k].surface[s]},
                              std::tuple{&plain.terms[k].view[s], &one.terms[k].view[s], &three.terms[k].view[s]}}) {
        if (!p->present()) continue;
        CAPTURE(q->file);
        CHECK(q->file == p->file);  // sizes and names kept: PNG
        CHECK(q->width == p->width);
        CHECK(q->format == lfm::AtlasFormat::png);
        CHECK(q->stored == q3->stored);
        CHECK(q->stored.substr(1, 3) == "PNG");
        const int step = lfm::quant_step(o.quant_steps, static_cast<int>(k));
        REQUIRE(q->rgb.size() == p->rgb.size());
        for (std::size_t i = 0; i < p->rgb.size(); ++i) {
          REQUIRE(q->rgb[i] == lfm::quant_byte(p->rgb[i], step));
          changed += q->rgb[i] != p->rgb[i];
        }
      }
  CHECK(changed > 0);
  const fs::path d1 = t.path / "q1", d3 = t.path / "q3";
  check_written_alike(one, three, d1, d3);
  // Read back: the PNG texels, the record, version 3; the atlas files are the stored bytes.
  const lfm::Bundle r = lfm::read_bundle(d1);
  CHECK(r.compression.mode == "quant");
  CHECK(r.compression.quant_steps == std::vector<int>{1, 4, 16});
  CHECK(lfm::read_file(d1 / one.terms[1].surface[0].file) == one.terms[1].surface[0].stored);
  for (std::size_t k = 0; k < one.terms.size(); ++k)
    for (int s = 0; s < 2; ++s) {
      CHECK(r.terms[k].surface[s].rgb == one.terms[k].surface[s].rgb);
      CHECK(r.terms[k].view[s].rgb == one.terms[k].view[s].rgb);
    }
  const json m = json::parse(lfm::read_file(d1 / "manifest.json"));
  CHECK(m["version"] == 3);
  CHECK(m["compression"]["file_format"] == "PNG");
  // A damaged record.
  const std::string manifest = lfm::read_file(d1 / "manifest.json");
  auto with = [&](const json& j) { lfm::write_file_atomic(d1 / "manifest.json", j.dump()); return bundle_read_error(d1); };
  for (const json& steps : {json(), json::array(), json{0}, json{1, 129}, json{1.5}, json("1,16")}) {
    json bad = m;
    if (steps.is_null()) bad["compression"].erase("quant_steps");
    else bad["compression"]["quant_steps"] = steps;
    CAPTURE(steps.dump());
    CHECK(with(bad).find("compression.quant_steps") != std::string::npos);
  }
  json png = m;
  png["compression"]["file_format"] = "LFMVQ1";
  CHECK(with(png).find("file_format") != std::string::npos);
  lfm::write_file_atomic(d1 / "manifest.json", manifest);
  CHECK(bundle_read_error(d1).empty());
  // Options: steps only with quant, each 1 .. kQuantMaxStep; quant alone takes the defaults.
  lfm::CompressOptions w;
  w.mode = "vq";
  w.quant_steps = {2};
  CHECK_THROWS_AS(lfm::check_compress_options(w), std::invalid_argument);
  w.mode = "quant";
  for (int bad : {0, lfm::kQuantMaxStep + 1, -3}) {
    w.quant_steps = {1, bad};
    CHECK_THROWS_AS(lfm::check_compress_options(w), std::invalid_argument);
  }
  lfm::Bundle d = plain;
  lfm::compress_bundle(d, "quant", 1);
  CHECK(d.compression.quant_steps == lfm::kQuantDefaultSteps);
  CHECK(d.terms[0].surface[0].rgb == plain.terms[0].surface[0].rgb);
}
