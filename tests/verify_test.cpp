// lfm verify: the image comparator (ref/compare/verify.h) and its command (ref/cli/verify.cpp).
#include "ref/base/exit_status.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/compare/verify.h"

#include <OpenImageIO/imageio.h>
#include <doctest/doctest.h>

#include "temp_dir.h"
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

namespace fs = std::filesystem;
using Rgb = std::array<std::uint8_t, 3>;

namespace {

lfm::ImageU8 solid(int w, int h, Rgb c) {
  lfm::ImageU8 im{w, h, 3, {}};
  for (int i = 0; i < w * h; ++i) im.pixels.insert(im.pixels.end(), c.begin(), c.end());
  return im;
}

void set(lfm::ImageU8& im, int x, int y, Rgb c) {
  std::copy(c.begin(), c.end(), im.pixels.begin() + 3 * (std::size_t(y) * im.width + x));
}

Rgb get(const lfm::ImageU8& im, int x, int y) {
  const std::size_t i = 3 * (std::size_t(y) * im.width + x);
  return {im.pixels[i], im.pixels[i + 1], im.pixels[i + 2]};
}

// A textured object (no background-coloured pixel) filling [x0, x0+w) x [y0, y0+h).
void paint_object(lfm::ImageU8& im, int x0, int y0, int w, int h) {
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      set(im, x0 + x, y0 + y,
          {std::uint8_t(40 + 7 * x), std::uint8_t(60 + 5 * y), std::uint8_t(100 + x + y)});
}

lfm::ToleranceMap map_covering(int w, int h, int x0, int y0, int cw, int ch) {
  lfm::ToleranceMap m;
  m.width = w;
  m.height = h;
  m.covered.assign(std::size_t(w) * h, 0);
  m.passes.assign(std::size_t(w) * h, 0);
  m.ambiguous.assign(std::size_t(w) * h, 0);
  for (int y = y0; y < y0 + ch; ++y)
    for (int x = x0; x < x0 + cw; ++x) m.covered[std::size_t(y) * w + x] = 1;
  return m;
}

lfm::VerifyOptions fixed(int threshold, int deviation = 0) {
  lfm::VerifyOptions o;
  o.threshold = threshold;
  o.position_deviation = deviation;
  return o;
}

int exit_status(const std::string& command) {
  const int rc = std::system(command.c_str());
  REQUIRE(WIFEXITED(rc));
  return WEXITSTATUS(rc);
}

bool contains(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

}  // namespace

TEST_CASE("identical images pass in every mode, with statistics over the object only") {
  lfm::ImageU8 e = solid(16, 16, {0, 0, 0});
  paint_object(e, 3, 4, 6, 5);
  const lfm::ToleranceMap m = map_covering(16, 16, 3, 4, 6, 5);
  lfm::VerifyOptions exact;
  exact.exact = true;
  lfm::VerifyOptions autot;
  autot.auto_tolerance = true;
  for (const auto& [opt, map] : {std::pair{exact, (const lfm::ToleranceMap*)nullptr},
                                 std::pair{fixed(3), (const lfm::ToleranceMap*)nullptr},
                                 std::pair{autot, &m}, std::pair{exact, &m}}) {
    const lfm::VerifyResult r = lfm::verify_images(e, e, opt, map);
    CHECK(r.status == lfm::VerifyStatus::pass);
    CHECK(lfm::verify_exit_code(r.status) == lfm::kExitOk);
    CHECK(r.counted_pixels == 30);
    CHECK(r.identical_pixels == 30);
    CHECK(r.identical_fraction == 1.0);
    CHECK(r.max_diff == 0);
    CHECK(r.max_diff_at.x == -1);
    CHECK(r.over_threshold == 0);
    CHECK(r.rmse == 0);
    CHECK(!r.psnr_db);
    CHECK(r.histogram[0] == 30);
  }
}

TEST_CASE("one pixel off by threshold + 1 fails and is located exactly, threshold itself passes") {
  lfm::ImageU8 e = solid(20, 12, {0, 0, 0});
  paint_object(e, 0, 0, 20, 12);
  for (int threshold : {0, 2, 7}) {
    lfm::ImageU8 a = e;
    Rgb c = get(e, 13, 7);
    c[1] = std::uint8_t(c[1] + threshold);
    set(a, 13, 7, c);
    lfm::VerifyResult r = lfm::verify_images(e, a, fixed(threshold), nullptr);
    CHECK(r.status == lfm::VerifyStatus::pass);  // difference == threshold passes
    CHECK(r.max_diff == threshold);
    c[1] = std::uint8_t(c[1] + 1);
    set(a, 13, 7, c);
    r = lfm::verify_images(e, a, fixed(threshold), nullptr);
    CHECK(r.status == lfm::VerifyStatus::fail);
    CHECK(r.over_threshold == 1);
    CHECK(r.max_diff == threshold + 1);
    CHECK(r.max_diff_at.x == 13);
    CHECK(r.max_diff_at.y == 7);
    CHECK(r.max_diff_at.channel == 1);
    REQUIRE(r.first_failure);
    CHECK(r.first_failure->x == 13);
    CHECK(r.first_failure->y == 7);
    CHECK(r.first_failure->expected == get(e, 13, 7));
    CHECK(r.first_failure->actual == c);
    CHECK(r.first_failure->threshold == threshold);
    CHECK(r.identical_pixels == 20 * 12 - 1);
  }
  // --exact fails on any difference, as the threshold 0 does.
  lfm::ImageU8 a = e;
  set(a, 0, 0, {0, 0, 1});
  lfm::VerifyOptions exact;
  exact.exact = true;
  CHECK(lfm::verify_images(e, a, exact, nullptr).status == lfm::VerifyStatus::fail);
}

TEST_CASE("the auto threshold follows the map's pass count per pixel") {
  const int w = 8, h = 4;
  lfm::ImageU8 e = solid(w, h, {0, 0, 0});
  paint_object(e, 0, 0, w, h);
  lfm::ToleranceMap m = map_covering(w, h, 0, 0, w, h);
  for (int x = 0; x < w; ++x) m.passes[std::size_t(2) * w + x] = std::uint16_t(x);  // row 2
  lfm::VerifyOptions o;
  o.auto_tolerance = true;
  // Hand-computed 1 + ceil(2 sqrt(passes)) for passes 0..7.
  const int hand[w] = {1, 3, 4, 5, 5, 6, 6, 7};
  for (int x = 0; x < w; ++x) {
    const int expected_threshold = hand[x];
    CHECK(lfm::pixel_threshold(o, &m, std::size_t(2) * w + x) == expected_threshold);
    lfm::ImageU8 a = e;
    Rgb c = get(e, x, 2);
    c[2] = std::uint8_t(c[2] - expected_threshold);
    set(a, x, 2, c);
    CHECK(lfm::verify_images(e, a, o, &m).status == lfm::VerifyStatus::pass);
    c[2] = std::uint8_t(c[2] - 1);
    set(a, x, 2, c);
    const lfm::VerifyResult r = lfm::verify_images(e, a, o, &m);
    CHECK(r.status == lfm::VerifyStatus::fail);
    CHECK(r.first_failure->threshold == expected_threshold);
    CHECK(r.threshold_min == lfm::kAutoBaseLsb);
    CHECK(r.threshold_max == hand[w - 1]);
  }
  // auto without a map is a usage error, not a silent fallback.
  CHECK_THROWS_AS(lfm::verify_images(e, e, o, nullptr), lfm::VerifyUsageError);
}

TEST_CASE("position deviation: an edge moved by one pixel passes only at ambiguous pixels") {
  const int w = 32, h = 24;
  const Rgb left{200, 60, 30}, right{20, 90, 180};
  // An edge inside the object (two triangles of different colours): column 16 changes side.
  lfm::ImageU8 e = solid(w, h, right), a = solid(w, h, right);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 17; ++x) {
      if (x < 16) set(e, x, y, left);
      set(a, x, y, left);
    }
  lfm::ToleranceMap m = map_covering(w, h, 0, 0, w, h);
  for (int y = 0; y < h; ++y)
    for (int x : {15, 16}) m.ambiguous[std::size_t(y) * w + x] = 1;
  lfm::VerifyResult r = lfm::verify_images(e, a, fixed(2, 1), &m);
  CHECK(r.status == lfm::VerifyStatus::pass);
  CHECK(r.deviation_passes == h);
  CHECK(r.over_threshold == 0);
  CHECK(r.max_diff == 200 - 20);  // statistics still see the difference (channel R)
  // The same shift where the map says the edge is unambiguous fails.
  std::fill(m.ambiguous.begin(), m.ambiguous.end(), 0);
  r = lfm::verify_images(e, a, fixed(2, 1), &m);
  CHECK(r.status == lfm::VerifyStatus::fail);
  CHECK(r.over_threshold == h);
  CHECK(r.deviation_passes == 0);
  // Without a map deviation applies everywhere when P > 0, and not at all with P = 0.
  CHECK(lfm::verify_images(e, a, fixed(2, 1), nullptr).status == lfm::VerifyStatus::pass);
  CHECK(lfm::verify_images(e, a, fixed(2, 0), nullptr).status == lfm::VerifyStatus::fail);

  // A silhouette edge: ACTUAL covers one more column than EXPECTED and the map.
  lfm::ImageU8 es = solid(w, h, {0, 0, 0}), as = solid(w, h, {0, 0, 0});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 17; ++x) {
      if (x < 16) set(es, x, y, left);
      set(as, x, y, left);
    }
  lfm::ToleranceMap ms = map_covering(w, h, 0, 0, 16, h);
  for (int y = 0; y < h; ++y)
    for (int x : {15, 16}) ms.ambiguous[std::size_t(y) * w + x] = 1;
  r = lfm::verify_images(es, as, fixed(2, 1), &ms);
  CHECK(r.status == lfm::VerifyStatus::pass);
  CHECK(r.deviation_passes == h);
  CHECK(r.outside_coverage == 0);
  CHECK(r.counted_pixels == 17 * h);
  std::fill(ms.ambiguous.begin(), ms.ambiguous.end(), 0);
  r = lfm::verify_images(es, as, fixed(2, 1), &ms);
  CHECK(r.status == lfm::VerifyStatus::fail);
  CHECK(r.outside_coverage == h);
  CHECK(r.over_threshold == h);
}

TEST_CASE("position deviation is bilateral: a missing detail fails although its neighbours match") {
  // EXPECTED has a bright dot that ACTUAL lacks. ACTUAL's pixel there finds its colour in
  // EXPECTED's neighbourhood, but EXPECTED's dot finds no match in ACTUAL's: fail.
  lfm::ImageU8 e = solid(9, 9, {50, 50, 50});
  const lfm::ImageU8 a = e;
  set(e, 4, 4, {250, 250, 250});
  lfm::VerifyResult r = lfm::verify_images(e, a, fixed(2, 1), nullptr);
  CHECK(r.status == lfm::VerifyStatus::fail);
  CHECK(r.deviation_passes == 0);
  // The other way round (an extra dot in ACTUAL) fails too.
  r = lfm::verify_images(a, e, fixed(2, 1), nullptr);
  CHECK(r.status == lfm::VerifyStatus::fail);
}

TEST_CASE("a stray fragment outside the coverage is an error even within threshold") {
  const int w = 128, h = 128;  // 1 of 16384 pixels would be within the warn fraction
  lfm::ImageU8 e = solid(w, h, {0, 0, 0});
  paint_object(e, 0, 0, w, 100);
  lfm::ImageU8 a = e;
  set(a, 60, 120, {1, 0, 0});
  const lfm::ToleranceMap m = map_covering(w, h, 0, 0, w, 100);
  const lfm::VerifyResult r = lfm::verify_images(e, a, fixed(3), &m);
  CHECK(r.status == lfm::VerifyStatus::fail);
  CHECK(r.outside_coverage == 1);
  CHECK(r.over_threshold == 1);
  REQUIRE(r.first_failure);
  CHECK(r.first_failure->outside_coverage);
  CHECK(r.first_failure->x == 60);
  CHECK(r.first_failure->y == 120);
  // Without a map the same pixel is just a difference of 1 on a non-background pixel.
  CHECK(lfm::verify_images(e, a, fixed(3), nullptr).status == lfm::VerifyStatus::pass);
}

TEST_CASE("the empty background does not change the statistics") {
  const int ow = 8, oh = 8;
  lfm::ImageU8 crop_e = solid(ow, oh, {0, 0, 0});
  paint_object(crop_e, 0, 0, ow, oh);
  lfm::ImageU8 crop_a = crop_e;
  for (int k = 0; k < 10; ++k) {  // ten pixels with R off by 2
    Rgb c = get(crop_e, k % ow, k / ow);
    c[0] = std::uint8_t(c[0] + 2);
    set(crop_a, k % ow, k / ow, c);
  }
  lfm::ImageU8 big_e = solid(200, 200, {0, 0, 0}), big_a = big_e;
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x) {
      set(big_e, 50 + x, 60 + y, get(crop_e, x, y));
      set(big_a, 50 + x, 60 + y, get(crop_a, x, y));
    }
  const lfm::VerifyResult small = lfm::verify_images(crop_e, crop_a, fixed(1), nullptr);
  const lfm::VerifyResult big = lfm::verify_images(big_e, big_a, fixed(1), nullptr);
  const lfm::ToleranceMap m = map_covering(200, 200, 50, 60, ow, oh);
  const lfm::VerifyResult mapped = lfm::verify_images(big_e, big_a, fixed(1), &m);
  // RMSE over 64 pixels x 3 channels with ten differences of 2.
  const double rmse = std::sqrt(10 * 4 / (64.0 * 3));
  for (const lfm::VerifyResult* r : {&small, &big, &mapped}) {
    CHECK(r->counted_pixels == 64);
    CHECK(r->identical_pixels == 54);
    CHECK(r->over_threshold == 10);
    CHECK(r->rmse == doctest::Approx(rmse).epsilon(1e-12));
    REQUIRE(r->psnr_db);
    CHECK(*r->psnr_db == doctest::Approx(20 * std::log10(255 / rmse)).epsilon(1e-12));
    CHECK(r->mean_abs_diff == doctest::Approx(20 / 192.0).epsilon(1e-12));
    CHECK(r->histogram == small.histogram);
  }
  CHECK(small.histogram[2] == 10);
  // A non-black background is excluded the same way when named.
  lfm::ImageU8 grey_e = solid(200, 200, {30, 30, 30}), grey_a = grey_e;
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x) {
      set(grey_e, 9 + x, 9 + y, get(crop_e, x, y));
      set(grey_a, 9 + x, 9 + y, get(crop_a, x, y));
    }
  lfm::VerifyOptions o = fixed(1);
  o.background = {30, 30, 30};
  const lfm::VerifyResult grey = lfm::verify_images(grey_e, grey_a, o, nullptr);
  CHECK(grey.counted_pixels == 64);
  CHECK(*grey.psnr_db == doctest::Approx(*small.psnr_db).epsilon(1e-12));
}

TEST_CASE("warn: few pixels over threshold, each within twice it") {
  const int w = 100, h = 100;  // 10000 counted pixels: kWarnFraction allows one
  REQUIRE(lfm::kWarnFraction * w * h >= 1.0);
  REQUIRE(lfm::kWarnFraction * w * h < 2.0);
  lfm::ImageU8 e = solid(w, h, {0, 0, 0});
  paint_object(e, 0, 0, w, h);
  const int thr = 4;
  auto with_diffs = [&](std::initializer_list<std::pair<int, int>> pixel_diff) {
    lfm::ImageU8 a = e;
    for (auto [x, d] : pixel_diff) {
      Rgb c = get(e, x, 50);
      c[0] = std::uint8_t(c[0] + d);
      set(a, x, 50, c);
    }
    return lfm::verify_images(e, a, fixed(thr), nullptr);
  };
  const int twice = lfm::kWarnThresholdFactor * thr;
  lfm::VerifyResult r = with_diffs({{10, twice}});
  CHECK(r.status == lfm::VerifyStatus::warn);
  CHECK(lfm::verify_exit_code(r.status) == lfm::kExitOk);  // a warning is printed, not failed on
  CHECK(with_diffs({{10, twice + 1}}).status == lfm::VerifyStatus::fail);
  CHECK(with_diffs({{10, thr + 1}, {20, thr + 1}}).status == lfm::VerifyStatus::fail);
  CHECK(with_diffs({{10, thr}, {20, thr}}).status == lfm::VerifyStatus::pass);
}

TEST_CASE("contradictory or out-of-range options are usage errors") {
  const lfm::ToleranceMap m = map_covering(2, 2, 0, 0, 2, 2);
  lfm::VerifyOptions o;
  o.auto_tolerance = true;
  CHECK_THROWS_AS(lfm::validate_verify_options(o, false), lfm::VerifyUsageError);
  CHECK_NOTHROW(lfm::validate_verify_options(o, true));
  o.exact = true;
  CHECK_THROWS_AS(lfm::validate_verify_options(o, true), lfm::VerifyUsageError);
  CHECK_THROWS_AS(lfm::validate_verify_options(fixed(256), false), lfm::VerifyUsageError);
  CHECK_THROWS_AS(lfm::validate_verify_options(fixed(-1), false), lfm::VerifyUsageError);
  CHECK_THROWS_AS(lfm::validate_verify_options(fixed(1, lfm::kMaxPositionDeviation + 1), false),
                  lfm::VerifyUsageError);
  lfm::VerifyOptions exact_dev;
  exact_dev.exact = true;
  exact_dev.position_deviation = 1;
  CHECK_THROWS_AS(lfm::validate_verify_options(exact_dev, false), lfm::VerifyUsageError);
  // A map of the wrong size is refused, not read out of bounds.
  const lfm::ImageU8 e = solid(3, 3, {1, 2, 3});
  CHECK_THROWS_AS(lfm::verify_images(e, e, fixed(0), &m), std::invalid_argument);
}

TEST_CASE("size mismatch is a failure (exit 1) and leaves no diff image") {
  const lfm::ImageU8 e = solid(10, 10, {5, 5, 5}), a = solid(10, 11, {5, 5, 5});
  lfm::ImageU8 diff = solid(1, 1, {1, 1, 1});
  const lfm::VerifyResult r = lfm::verify_images(e, a, fixed(0), nullptr, &diff);
  CHECK(r.status == lfm::VerifyStatus::size_mismatch);
  CHECK(lfm::verify_exit_code(r.status) == lfm::kExitFailure);
  CHECK(r.actual_height == 11);
  CHECK(diff.pixels.empty());
  const nlohmann::json j = lfm::verify_result_json(r);
  CHECK(j["status"] == "size_mismatch");
  CHECK(j["exit_code"] == lfm::kExitFailure);
}

TEST_CASE("diff image colours follow the documented key") {
  const int w = 8, h = 2;
  lfm::ImageU8 e = solid(w, h, {0, 0, 0});
  paint_object(e, 0, 0, 6, 2);
  lfm::ImageU8 a = e;
  auto bump = [&](int x, int y, int d) {
    Rgb c = get(e, x, y);
    c[1] = std::uint8_t(c[1] + d);
    set(a, x, y, c);
  };
  const int thr = 4;
  bump(1, 0, 1);                // within threshold
  bump(2, 0, thr);              // within threshold, at it
  bump(3, 0, thr + 1);          // just over
  bump(4, 0, thr + 32);         // far over
  set(a, 7, 1, {9, 9, 9});      // stray, outside coverage
  lfm::ToleranceMap m = map_covering(w, h, 0, 0, 6, 2);
  // Two ambiguous pixels swapped (a colour step decided the other way): each is explained by
  // its neighbour in the other image.
  set(a, 5, 1, get(e, 4, 1));
  set(a, 4, 1, get(e, 5, 1));
  m.ambiguous[std::size_t(1) * w + 5] = 1;
  m.ambiguous[std::size_t(1) * w + 4] = 1;
  lfm::ImageU8 diff;
  const lfm::VerifyResult r = lfm::verify_images(e, a, fixed(thr, 1), &m, &diff);
  REQUIRE(diff.width == w);
  REQUIRE(diff.height == h);
  REQUIRE(diff.channels == 3);
  CHECK(get(diff, 0, 0) == Rgb{0, 0, 0});                       // identical
  CHECK(get(diff, 6, 0) == Rgb{32, 32, 32});                    // not counted
  CHECK(get(diff, 1, 0) == Rgb{0, 0, std::uint8_t(96 + 159 * 1 / thr)});
  CHECK(get(diff, 2, 0) == Rgb{0, 0, 255});
  CHECK(get(diff, 3, 0) == Rgb{std::uint8_t(128 + 127 * 1 / 32), 0, 0});
  CHECK(get(diff, 4, 0) == Rgb{255, 0, 0});
  CHECK(get(diff, 4, 1) == Rgb{255, 255, 0});                   // passed by deviation
  CHECK(get(diff, 5, 1) == Rgb{255, 255, 0});
  CHECK(get(diff, 7, 1) == Rgb{255, 0, 255});                   // outside coverage
  CHECK(r.deviation_passes == 2);
  CHECK(r.outside_coverage == 1);
  CHECK(r.over_threshold == 3);
}

TEST_CASE("JSON: one object, every field finite or null") {
  lfm::ImageU8 e = solid(6, 6, {0, 0, 0});
  paint_object(e, 1, 1, 3, 3);
  lfm::ImageU8 a = e;
  set(a, 2, 2, {255, 255, 255});
  const lfm::ImageU8 empty = solid(6, 6, {0, 0, 0});
  lfm::VerifyOptions autot;
  autot.auto_tolerance = true;
  const lfm::ToleranceMap m = map_covering(6, 6, 1, 1, 3, 3);
  for (const lfm::VerifyResult& r :
       {lfm::verify_images(e, e, fixed(0), nullptr), lfm::verify_images(e, a, fixed(0), nullptr),
        lfm::verify_images(empty, empty, fixed(0), nullptr),
        lfm::verify_images(e, a, autot, &m)}) {
    const std::string text = lfm::verify_result_json(r).dump();
    for (const char* bad : {"inf", "nan", "Infinity", "NaN"}) CHECK(!contains(text, bad));
    const nlohmann::json j = nlohmann::json::parse(text);
    for (const char* key :
         {"status", "exit_code", "width", "height", "counted_pixels", "identical_fraction",
          "max_diff", "max_diff_at", "over_threshold", "deviation_passes", "outside_coverage",
          "mean_abs_diff", "rmse", "psnr_db", "histogram", "threshold", "position_deviation"})
      CHECK_MESSAGE(j.contains(key), key);
    CHECK(j["histogram"].size() == 8);
    CHECK((j["psnr_db"].is_null() == (r.rmse == 0)));
    CHECK(std::isfinite(j["identical_fraction"].get<double>()));
  }
  const nlohmann::json j = lfm::verify_result_json(lfm::verify_images(e, a, autot, &m));
  CHECK(j["threshold"]["mode"] == "auto");
  CHECK(j["position_deviation"]["where"] == "off");
  CHECK(j["max_diff_at"]["x"] == 2);
  CHECK(j["status"] == "fail");
  CHECK(j["exit_code"] == lfm::kExitFailure);
}

TEST_CASE("load_image8: formats, grey, alpha ignored, unreadable files named") {
  TempDir d("load");
  // 1-channel PNG -> grey in all three channels.
  lfm::ImageU8 grey{3, 2, 1, {0, 17, 34, 100, 200, 255}};
  lfm::write_image(d.file("grey.png"), grey);
  lfm::ImageU8 g = lfm::load_image8(d.file("grey.png"));
  REQUIRE(g.channels == 3);
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) CHECK(g.pixels[3 * i + c] == grey.pixels[i]);
  // RGBA: alpha ignored, the stored RGB bytes come back (not premultiplied by alpha), as a
  // renderer that saves its readback with libpng stores them.
  const std::vector<std::uint8_t> rgba{10, 20, 30, 0, 40, 50, 60, 128};
  {
    OIIO::ImageSpec spec(2, 1, 4, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    auto out = OIIO::ImageOutput::create(d.file("rgba.png"));
    REQUIRE(out);
    REQUIRE(out->open(d.file("rgba.png"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, rgba.data()));
    REQUIRE(out->close());
  }
  CHECK(lfm::load_image8(d.file("rgba.png")).pixels ==
        std::vector<std::uint8_t>{10, 20, 30, 40, 50, 60});
  // Float TIFF and EXR holding k/255 give k back.
  lfm::Image f{4, 1, 3, {}};
  for (int i = 0; i < 12; ++i) f.pixels.push_back(float(i * 21) / 255.0f);
  for (const char* name : {"f.tif", "f.exr"}) {
    lfm::write_image(d.file(name), f);
    const lfm::ImageU8 q = lfm::load_image8(d.file(name));
    for (int i = 0; i < 12; ++i) CHECK(int(q.pixels[i]) == i * 21);
  }
  // An EXR whose data window is smaller than its display window: the frame is the display
  // window, 0 outside the data window.
  {
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::FLOAT);
    spec.x = 1;
    spec.y = 2;
    spec.full_width = 4;
    spec.full_height = 3;
    const std::vector<float> px{1, 0.5f, 0, 0, 0.5f, 1};
    auto out = OIIO::ImageOutput::create(d.file("window.exr"));
    REQUIRE(out);
    REQUIRE(out->open(d.file("window.exr"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
    const lfm::ImageU8 q = lfm::load_image8(d.file("window.exr"));
    REQUIRE(q.width == 4);
    REQUIRE(q.height == 3);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) {
        const Rgb want = y == 2 && x == 1   ? Rgb{255, 128, 0}
                         : y == 2 && x == 2 ? Rgb{0, 128, 255}
                                            : Rgb{0, 0, 0};
        CHECK(get(q, x, y) == want);
      }
  }
  // A PNG data origin (oFFs) places the pixels in the frame, as idiff compares them.
  {
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::UINT8);
    spec.x = 1;
    const std::vector<std::uint8_t> px(6, 9);
    auto out = OIIO::ImageOutput::create(d.file("offset.png"));
    REQUIRE(out);
    REQUIRE(out->open(d.file("offset.png"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    REQUIRE(out->close());
    const lfm::ImageU8 q = lfm::load_image8(d.file("offset.png"));
    REQUIRE(q.width == 2);
    CHECK(get(q, 0, 0) == Rgb{0, 0, 0});
    CHECK(get(q, 1, 0) == Rgb{9, 9, 9});
  }
  // A display window that does not start at (0, 0) is refused.
  {
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::FLOAT);
    spec.x = spec.full_x = 1;
    const std::vector<float> px(6, 0.5f);
    auto out = OIIO::ImageOutput::create(d.file("display.exr"));
    REQUIRE(out);
    REQUIRE(out->open(d.file("display.exr"), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
  }
  // Unreadable: missing, a directory, not an image, a truncated PNG, NaN in a float image.
  lfm::write_file_atomic(d.path / "junk.png", "this is not a PNG file");
  const std::string png = lfm::read_file(d.file("rgba.png"));
  lfm::write_file_atomic(d.path / "cut.png", png.substr(0, png.size() / 2));
  // write_image refuses NaN, so this EXR is written through OpenImageIO directly.
  std::vector<float> nan_pixels = f.pixels;
  nan_pixels[4] = std::numeric_limits<float>::quiet_NaN();
  {
    auto out = OIIO::ImageOutput::create(d.file("nan.exr"));
    REQUIRE(out);
    REQUIRE(out->open(d.file("nan.exr"), OIIO::ImageSpec(4, 1, 3, OIIO::TypeDesc::FLOAT)));
    REQUIRE(out->write_image(OIIO::TypeDesc::FLOAT, nan_pixels.data()));
    REQUIRE(out->close());
  }
  for (const std::string& bad : {d.file("missing.png"), d.path.string(), d.file("junk.png"),
                                 d.file("cut.png"), d.file("nan.exr"), d.file("display.exr")}) {
    bool thrown = false;
    try {
      lfm::load_image8(bad);
    } catch (const lfm::UnreadableImageError& e) {
      thrown = true;
      CHECK(e.path() == bad);
      CHECK(contains(e.what(), bad));
    }
    CHECK_MESSAGE(thrown, bad);
  }
}

TEST_CASE("the lfm verify command end to end: exit statuses, JSON, diff file") {
  TempDir d("cli");
  const std::string exe = LFM_EXE;
  lfm::ImageU8 e = solid(24, 16, {0, 0, 0});
  paint_object(e, 4, 4, 12, 8);
  lfm::ImageU8 a = e;
  Rgb c = get(e, 9, 6);
  c[2] = std::uint8_t(c[2] + 3);
  set(a, 9, 6, c);
  lfm::write_image(d.file("e.png"), e);
  lfm::write_image(d.file("a.png"), a);
  lfm::write_image(d.file("tall.png"), solid(24, 17, {0, 0, 0}));
  lfm::write_file_atomic(d.path / "junk.png", "not an image");
  const std::string ea = std::string(" ").append(d.file("e.png")).append(" ").append(d.file("a.png"));
  const std::string out =
      std::string(" > ").append(d.file("out.txt")).append(" 2> ").append(d.file("err.txt"));

  CHECK(exit_status(exe + " verify" + ea + " --tolerance 2 --json --diff " + d.file("diff.png") +
                    out) == lfm::kExitFailure);
  const nlohmann::json j = nlohmann::json::parse(lfm::read_file(d.path / "out.txt"));
  CHECK(j["status"] == "fail");
  CHECK(j["exit_code"] == lfm::kExitFailure);
  CHECK(j["counted_pixels"] == 12 * 8);
  CHECK(j["over_threshold"] == 1);
  CHECK(j["max_diff"] == 3);
  CHECK(j["max_diff_at"] == nlohmann::json{{"x", 9}, {"y", 6}, {"channel", 2}});
  const lfm::ImageU8 diff = lfm::load_image8(d.file("diff.png"));
  CHECK(get(diff, 9, 6)[0] > 0);
  CHECK(get(diff, 9, 6)[1] == 0);
  CHECK(get(diff, 0, 0) == Rgb{32, 32, 32});
  for (const auto& entry : fs::directory_iterator(d.path))  // no temporary left behind
    CHECK(!contains(entry.path().filename().string(), ".tmp"));

  CHECK(exit_status(exe + " verify" + ea + " --tolerance 3" + out) == lfm::kExitOk);
  CHECK(contains(lfm::read_file(d.path / "out.txt"), "PASS"));
  // A warning (one pixel of 16,384 within twice the threshold) passes, and says so on stderr.
  lfm::ImageU8 big = solid(128, 128, {0, 0, 0});
  paint_object(big, 0, 0, 128, 128);
  lfm::ImageU8 near = big;
  Rgb p = get(big, 64, 64);
  p[1] = std::uint8_t(p[1] >= 3 ? p[1] - 3 : p[1] + 3);
  set(near, 64, 64, p);
  lfm::write_image(d.file("big.png"), big);
  lfm::write_image(d.file("near.png"), near);
  CHECK(exit_status(exe + " verify " + d.file("big.png") + " " + d.file("near.png") + " --tolerance 2" + out) ==
        lfm::kExitOk);
  CHECK(contains(lfm::read_file(d.path / "out.txt"), "WARN"));
  CHECK(contains(lfm::read_file(d.path / "err.txt"), "warning: 1 pixels over their threshold"));
  CHECK(exit_status(exe + " verify" + ea + out) == lfm::kExitFailure);  // default: exact
  CHECK(exit_status(exe + " verify " + d.file("e.png") + " " + d.file("tall.png") + out) ==
        lfm::kExitFailure);  // a size mismatch fails
  CHECK(exit_status(exe + " verify " + d.file("e.png") + " " + d.file("junk.png") + out) ==
        lfm::kExitError);
  CHECK(contains(lfm::read_file(d.path / "err.txt"), d.file("junk.png")));
  CHECK(exit_status(exe + " verify " + d.file("nope.png") + " " + d.file("a.png") + " --json" +
                    out) == lfm::kExitError);
  const nlohmann::json unreadable = nlohmann::json::parse(lfm::read_file(d.path / "out.txt"));
  CHECK(unreadable["status"] == "unreadable");
  CHECK(unreadable["exit_code"] == lfm::kExitError);
  // Usage errors exit 2 with a message, whether CLI11 or the comparator finds them.
  for (const std::string& bad : {std::string(" --tolerance auto"), std::string(" --frob"),
                                 std::string(" --background 1,2"),
                                 std::string(" --position-deviation x")}) {
    CHECK_MESSAGE(exit_status(exe + " verify" + ea + bad + out) == lfm::kExitUsage, bad);
    CHECK(!lfm::read_file(d.path / "err.txt").empty());
  }
  CHECK(exit_status(exe + " verify " + d.file("e.png") + out) == lfm::kExitUsage);
  CHECK(exit_status(exe + " verify --help" + out) == 0);
  CHECK(contains(lfm::read_file(d.path / "out.txt"), "--position-deviation"));
}

TEST_CASE("auto: an error under every pixel's threshold but over the mean bound fails") {
  const int w = 20, h = 10;
  lfm::ImageU8 e = solid(w, h, {0, 0, 0});
  paint_object(e, 0, 0, w, h);
  lfm::ToleranceMap m = map_covering(w, h, 0, 0, w, h);
  std::fill(m.passes.begin(), m.passes.end(), std::uint16_t(30));  // threshold 12 everywhere
  lfm::VerifyOptions o;
  o.auto_tolerance = true;
  // Every channel of every pixel off by d: the mean is d, the largest difference d < 12.
  auto shifted = [&](int d, int every) {
    lfm::ImageU8 a = e;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
      if (static_cast<int>(i / 3) % every == 0) a.pixels[i] = std::uint8_t(a.pixels[i] + d);
    return a;
  };
  const lfm::VerifyResult one = lfm::verify_images(e, shifted(1, 1), o, &m);
  CHECK(one.mean_abs_diff == doctest::Approx(1.0));
  CHECK(one.status == lfm::VerifyStatus::pass);  // exactly at the bound passes
  CHECK_FALSE(one.mean_over_limit);
  const lfm::VerifyResult two = lfm::verify_images(e, shifted(2, 1), o, &m);
  CHECK(two.over_threshold == 0);
  CHECK(two.mean_over_limit);
  CHECK(two.status == lfm::VerifyStatus::fail);
  CHECK(contains(lfm::verify_summary(two), "over the auto limit"));
  // The same error on a quarter of the pixels has mean 0.5: a local deviation, not a bias.
  CHECK(lfm::verify_images(e, shifted(2, 4), o, &m).status == lfm::VerifyStatus::pass);
  // A fixed threshold has no mean bound (the user chose the rule).
  CHECK(lfm::verify_images(e, shifted(2, 1), fixed(3), nullptr).status == lfm::VerifyStatus::pass);
}
