// The compression settings of lfm sweep (ref/studies/budget_compression.h, sweep.h): compressed
// rows beside the uncompressed one of the same factorization, their bytes (file and GPU) and
// the raw light field's, the same rows for any thread count, the resume, a sweep.csv written
// before the compression columns, the options, and the compression chart.
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/studies/budget_compression.h"
#include "ref/studies/eval.h"
#include "ref/studies/sweep.h"
#include "ref/studies/sweep_chart.h"
#include "temp_dir.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kCube = std::string(LFM_SOURCE_DIR) + "/cases/cube.json";

lfm::SweepOptions cube_options(int threads) {
  lfm::SweepOptions o;
  o.methods = {"svd"};
  o.ranks = {1};
  o.view_resolutions = {8};
  o.threads = threads;
  o.stability = false;
  o.captured = 1;
  o.compressions = {"none", "vq4x16", "vq1x8"};
  return o;
}

// The CSV without its time columns: what must be the same for any thread count.
std::string without_times(const std::vector<lfm::SweepRow>& rows) {
  const std::vector<std::string> cols = lfm::sweep_columns();
  std::set<std::size_t> time;
  for (const std::string& t : lfm::sweep_time_columns())
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == t) time.insert(i);
  std::istringstream in(lfm::sweep_csv(rows));
  std::string out;
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::size_t i = 0;
    for (std::string f; std::getline(fields, f, ','); ++i) out += (time.count(i) ? std::string("T") : f) + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

TEST_CASE("sweep with compression: compressed rows share the factorization, bytes counted, any thread count") {
  TempDir dir("sweep_compress"), dir1("sweep_compress_1");
  const lfm::SweepResult r = lfm::run_sweep(kCube, cube_options(2), dir.path);
  REQUIRE(r.rows.size() == 3);
  const lfm::SweepRow& none = r.rows[0];
  CHECK(none.setting.compression == "none");
  CHECK(none.setting.key() == none.setting.factor_key());  // an uncompressed row keeps its key
  for (std::size_t i = 1; i < 3; ++i) {
    const lfm::SweepRow& c = r.rows[i];
    INFO(c.setting.key());
    CHECK(c.setting.key() == none.setting.key() + "/" + c.setting.compression);
    CHECK(c.setting.factor_key() == none.setting.factor_key());
    CHECK(c.setting.label().find(c.setting.compression) != std::string::npos);
    // The same factors and tiling.
    CHECK(c.rel_error == none.rel_error);
    CHECK(c.term_passes == none.term_passes);
    // The manifest counted as the compressed bundle is written: compact (the uncompressed
    // row's is manifest.json as JSON text).
    CHECK(c.manifest_form == lfm::kManifestCompact);
    CHECK(c.manifest_bytes > 0);
    CHECK(c.manifest_bytes != none.manifest_bytes);
    CHECK(c.shared.find("+factor+tile") != std::string::npos);
    // VQ atlases decoded to RGB8: the same texture memory as the PNG atlases (RGBA8).
    CHECK(c.gpu_bytes == none.gpu_bytes);
    CHECK(c.bundle_bytes == c.surface_bytes + c.view_bytes + c.manifest_bytes);
    CHECK(c.light_field_bytes == none.light_field_bytes);
    CHECK(c.photo_bytes == none.photo_bytes);
    CHECK(std::isfinite(c.psnr_interior));
    CHECK(c.psnr_interior > 10);
    CHECK(c.compress_s > 0);
  }
  // vq1x8: 8 colours per atlas cost accuracy that vq4x16 (16 blocks of 4x4) need not: both
  // below the uncompressed row.
  CHECK(r.rows[2].psnr_interior < none.psnr_interior);
  CHECK(none.manifest_form == "full");
  CHECK(none.gpu_bytes > 0);
  CHECK(none.light_field_bytes > 0);
  // The cube's 24 photographs at its rig size, three bytes a pixel.
  CHECK(none.photo_bytes > 0);
  CHECK(none.photo_bytes % 3 == 0);

  // One thread: the same rows (VQ codes do not depend on the thread count).
  const lfm::SweepResult r1 = lfm::run_sweep(kCube, cube_options(1), dir1.path);
  CHECK(without_times(r1.rows) == without_times(r.rows));

  // A rerun recomputes nothing; a new compression computes only its rows.
  lfm::SweepOptions more = cube_options(2);
  const lfm::SweepResult again = lfm::run_sweep(kCube, more, dir.path);
  CHECK(again.computed == 0);
  more.compressions.push_back("vq2x4");
  const lfm::SweepResult added = lfm::run_sweep(kCube, more, dir.path);
  CHECK(added.computed == 1);
  REQUIRE(added.rows.size() == 4);
  CHECK(added.rows[3].setting.compression == "vq2x4");
  CHECK(without_times({added.rows[0], added.rows[1], added.rows[2]}) == without_times(r.rows));
  // A setting added to the resumed sweep: computed alone, its row last, the factorization
  // and the texture memory the uncompressed row's, its bytes the files'.
  auto add_setting = [&](const std::string& setting) {
    more.compressions.push_back(setting);
    const lfm::SweepResult res = lfm::run_sweep(kCube, more, dir.path);
    CHECK(res.computed == 1);
    REQUIRE(res.rows.size() == more.compressions.size());
    const lfm::SweepRow row = res.rows.back();
    CHECK(row.setting.compression == setting);
    CHECK(row.rel_error == none.rel_error);
    CHECK(row.gpu_bytes == none.gpu_bytes);
    CHECK(row.bundle_bytes == row.surface_bytes + row.view_bytes + row.manifest_bytes);
    CHECK(std::isfinite(row.psnr_interior));
    return row;
  };
  // quant: PNG atlases of rounded texels, their bytes the PNG files (smaller than the
  // uncompressed row's faster deflate with its JSON manifest).
  const lfm::SweepRow qr = add_setting("quant1-4");
  CHECK(qr.bundle_bytes < none.bundle_bytes);
  CHECK(std::abs(qr.psnr_interior - none.psnr_interior) < 3);
  // pack: the same steps' texels (but the hypotenuses) in fewer bytes, nearly the same PSNR.
  const lfm::SweepRow pr = add_setting("pack1-4");
  CHECK(pr.surface_bytes + pr.view_bytes < qr.surface_bytes + qr.view_bytes);
  CHECK(std::abs(pr.psnr_interior - qr.psnr_interior) < 0.1);
}

TEST_CASE("sweep: kept compressed rows that counted the full manifest are recounted, nothing coded again") {
  for (const bool keep : {false, true}) {
    CAPTURE(keep);
    TempDir dir(keep ? "sweep_recount_kept" : "sweep_recount");
    lfm::SweepOptions o = cube_options(2);
    o.compressions = {"none", "vq4x16"};
    o.keep_bundles = keep;
    const lfm::SweepResult r = lfm::run_sweep(kCube, o, dir.path);
    REQUIRE(r.rows.size() == 2);
    // The file an earlier version wrote: no `manifest` column, the compressed row's manifest
    // the uncompressed bundle's JSON.
    std::vector<lfm::SweepRow> old = r.rows;
    old[1].manifest_bytes = old[0].manifest_bytes;
    old[1].bundle_bytes = old[1].surface_bytes + old[1].view_bytes + old[1].manifest_bytes;
    old[1].compress_s = 1e6;  // a kept row keeps its time columns: not coded again
    std::istringstream in(lfm::sweep_csv(old));
    std::string text;
    for (std::string line; std::getline(in, line);) text += line.substr(0, line.rfind(',')) + "\n";
    spit(dir.path / "sweep.csv", text);
    const std::vector<lfm::SweepRow> read = lfm::read_sweep_csv(dir.path / "sweep.csv");
    REQUIRE(read.size() == 2);
    CHECK(read[1].manifest_form == "full");
    const lfm::SweepResult again = lfm::run_sweep(kCube, o, dir.path);
    CHECK(again.computed == 0);
    // From the kept bundle nothing is captured or tiled (no held-out camera rendered).
    CHECK(again.cameras.empty() == keep);
    REQUIRE(again.rows.size() == 2);
    CHECK(again.rows[1].manifest_form == lfm::kManifestCompact);
    CHECK(again.rows[1].compress_s == 1e6);
    CHECK(without_times(again.rows) == without_times(r.rows));
  }
}

TEST_CASE("sweep: a kept row counted with the compact manifest's first form keeps its bytes") {
  TempDir dir("sweep_compact1");
  lfm::SweepOptions o = cube_options(2);
  o.compressions = {"none", "vq4x16"};
  const lfm::SweepResult r = lfm::run_sweep(kCube, o, dir.path);
  REQUIRE(r.rows.size() == 2);
  std::vector<lfm::SweepRow> old = r.rows;
  old[1].manifest_form = "compact";
  old[1].manifest_bytes += 1000;  // the first form's count, as a sweep.csv holds it
  old[1].bundle_bytes += 1000;
  spit(dir.path / "sweep.csv", lfm::sweep_csv(old));
  const lfm::SweepResult again = lfm::run_sweep(kCube, o, dir.path);
  CHECK(again.computed == 0);
  REQUIRE(again.rows.size() == 2);
  CHECK(again.rows[1].manifest_form == "compact");
  CHECK(again.rows[1].manifest_bytes == r.rows[1].manifest_bytes + 1000);
}

TEST_CASE("sweep.csv written before the compression columns reads as uncompressed rows") {
  lfm::SweepRow a;
  a.setting.method = "svd";
  a.setting.rank = 2;
  a.setting.view_resolution = 16;
  a.setting.sizes = {8, 16};
  a.bundle_bytes = 1234;
  const std::string csv = lfm::sweep_csv({a});
  // Drop the compression columns (the last ones, from "compression" on).
  const std::vector<std::string> cols = lfm::sweep_columns();
  const std::size_t first = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "compression") - cols.begin());
  REQUIRE(first < cols.size());
  std::istringstream in(csv);
  std::string old;
  for (std::string line; std::getline(in, line);) {
    std::size_t at = 0;
    for (std::size_t k = 0; k < first; ++k) at = line.find(',', at) + 1;
    old += line.substr(0, at - 1) + "\n";
  }
  TempDir dir("sweep_compress_csv");
  spit(dir.path / "sweep.csv", old);
  const std::vector<lfm::SweepRow> back = lfm::read_sweep_csv(dir.path / "sweep.csv");
  REQUIRE(back.size() == 1);
  CHECK(back[0].setting.compression == "none");
  CHECK(back[0].setting.key() == a.setting.key());
  CHECK(back[0].gpu_bytes == -1);
  CHECK(back[0].light_field_bytes == -1);
  CHECK(back[0].bundle_bytes == 1234);
  // Written again: the columns back, the unknown bytes empty.
  CHECK(lfm::sweep_csv(back) == csv);
  // No GPU bytes: not on the GPU-bytes front.
  CHECK(lfm::pareto_front(back, lfm::SweepCost::gpu_bytes).rows.empty());
  CHECK(lfm::pareto_front(back, lfm::SweepCost::bytes).rows.size() == 1);
}

TEST_CASE("sweep --compress values are checked, naming the option") {
  lfm::SweepOptions o = cube_options(1);
  o.compressions = {"vq3x256"};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--compress"));
  o.compressions = {"zip"};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--compress"));
  o.compressions = {};
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("--compress"));
  o.compressions = {"vq", "vq4x256"};  // one setting spelt twice
  CHECK_THROWS_WITH(lfm::check_sweep_options(o), doctest::Contains("twice"));
  o.compressions = {"bc1", "vq+bc1"};
  CHECK_NOTHROW(lfm::check_sweep_options(o));
}

TEST_CASE("compression settings: spellings and names") {
  CHECK(lfm::parse_compression_setting("none").none());
  CHECK(lfm::parse_compression_setting("vq").name() == "vq4x256");
  CHECK(lfm::parse_compression_setting("vq2x1024").name() == "vq2x1024");
  CHECK(lfm::parse_compression_setting("vq2x1024").vq_options.block == 2);
  CHECK(lfm::parse_compression_setting("vq+bc1").name() == "vq4x256+bc1");
  CHECK(lfm::parse_compression_setting("bc1").name() == "bc1");
  CHECK(lfm::parse_compression_setting("vq8x65536").vq_options.codebook_size == 65536);
  CHECK(lfm::parse_compression_setting("quant").name() == "quant1-16");
  CHECK(lfm::parse_compression_setting("quant1-8-16").quant_steps == std::vector<int>{1, 8, 16});
  CHECK(lfm::parse_compression_setting("quant2").name() == "quant2");
  CHECK_FALSE(lfm::parse_compression_setting("quant4").none());
  CHECK(lfm::parse_compression_setting("pack").name() == "pack1-16");
  CHECK(lfm::parse_compression_setting("pack2-16-32").name() == "pack2-16-32");
  CHECK(lfm::parse_compression_setting("pack2-16-32").pack);
  CHECK_FALSE(lfm::parse_compression_setting("quant2-16-32").pack);
  for (const char* bad : {"", "vq4", "vq4x", "vqx256", "vq4x0", "vq4x65537", "vq5x16", "bc1+vq", "vq4x256+", "VQ",
                          "vq-4x256", "vq4x256+bc2", "quant0", "quant1-", "quant-1", "quant1x2", "quant129",
                          "quant1--2", "quant+bc1", "pack0", "pack1-", "pack129", "pack+bc1", "packquant1"})
    CHECK_THROWS_WITH(lfm::parse_compression_setting(bad), doctest::Contains("compression"));
}

TEST_CASE("lfm chart draws the compression chart: file and GPU bytes, one front") {
  auto row = [](const std::string& comp, long long bytes, long long gpu, double psnr) {
    lfm::SweepRow r;
    r.setting.method = "svd";
    r.setting.rank = 3;
    r.setting.view_resolution = 16;
    r.setting.sizes = {8, 16};
    r.setting.compression = comp;
    r.bundle_bytes = r.surface_bytes = bytes;
    r.gpu_bytes = gpu;
    r.frame_ms = 1;
    r.psnr_interior = r.psnr_all = psnr;
    return r;
  };
  std::vector<lfm::SweepRow> rows = {row("none", 20000000, 60000000, 39), row("vq4x256", 900000, 60000000, 38.6),
                                     row("vq2x256", 2500000, 60000000, 38.8)};
  rows[1].setting.rank = rows[2].setting.rank = 3;
  TempDir dir("chart_compress");
  spit(dir.path / "sweep.csv", lfm::sweep_csv(rows));
  const lfm::ChartFiles f = lfm::write_sweep_charts(dir.path);
  const fs::path png = dir.path / "compression.png";
  REQUIRE(fs::exists(png));
  const lfm::Image img = lfm::read_image(png.string());
  CHECK(img.width == 1800);  // two panels of 900
  CHECK(img.height == 600);
  const std::string svg = slurp(dir.path / "compression.svg");
  for (const char* series : {"none", "vq4x256", "vq2x256", "Pareto front", "knee", "GPU texture bytes",
                             "svd K=3 N=16 S=8-16 vq4x256"})
    CHECK_MESSAGE(svg.find(series) != std::string::npos, "compression.svg lacks ", series);
  // Without a compressed row there is no compression chart.
  TempDir plain("chart_compress_plain");
  spit(plain.path / "sweep.csv", lfm::sweep_csv({rows[0]}));
  lfm::write_sweep_charts(plain.path);
  CHECK(!fs::exists(plain.path / "compression.png"));
}

TEST_CASE("a front point close to a labelled one is drawn unlabelled, far ones and the sizes in the label are kept") {
  auto row = [](int rank, long long bytes, double psnr) {
    lfm::SweepRow r;
    r.setting.method = "svd";
    r.setting.rank = rank;
    r.setting.view_resolution = 16;
    r.setting.sizes = {4, 8};
    r.setting.compression = "quant1-16";
    r.bundle_bytes = r.surface_bytes = bytes;
    r.gpu_bytes = 4 * bytes;
    r.frame_ms = 1;
    r.psnr_interior = r.psnr_all = psnr;
    return r;
  };
  // K=1 and K=2: 0.08 decades and 0.2 dB apart (one label); K=3 3.8 dB above; K=4 a decade right.
  const std::vector<lfm::SweepRow> rows = {row(1, 1000000, 30.0), row(2, 1200000, 30.2), row(3, 5000000, 34.0),
                                           row(4, 50000000, 36.0)};
  TempDir dir("chart_labels");
  spit(dir.path / "sweep.csv", lfm::sweep_csv(rows));
  lfm::write_sweep_charts(dir.path);
  const std::string svg = slurp(dir.path / "compression.svg");
  auto has = [&](int k) { return svg.find("svd K=" + std::to_string(k) + " N=16 S=4-8 quant1-16") != std::string::npos; };
  CHECK(has(1) != has(2));
  CHECK(has(3));
  CHECK(has(4));
}

TEST_CASE("the eval budget's compression rows cost the drop from the rasterization row") {
  std::vector<lfm::BudgetRow> rows(2);
  rows[0].stage = "8-bit atlases";
  rows[1].stage = "rasterization";
  rows[1].psnr.db = {38.0, 39.0, 32.0, 31.0};
  std::vector<lfm::CompressionRow> c(2);
  c[0].stage = "vq4x256";
  c[0].psnr.db = {37.0, 38.5, 31.0, 30.0};
  c[1].stage = "bc1";
  c[1].psnr.db = {37.5, 38.0, 31.5, 29.0};
  lfm::append_compression_rows(rows, c);
  REQUIRE(rows.size() == 4);
  CHECK(rows[2].stage == "vq4x256");
  // Each against the rasterization row, not the row before: alternatives, not stages.
  CHECK(rows[2].cost_db[1] == doctest::Approx(0.5));
  CHECK(rows[3].cost_db[1] == doctest::Approx(1.0));
  CHECK(rows[3].cost_db[3] == doctest::Approx(2.0));
  std::vector<lfm::BudgetRow> empty;
  CHECK_THROWS(lfm::append_compression_rows(empty, c));
}
