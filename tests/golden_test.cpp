// Golden images (ref/golden/golden.h): SHA-256, the golden-folder comparison, the cameras of a case,
// and generation of the small cases independent of thread count and run order. The real
// `lfm golden --check` of the committed golden/ (bunny included) is a separate ctest test.
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/scanner/capture.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/mesh.h"
#include "ref/golden/golden.h"

#include <doctest/doctest.h>

#include "temp_dir.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using lfm::GoldenDifference;
using K = lfm::GoldenDifferenceKind;

namespace {

const fs::path kCases = fs::path(LFM_SOURCE_DIR) / "cases";

// A small image whose pixels depend on (x, y) and `seed`.
lfm::ImageU8 pattern_image(int w, int h, int seed) {
  lfm::ImageU8 im{w, h, 3, {}};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) im.pixels.push_back(static_cast<std::uint8_t>(seed * 37 + x * 11 + y * 5 + c * 70));
  return im;
}

// A golden folder made by hand: caseA/{x,y}.png, caseB/z.png, SHA256SUMS, README.md.
void make_folder(const fs::path& dir) {
  fs::create_directories(dir / "caseA");
  fs::create_directories(dir / "caseB");
  lfm::write_image((dir / "caseA/x.png").string(), pattern_image(16, 8, 1));
  lfm::write_image((dir / "caseA/y.png").string(), pattern_image(16, 8, 2));
  lfm::write_image((dir / "caseB/z.png").string(), pattern_image(8, 8, 3));
  lfm::write_file_atomic(dir / lfm::kGoldenChecksumFile, lfm::golden_checksums(dir));
  lfm::write_file_atomic(dir / lfm::kGoldenReadmeFile, lfm::kGoldenReadme);
}

bool has(const std::vector<GoldenDifference>& d, const std::string& path, K kind) {
  return std::any_of(d.begin(), d.end(), [&](const GoldenDifference& x) { return x.path == path && x.kind == kind; });
}

std::string describe(const std::vector<GoldenDifference>& d) {
  std::string s;
  for (const auto& x : d) s += std::string(lfm::to_string(x.kind)) + " " + x.path + ": " + x.detail + "\n";
  return s;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / 3.14159265358979323846;
}

}  // namespace

TEST_CASE("sha256 of known vectors") {
  // FIPS 180-2 appendix B.1 ("abc") and the empty message.
  CHECK(lfm::sha256_hex(std::string_view("abc")) ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(lfm::sha256_hex(std::string_view("")) ==
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  // 1 MiB, byte i = ((i^2 + 7i) >> 3) mod 256; the value is `sha256sum` of the same bytes
  // written by python3 -c "...bytes(((i*i + 7*i) >> 3) & 255 for i in range(1 << 20))".
  std::vector<std::uint8_t> mb(1 << 20);
  for (std::uint64_t i = 0; i < mb.size(); ++i) mb[i] = static_cast<std::uint8_t>(((i * i + 7 * i) >> 3) & 255);
  const std::string expected = "a4fff27d8b756da02041eaa2dcfe19a919cb9edb4058ac151e4b851bf86205c1";
  CHECK(lfm::sha256_hex(std::span<const std::uint8_t>(mb)) == expected);
  // The same bytes through a file.
  TempDir t("sha");
  lfm::write_file_atomic(t.path / "mb.bin",
                         std::string_view(reinterpret_cast<const char*>(mb.data()), mb.size()));
  CHECK(lfm::sha256_file(t.path / "mb.bin") == expected);
  CHECK_THROWS_WITH_AS(lfm::sha256_file(t.path / "absent.bin"), doctest::Contains("absent.bin"), std::runtime_error);
}

TEST_CASE("SHA256SUMS is sha256sum's format, sorted by path") {
  TempDir t("sums");
  make_folder(t.path);
  const std::string sums = lfm::read_file(t.path / lfm::kGoldenChecksumFile);
  CHECK(sums == lfm::sha256_file(t.path / "caseA/x.png") + "  caseA/x.png\n" +
                    lfm::sha256_file(t.path / "caseA/y.png") + "  caseA/y.png\n" +
                    lfm::sha256_file(t.path / "caseB/z.png") + "  caseB/z.png\n");
}

TEST_CASE("compare_golden reports every differing, missing and extra file") {
  TempDir t("compare");
  const fs::path exp = t.path / "expected", act = t.path / "actual";
  make_folder(exp);
  fs::copy(exp, act, fs::copy_options::recursive);
  CHECK(lfm::compare_golden(exp, act).empty());

  SUBCASE("a flipped byte") {
    std::string bytes = lfm::read_file(act / "caseA/y.png");
    bytes[bytes.size() / 2] ^= 0x01;
    lfm::write_file_atomic(act / "caseA/y.png", bytes);
    const auto d = lfm::compare_golden(exp, act);
    INFO(describe(d));
    CHECK(has(d, "caseA/y.png", K::differs));
    CHECK(has(d, "caseA/y.png", K::checksum));  // SHA256SUMS no longer matches the file
    CHECK(d.size() == 2);
    // Selecting only the other case hides it.
    CHECK(lfm::compare_golden(exp, act, {"caseB"}).empty());
    CHECK(lfm::compare_golden(exp, act, {"caseA"}).size() == 2);
  }
  SUBCASE("one pixel changed: the detail counts pixels") {
    lfm::ImageU8 im = pattern_image(16, 8, 2);
    im.pixels[3 * 17 + 1] += 3;
    lfm::write_image((act / "caseA/y.png").string(), im);
    lfm::write_file_atomic(act / lfm::kGoldenChecksumFile, lfm::golden_checksums(act));
    const auto d = lfm::compare_golden(exp, act);
    INFO(describe(d));
    REQUIRE(has(d, "caseA/y.png", K::differs));
    CHECK(has(d, "SHA256SUMS", K::differs));
    CHECK(d.size() == 2);  // its own SHA256SUMS is consistent
    const auto it = std::find_if(d.begin(), d.end(), [](const GoldenDifference& x) { return x.path == "caseA/y.png"; });
    CHECK(it->detail == "1 of 128 pixels differ (max 3 of 255)");
  }
  SUBCASE("a missing file") {
    fs::remove(act / "caseB/z.png");
    const auto d = lfm::compare_golden(exp, act);
    INFO(describe(d));
    CHECK(has(d, "caseB/z.png", K::missing));
    CHECK(has(d, "caseB/z.png", K::checksum));  // listed, no such file
    CHECK(d.size() == 2);
  }
  SUBCASE("extra files") {
    lfm::write_image((act / "caseB/w.png").string(), pattern_image(4, 4, 9));
    lfm::write_file_atomic(act / "notes.txt", "hello\n");
    fs::create_directories(act / "caseC");
    lfm::write_file_atomic(act / "caseC/q.png", "not a png");
    const auto d = lfm::compare_golden(exp, act);
    INFO(describe(d));
    CHECK(has(d, "caseB/w.png", K::extra));
    CHECK(has(d, "caseB/w.png", K::checksum));  // not listed
    CHECK(has(d, "notes.txt", K::extra));
    CHECK(has(d, "caseC/q.png", K::extra));
    CHECK(has(d, "caseC/q.png", K::checksum));
    CHECK(d.size() == 5);
  }
  SUBCASE("a wrong or malformed SHA256SUMS line") {
    std::string sums = lfm::read_file(act / lfm::kGoldenChecksumFile);
    sums[0] = sums[0] == '0' ? '1' : '0';  // line 1: caseA/x.png
    sums += "not a checksum line\n";
    lfm::write_file_atomic(act / lfm::kGoldenChecksumFile, sums);
    const auto d = lfm::compare_golden(exp, act);
    INFO(describe(d));
    CHECK(has(d, "SHA256SUMS", K::differs));
    CHECK(has(d, "SHA256SUMS", K::checksum));
    CHECK(has(d, "caseA/x.png", K::checksum));
    CHECK(d.size() == 3);
  }
  CHECK_THROWS_WITH_AS(lfm::compare_golden(exp, t.path / "nowhere"), doctest::Contains("nowhere"), std::runtime_error);
}

TEST_CASE("golden cameras: render cameras, rig 0 and count/2, a held-out camera when none") {
  {
    const lfm::Case c = lfm::read_case((kCases / "cube.json").string());
    const lfm::Mesh mesh = lfm::ParseSDF(c.mesh_path);
    const auto cams = lfm::golden_cameras(c, mesh);
    REQUIRE(cams.size() == 3);
    CHECK(cams[0].first.name == "corner");
    CHECK(cams[0].first.kind == lfm::GoldenCameraKind::render);
    CHECK(cams[1].first.name == "view_0000");
    CHECK(cams[2].first.name == "view_0012");  // 24 cameras
    CHECK(cams[2].first.rig_index == 12);
    const auto rig = lfm::rig_cameras(c, mesh);
    CHECK((cams[2].second.center() - rig[12].center()).norm() == 0);

    lfm::Case bad = c;
    bad.render_cameras[0].name = "../escape";
    CHECK_THROWS_WITH_AS(lfm::golden_cameras(bad, mesh), doctest::Contains("cannot name a golden image"),
                         std::runtime_error);
    bad.render_cameras[0].name = "view_0003";  // would collide with a rig camera's image
    CHECK_THROWS_AS(lfm::golden_cameras(bad, mesh), std::runtime_error);

    // No render camera and a single rig camera: the bisector is that camera, not held out.
    lfm::Case one = c;
    one.render_cameras.clear();
    one.rig.count = 1;
    CHECK_THROWS_WITH_AS(lfm::golden_cameras(one, mesh), doctest::Contains("add a render camera"),
                         std::runtime_error);
  }
  {
    // The occluder has no render cameras (rig: a list of 5).
    const lfm::Case c = lfm::read_case((kCases / "occluder.json").string());
    const lfm::Mesh mesh = lfm::ParseSDF(c.mesh_path);
    REQUIRE(c.render_cameras.empty());
    const auto cams = lfm::golden_cameras(c, mesh);
    REQUIRE(cams.size() == 3);
    CHECK(cams[0].first.name == "view_0000");
    CHECK(cams[1].first.name == "view_0002");
    CHECK(cams[2].first.name == "held_out");
    CHECK(cams[2].first.kind == lfm::GoldenCameraKind::held_out);
    const lfm::CameraView& h = cams[2].second;
    const Eigen::Vector3d target = *c.rig.target;
    // It looks at the target, from between rig cameras 0 and 2, away from every rig camera.
    CHECK(h.R.row(2).transpose().dot((target - h.center()).normalized()) == doctest::Approx(1.0));
    const auto rig = lfm::rig_cameras(c, mesh);
    const double a0 = angle_deg(h.center() - target, rig[0].center() - target);
    const double a2 = angle_deg(h.center() - target, rig[2].center() - target);
    CHECK(a0 == doctest::Approx(a2));
    for (const auto& r : rig) CHECK(angle_deg(h.center() - target, r.center() - target) >= lfm::kHeldOutMinAngleDeg);
    CHECK(h.width == c.rig.width);
  }
}

TEST_CASE("list and select cases") {
  const auto all = lfm::list_cases(kCases);
  REQUIRE(all.size() >= 2);
  CHECK(std::is_sorted(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.name < b.name; }));
  const auto sel = lfm::select_cases(all, "single-triangle,cube,cube");
  REQUIRE(sel.size() == 2);
  CHECK(sel[0].name == "cube");
  CHECK(sel[1].name == "single-triangle");
  CHECK(lfm::select_cases(all, "").size() == all.size());
  CHECK_THROWS_WITH_AS(lfm::select_cases(all, "cube,nosuch"), doctest::Contains("nosuch"), std::runtime_error);
  CHECK_THROWS_AS(lfm::list_cases(kCases / "nowhere"), std::runtime_error);
}

TEST_CASE("generation refuses to replace a folder that is not a golden folder") {
  TempDir t("refuse");
  lfm::write_file_atomic(t.path / "precious.txt", "keep me\n");
  const auto cube = lfm::select_cases(lfm::list_cases(kCases), "cube");
  CHECK_THROWS_WITH_AS(lfm::generate_golden(cube, t.path, {}), doctest::Contains("not a golden folder"),
                       std::runtime_error);
  CHECK(lfm::read_file(t.path / "precious.txt") == "keep me\n");
}

TEST_CASE("generation of the small cases does not depend on threads or run order") {
  TempDir t("generate");
  const auto all = lfm::list_cases(kCases);
  const auto both = lfm::select_cases(all, "cube,single-triangle");
  lfm::GoldenOptions one;
  one.threads = 1;
  const lfm::GoldenResult a = lfm::generate_golden(both, t.path / "a", one);
  REQUIRE(a.cases.size() == 2);
  CHECK(a.files == 6);  // 1 render camera + 2 rig cameras each
  CHECK(a.kept.empty());

  // Two threads, the cases one by one in the other order: the second run keeps the first's.
  lfm::GoldenOptions two;
  two.threads = 2;
  lfm::generate_golden(lfm::select_cases(all, "single-triangle"), t.path / "b", two);
  const lfm::GoldenResult b = lfm::generate_golden(lfm::select_cases(all, "cube"), t.path / "b", two);
  CHECK(b.kept == std::vector<std::string>{"single-triangle"});
  CHECK(b.files == 6);
  const auto d = lfm::compare_golden(t.path / "a", t.path / "b");
  INFO(describe(d));
  CHECK(d.empty());

  // Each image shows the object (pixels other than the black background), and its checksum is
  // the file's.
  for (const auto& c : a.cases)
    for (const auto& im : c.images) {
      INFO(im.file);
      const lfm::Image img = lfm::read_image((t.path / "a" / im.file).string());
      CHECK(img.width == im.width);
      std::size_t object = 0;
      for (std::size_t p = 0; p < img.pixels.size(); p += 3)
        object += img.pixels[p] > 0 || img.pixels[p + 1] > 0 || img.pixels[p + 2] > 0;
      CHECK(object > 0);
      CHECK(object < static_cast<std::size_t>(img.width) * img.height);
      CHECK(lfm::sha256_file(t.path / "a" / im.file) == im.sha256);
    }
  CHECK(lfm::read_file(t.path / "a" / lfm::kGoldenReadmeFile) == lfm::kGoldenReadme);
  // No temporary folder is left beside the output.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(t.path)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"a", "b"});
}
