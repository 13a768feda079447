// Limits before allocation (issue 30, finding 6): a reader checks every count a file claims
// against a documented maximum and against the bytes the file holds before it sizes a buffer.
// Each forged file here is a few hundred bytes claiming millions of elements; it is read in a
// child process whose address space is capped at 256 MB above the test's own, so a reader that
// allocated first would die of std::bad_alloc there instead of refusing the file by name.
#include "ref/base/files.h"
#include "ref/resampling/resample_io.h"
#include "ref/scene/calibration.h"
#include "ref/scene/mesh.h"
#include "synthetic_light_field.h"
#include "temp_dir.h"

#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kHeadroomBytes = std::size_t{256} << 20;

std::size_t address_space_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

struct Outcome {
  enum Kind { refused, accepted, out_of_memory, other } kind = other;
  std::string message;
};

// Runs `read` in a child with RLIMIT_AS = the current address space + 256 MB; the child
// reports how it ended and, when refused, the std::runtime_error's message.
Outcome read_capped(const std::function<void()>& read) {
  int fd[2];
  REQUIRE(::pipe(fd) == 0);
  const std::size_t cap = address_space_bytes() + kHeadroomBytes;
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::close(fd[0]);
    rlimit lim{cap, cap};
    ::setrlimit(RLIMIT_AS, &lim);
    char kind = 'x';
    std::string message;
    try {
      read();
      kind = 'a';
    } catch (const std::bad_alloc&) {
      kind = 'm';
    } catch (const std::runtime_error& e) {
      kind = 'r';
      message = e.what();
    } catch (...) {
      kind = 'x';
    }
    const std::string out = kind + message;
    (void)!::write(fd[1], out.data(), out.size());
    ::_exit(0);
  }
  ::close(fd[1]);
  std::string got;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd[0], buf, sizeof buf)) > 0;) got.append(buf, static_cast<std::size_t>(n));
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  Outcome o;
  if (got.empty()) return o;  // the child died before reporting (a signal: out of memory too)
  o.kind = got[0] == 'r' ? Outcome::refused : got[0] == 'a' ? Outcome::accepted
           : got[0] == 'm' ? Outcome::out_of_memory : Outcome::other;
  o.message = got.substr(1);
  return o;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// `text` with its header line starting with `key ` replaced by `key value`.
std::string with_header(std::string text, const std::string& key, const std::string& value) {
  const std::size_t at = text.find("\n" + key + " ");
  REQUIRE(at != std::string::npos);
  const std::size_t end = text.find('\n', at + 1);
  text.replace(at + 1, end - at - 1, key + " " + value);
  return text;
}

void check_refused(const Outcome& o, const std::vector<std::string>& parts) {
  INFO("message: " << o.message);
  REQUIRE(o.kind == Outcome::refused);
  for (const std::string& p : parts) CHECK(contains(o.message, p));
  CHECK(contains(o.message, "damaged"));  // what to do: it names the cause, not memory
  CHECK_FALSE(contains(o.message, "memory"));
}

}  // namespace

TEST_CASE("resampled.lfr: a header claiming 2^28 or 10^7 triangles is refused by name, nothing allocated") {
  TempDir dir("limits_lfr");
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::triangle_centred, 1.0, 5, false, 1, 1);
  const fs::path good = dir.path / "good.lfr";
  lfm::write_resampled(lf, good);
  REQUIRE(read_capped([&] { lfm::read_resampled(good); }).kind == Outcome::accepted);
  const std::string bytes = lfm::read_file(good);
  // Cut to the header and a few hundred bytes: the size of the forged files of the issue.
  const std::string head = bytes.substr(0, bytes.find("\nend\n") + 5) + std::string(300, '\0');

  SUBCASE("above the documented maximum (kMaxResampledElements)") {
    const fs::path f = dir.path / "huge.lfr";
    spit(f, with_header(head, "triangles", std::to_string(1LL << 28)));
    check_refused(read_capped([&] { lfm::read_resampled(f); }),
                  {f.string(), "'triangles'", std::to_string(lfm::kMaxResampledElements)});
  }
  SUBCASE("within the maximum, but more than the file holds") {
    const fs::path f = dir.path / "short.lfr";
    spit(f, with_header(head, "triangles", "10000000"));
    check_refused(read_capped([&] { lfm::read_resampled(f); }),
                  {f.string(), "triangles 10000000", "bytes after the header"});
  }
  SUBCASE("vertices, the same") {
    const fs::path f = dir.path / "vertices.lfr";
    spit(f, with_header(head, "vertices", "30000000"));
    check_refused(read_capped([&] { lfm::read_resampled(f); }), {f.string(), "vertices 30000000"});
  }
  SUBCASE("views above kMaxCameras") {
    const fs::path f = dir.path / "views.lfr";
    spit(f, with_header(head, "views", std::to_string(lfm::kMaxCameras + 1)));
    check_refused(read_capped([&] { lfm::read_resampled(f); }),
                  {f.string(), "'views'", std::to_string(lfm::kMaxCameras)});
  }
  SUBCASE("a texture's samples: the view count is valid, the file too short for its samples") {
    // Triangle 0's record: 20 bytes after the mesh, then its views and samples (216 bytes).
    // Cut after the view list and padded with 100 bytes: long enough for the header's counts,
    // too short for the samples, which are refused before they are sized.
    const std::size_t body = bytes.find("\nend\n") + 5;
    const std::size_t rec = body + lf.mesh.vertices.size() * 24 + lf.mesh.triangles.size() * 12;
    const std::size_t cut = rec + 20 + 4 * lf.textures[0].views.size();
    REQUIRE(lf.textures[0].samples.size() * 4 > 100);
    const fs::path f = dir.path / "samples.lfr";
    spit(f, bytes.substr(0, cut) + std::string(100, '\0'));
    check_refused(read_capped([&] { lfm::read_resampled(f); }), {f.string(), "texture of triangle 0: samples"});
  }
}

// The same boundary rule as the bundle's (tests/bundle_test.cpp): every corner of every
// triangle at -1 and at the vertex count is refused, at 0 and the count - 1 read.
TEST_CASE("resampled.lfr: every triangle corner at -1, n, n - 1 and 0") {
  TempDir dir("limits_corners");
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 5, false, 1, 1);
  const std::string bytes = [&] {
    lfm::write_resampled(lf, dir.path / "good.lfr");
    return lfm::read_file(dir.path / "good.lfr");
  }();
  const int nv = static_cast<int>(lf.mesh.vertices.size());
  const std::size_t triangles = bytes.find("\nend\n") + 5 + static_cast<std::size_t>(nv) * 24;
  const fs::path f = dir.path / "corner.lfr";
  for (std::size_t t = 0; t < lf.mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      for (const std::int32_t v : {-1, nv, nv - 1, 0}) {
        std::string damaged = bytes;
        std::memcpy(&damaged[triangles + t * 12 + static_cast<std::size_t>(k) * 4], &v, 4);
        spit(f, damaged);
        std::string e;
        try {
          lfm::read_resampled(f);
        } catch (const std::runtime_error& x) {
          e = x.what();
        }
        INFO("triangle " << t << " corner " << k << " = " << v << ": " << e);
        if (v < 0 || v >= nv)
          CHECK(contains(e, "triangle " + std::to_string(t) + " corner " + std::to_string(k) + " is not a vertex index"));
        else
          CHECK(e.empty());
      }
}

TEST_CASE("resampled.lfr: a view map's fallback at -1 and kViewMapFallbackCount is refused, at the last value read") {
  TempDir dir("limits_fallback");
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 5, false, 1, 1);
  lfm::write_resampled(lf, dir.path / "good.lfr");
  const std::string bytes = lfm::read_file(dir.path / "good.lfr");
  // View map 0 starts after the vertices, the triangles and every texture record.
  std::size_t at = bytes.find("\nend\n") + 5 + lf.mesh.vertices.size() * 24 + lf.mesh.triangles.size() * 12;
  for (const lfm::TriangleTexture& t : lf.textures) at += 20 + 4 * t.views.size() + 4 * t.samples.size();
  const fs::path f = dir.path / "fallback.lfr";
  for (const std::int32_t v : {-1, lfm::kViewMapFallbackCount, lfm::kViewMapFallbackCount - 1}) {
    std::string damaged = bytes;
    std::memcpy(&damaged[at], &v, 4);
    spit(f, damaged);
    std::string e;
    try {
      lfm::read_resampled(f);
    } catch (const std::runtime_error& x) {
      e = x.what();
    }
    INFO("fallback " << v << ": " << e);
    if (v < 0 || v >= lfm::kViewMapFallbackCount)
      CHECK(contains(e, "view map 0: fallback " + std::to_string(v) + " unknown"));
    else
      CHECK(e.empty());
  }
}

TEST_CASE(".lfmat: a header claiming 10^8 rows is refused by its size, not reported as out of memory") {
  TempDir dir("limits_lfmat");
  const lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::triangle_centred, 1.0, 5, false, 1, 1);
  const fs::path good = dir.path / "good.lfmat";
  lfm::write_light_field_matrix(lfm::texture_matrix(lf, 0), lfm::MatrixFileKind::texture, good);
  REQUIRE(read_capped([&] { lfm::read_light_field_matrix(good); }).kind == Outcome::accepted);
  const std::string bytes = lfm::read_file(good);
  const std::string head = bytes.substr(0, bytes.find("\nend\n") + 5) + std::string(200, '\0');
  SUBCASE("rows within the maximum: the file's size decides") {
    const fs::path f = dir.path / "rows.lfmat";
    spit(f, with_header(head, "rows", "100000000"));
    check_refused(read_capped([&] { lfm::read_light_field_matrix(f); }),
                  {f.string(), "rows 100000000", "bytes after the header"});
  }
  SUBCASE("rows above kMaxMatrixRows") {
    const fs::path f = dir.path / "rows_max.lfmat";
    spit(f, with_header(head, "rows", std::to_string(lfm::kMaxMatrixRows + 1)));
    check_refused(read_capped([&] { lfm::read_light_field_matrix(f); }),
                  {f.string(), "'rows'", std::to_string(lfm::kMaxMatrixRows)});
  }
  SUBCASE("columns above kMaxMatrixColumns") {
    const fs::path f = dir.path / "cols.lfmat";
    spit(f, with_header(head, "columns", std::to_string(lfm::kMaxMatrixColumns + 1)));
    check_refused(read_capped([&] { lfm::read_light_field_matrix(f); }),
                  {f.string(), "'columns'", std::to_string(lfm::kMaxMatrixColumns)});
  }
  SUBCASE("one byte too many or too few") {
    for (const std::string& damaged : {bytes + "x", bytes.substr(0, bytes.size() - 1)}) {
      const fs::path f = dir.path / "off_by_one.lfmat";
      spit(f, damaged);
      check_refused(read_capped([&] { lfm::read_light_field_matrix(f); }), {f.string(), "bytes after the header"});
    }
  }
}

namespace {

// One complete record of `size` 1 1 (the smallest valid camera).
std::string camera_record(int i) {
  return "camera c" + std::to_string(i) +
         ".png\nsize 1 1\nintrinsics 1 1 0 0 0\ndistortion 0 0 0 0 0\nrotation 1 0 0 0 1 0 0 0 1\n"
         "translation 0 0 0\n";
}

}  // namespace

TEST_CASE("calibration.txt: more than kMaxCameras records, or a file above kMaxCalibrationBytes, is refused") {
  TempDir dir("limits_calib");
  std::string text = "lfm-calibration 1\n";
  for (int i = 0; i < lfm::kMaxCameras; ++i) text += camera_record(i);
  CHECK(lfm::parse_calibration(text, "cams.txt").views.size() == static_cast<std::size_t>(lfm::kMaxCameras));
  const std::size_t line = static_cast<std::size_t>(lfm::kMaxCameras) * 6 + 2;  // the next record's camera line
  text += camera_record(lfm::kMaxCameras);
  try {
    lfm::parse_calibration(text, "cams.txt");
    FAIL("100,001 records were read");
  } catch (const std::runtime_error& e) {
    INFO(e.what());
    CHECK(contains(e.what(), "cams.txt:" + std::to_string(line) + ":"));
    CHECK(contains(e.what(), "more than 100000 'camera' records"));
    CHECK(contains(e.what(), "kMaxCameras"));
  }
  // A sparse file of 300 MB (no disk used): refused by its size before it is read.
  const fs::path big = dir.path / "calibration.txt";
  spit(big, "lfm-calibration 1\n");
  fs::resize_file(big, std::uintmax_t{300} << 20);
  const Outcome o = read_capped([&] { lfm::ReadCalibFile(big.string()); });
  INFO(o.message);
  REQUIRE(o.kind == Outcome::refused);
  CHECK(contains(o.message, big.string()));
  CHECK(contains(o.message, "kMaxCalibrationBytes"));
}

TEST_CASE("calibration.txt: an image size below 1 x 1 is refused") {
  const std::string rec = camera_record(0);
  for (const char* size : {"size 0 1", "size 1 0"}) {
    std::string text = "lfm-calibration 1\n" + rec;
    text.replace(text.find("size 1 1"), 8, size);
    try {
      lfm::parse_calibration(text, "cams.txt");
      FAIL(size << " was read");
    } catch (const std::runtime_error& e) {
      CHECK(contains(e.what(), "cams.txt:3: 'size' needs two positive integers"));
    }
  }
}

TEST_CASE("OFF meshes: counts the file does not back are refused before CGAL sizes its arrays") {
  TempDir dir("limits_off");
  const auto parse = [](const fs::path& f) { return [f] { lfm::ParseSDF(f.string()); }; };
  SUBCASE("a header claiming 10^8 vertices and faces, above kMaxMeshElements") {
    const fs::path f = dir.path / "huge.off";
    spit(f, "OFF\n100000000 100000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    const Outcome o = read_capped(parse(f));
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, f.string()));
    CHECK(contains(o.message, "line 2: more than 67108864 vertices, faces or edges (kMaxMeshElements"));
  }
  SUBCASE("a header claiming 10^7 vertices, within the maximum, more than the file holds") {
    const fs::path f = dir.path / "short.off";
    spit(f, "OFF\n10000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    const Outcome o = read_capped(parse(f));
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "file ends after 4 of 10000000 vertices"));  // the face line read as one
  }
  SUBCASE("a face claiming 2^31 corners") {
    const fs::path f = dir.path / "corners.off";
    spit(f, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2147483647 0 1 2\n");
    const Outcome o = read_capped(parse(f));
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "face 0 does not list as many corner indices as it declares"));
  }
  SUBCASE("a corner index equal to the vertex count, named by the scan") {
    const fs::path f = dir.path / "index.off";
    spit(f, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
    const Outcome o = read_capped(parse(f));
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "face 0 corner 2 index '3' is not a vertex index in [0, 3)"));
  }
  SUBCASE("a colour CGAL would convert out of unsigned char's range (found by fuzzing)") {
    const fs::path f = dir.path / "colour.off";
    for (const char* colour : {"6 0.5 0.5", "0.5 2 0.5", "300 0 0", "1 1", "nan 0 0"}) {
      spit(f, std::string("COFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 ") + colour + "\n");
      const Outcome o = read_capped(parse(f));
      INFO(colour << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "line 6: face 0: "));
    }
    // A vertex without the colour values the first one has: CGAL reads past its line's values.
    spit(f, "COFF\n3 1 0\n0 0 0 0.5 0.5 0.5\n1 0 0\n0 1 0\n3 0 1 2\n");
    const Outcome short_vertex = read_capped(parse(f));
    INFO(short_vertex.message);
    REQUIRE(short_vertex.kind == Outcome::refused);
    CHECK(contains(short_vertex.message, "line 4: vertex 1 has 0 colour values, vertex 0 3"));
    for (const char* colour : {"", "255 0 128", "6.0 1.0 1.0", "0.5 0.25 1", "1.0 1.0 1.0 0.5", "7"}) {
      spit(f, std::string("COFF\n3 1 0\n0 0 0 0.5 0.5 0.5\n1 0 0 1 1 1\n0 1 0 0 0 0\n3 0 1 2 ") + colour + "\n");
      const Outcome o = read_capped(parse(f));
      INFO(colour << ": " << o.message);
      CHECK(o.kind == Outcome::accepted);
    }
  }
  SUBCASE("a count or an index that is not written as an integer (found by fuzzing)") {
    // CGAL's integer read stops at the '.' of "0." and reads the rest of the line as the first
    // vertex: with no values there it read a colour from an empty list (UBSan).
    const fs::path f = dir.path / "point.off";
    for (const char* counts : {"3 1 0.", "3. 1 0", "3 1e0 0", "3 1 -0", "+3 1 0"}) {
      spit(f, std::string("COFF\n") + counts + "\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
      const Outcome o = read_capped(parse(f));
      INFO(counts << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "line 2: expected the counts 'vertices faces edges'"));
    }
    for (const char* face : {"3. 0 1 2", "3 0 1. 2", "3 0 1 2e0", "3 +0 1 2"}) {
      spit(f, std::string("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n") + face + "\n");
      const Outcome o = read_capped(parse(f));
      INFO(face << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "line 6: face 0 "));
    }
  }
  SUBCASE("the same file with true counts reads") {
    const fs::path f = dir.path / "ok.off";
    spit(f, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    CHECK(read_capped(parse(f)).kind == Outcome::accepted);
  }
}

// The same through the program, as a user meets it: a 287-byte .lfmat claiming 10^8 rows,
// under a 1 GB address-space limit; the message names the file and the field (before the
// check it was "out of memory ... use smaller images", wrong advice for a damaged file).
TEST_CASE("lfm factor on a forged .lfmat under ulimit -v: the file and the rows named, not out of memory") {
  TempDir dir("limits_cli");
  const fs::path f = dir.path / "forged.lfmat";
  spit(f, "lfm-matrix 1\nkind texture\nowner 0\nrows 100000000\ncolumns 6\nchannels 3\nresolution 0\nend\n" +
              std::string(200, '\0'));
  const fs::path log = dir.path / "log";
  const std::string cmd = "ulimit -v 1000000; '" + std::string(LFM_EXE) + "' factor '" + f.string() + "' > '" +
                          log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string out = slurp(log);
  INFO(out);
  CHECK((WIFEXITED(rc) && WEXITSTATUS(rc) == 3));  // an input that is invalid (ref/cli/README.md)
  CHECK(contains(out, f.string() + ": header: rows 100000000 and columns 6 need"));
  CHECK_FALSE(contains(out, "out of memory"));
}

namespace {

// Big-endian int32 and float32, as binary OFF stores them.
std::string be32(std::uint32_t u) {
  return {static_cast<char>(u >> 24), static_cast<char>(u >> 16), static_cast<char>(u >> 8), static_cast<char>(u)};
}
std::string be_int(std::int32_t v) { return be32(static_cast<std::uint32_t>(v)); }
std::string be_float(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return be32(u);
}
// One triangle as binary OFF, with the counts and the face's corner count given.
std::string binary_off(std::int32_t nv, std::int32_t nf, std::int32_t corners, std::int32_t last_index = 2) {
  std::string s = "OFF BINARY\n" + be_int(nv) + be_int(nf) + be_int(0);
  for (const float c : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) s += be_float(c);
  return s + be_int(corners) + be_int(0) + be_int(1) + be_int(last_index);
}

Outcome parse_capped(const fs::path& f) {
  return read_capped([f] { lfm::ParseSDF(f.string()); });
}

}  // namespace

TEST_CASE("binary OFF: counts and corner counts are checked against kMaxMeshElements and the file before CGAL reads it") {
  TempDir dir("limits_binary_off");
  const fs::path f = dir.path / "mesh.off";
  SUBCASE("the true file reads") {
    spit(f, binary_off(3, 1, 3));
    const Outcome o = parse_capped(f);
    INFO(o.message);
    CHECK(o.kind == Outcome::accepted);
  }
  SUBCASE("a negative vertex count (CGAL would size 2^64 - 1 points)") {
    spit(f, binary_off(-1, 1, 3));
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, f.string() + ": binary OFF: counts -1 vertices, 1 faces and 0 edges"));
    CHECK(contains(o.message, "kMaxMeshElements"));
  }
  SUBCASE("10^8 faces, above the maximum") {
    spit(f, binary_off(3, 100000000, 3));
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "counts 3 vertices, 100000000 faces and 0 edges"));
  }
  SUBCASE("10^6 vertices, within the maximum, not in the file") {
    spit(f, binary_off(1000000, 1, 3));
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "1000000 vertices need 12000000 bytes"));
  }
  SUBCASE("a face claiming 2^31 - 1 corners, or -1") {
    for (const std::int32_t corners : {std::int32_t{2147483647}, std::int32_t{-1}, std::int32_t{4}}) {
      spit(f, binary_off(3, 1, corners));
      const Outcome o = parse_capped(f);
      INFO(corners << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "face 0 claims " + std::to_string(corners) + " corners"));
    }
  }
  SUBCASE("a corner index at n and -1 is refused, at n - 1 read") {
    for (const std::int32_t index : {3, -1, 2}) {
      spit(f, binary_off(3, 1, 3, index));
      const Outcome o = parse_capped(f);
      INFO(index << ": " << o.message);
      if (index == 2) {
        CHECK(o.kind == Outcome::accepted);
      } else {
        REQUIRE(o.kind == Outcome::refused);
        CHECK(contains(o.message, "face 0 corner 2 index " + std::to_string(index) + " is not a vertex index in [0, 3)"));
      }
    }
  }
  SUBCASE("an edge count CGAL would double past 2^31 (found by fuzzing), in binary and in text") {
    std::string bytes = binary_off(3, 1, 3);
    bytes.replace(19, 4, be_int(-1082130432));
    spit(f, bytes);
    Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "counts 3 vertices, 1 faces and -1082130432 edges"));
    spit(f, "OFF\n3 1 0 2 0.5 0.5 0 -1.0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");  // a vertex after the counts
    o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "line 2: expected the counts 'vertices faces edges'"));
    spit(f, "OFF\n3 1 2000000000\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "line 2: more than 67108864 vertices, faces or edges"));
  }
  SUBCASE("BINARY in a comment of a text file does not skip the text scan") {
    spit(f, "OFF # BINARY\n100000000 1 0\n0 0 0\n");
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "kMaxMeshElements"));
  }
  SUBCASE("a binary variant other than plain OFF is refused by name") {
    std::string bytes = binary_off(3, 1, 3);
    bytes.insert(0, "C");
    spit(f, bytes);
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "binary OFF variant 'COFF' is not supported"));
  }
}

namespace {

std::string ply_header(const std::string& format, long long vertices, long long faces, const std::string& list_types) {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(faces) +
         "\nproperty list " + list_types + " vertex_indices\nend_header\n";
}
std::string le_float(float f) {
  std::string s(4, '\0');
  std::memcpy(s.data(), &f, 4);
  return s;
}
std::string le_int(std::int32_t v) {
  std::string s(4, '\0');
  std::memcpy(s.data(), &v, 4);
  return s;
}

}  // namespace

TEST_CASE("PLY: element and list counts are checked against the maxima and the file before CGAL sizes a list") {
  TempDir dir("limits_ply");
  const fs::path f = dir.path / "mesh.ply";
  const std::string ascii_data = "0 0 0\n1 0 0\n0 1 0\n";
  SUBCASE("the true ASCII and binary files read") {
    spit(f, ply_header("ascii", 3, 1, "uchar int") + ascii_data + "3 0 1 2\n");
    CHECK(parse_capped(f).kind == Outcome::accepted);
    std::string bin = ply_header("binary_little_endian", 3, 1, "int int");
    for (const float c : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) bin += le_float(c);
    spit(f, bin + le_int(3) + le_int(0) + le_int(1) + le_int(2));
    const Outcome o = parse_capped(f);
    INFO(o.message);
    CHECK(o.kind == Outcome::accepted);
  }
  SUBCASE("an ASCII face list of -1 entries (an int count: CGAL would size 2^64 - 1)") {
    spit(f, ply_header("ascii", 3, 1, "int int") + ascii_data + "-1 0 1 2\n");
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message,
                   f.string() + ": line 13: element 'face' item 0 property 'vertex_indices': the list count '-1'"));
    CHECK(contains(o.message, "kMaxFaceCorners"));
  }
  SUBCASE("a binary face list claiming 2^31 - 1 entries, and one claiming 4 in a file that holds 3") {
    for (const std::int32_t n : {std::int32_t{2147483647}, std::int32_t{4}}) {
      std::string bin = ply_header("binary_little_endian", 3, 1, "int int");
      for (const float c : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) bin += le_float(c);
      spit(f, bin + le_int(n) + le_int(0) + le_int(1) + le_int(2));
      const Outcome o = parse_capped(f);
      INFO(n << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "element 'face' item 0 property 'vertex_indices' claims " + std::to_string(n) +
                                    " entries; at most 1048576 (kMaxFaceCorners) and 3 the file still holds"));
    }
  }
  SUBCASE("an element count above kMaxMeshElements, and one the file does not back") {
    spit(f, ply_header("ascii", 100000000, 1, "uchar int") + ascii_data + "3 0 1 2\n");
    Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "line 3: element 'vertex' claims 100000000 items, more than 67108864 (kMaxMeshElements"));
    spit(f, ply_header("ascii", 1000000, 1, "uchar int") + ascii_data + "3 0 1 2\n");
    o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "the file ends inside element 'vertex' item 4 property 'y'"));
  }
  SUBCASE("an element without properties, which CGAL would loop over 10^7 times") {
    spit(f, "ply\nformat ascii 1.0\nelement junk 10000000\n" + ply_header("ascii", 3, 1, "uchar int").substr(21) +
                ascii_data + "3 0 1 2\n");
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "line 3: element 'junk' claims 10000000 items but has no property"));
  }
  SUBCASE("a vertex coordinate of an integer type or a list (CGAL would call through a null cast; found by fuzzing)") {
    for (const char* decl : {"property uint8 z", "property list uchar float z"}) {
      std::string text = ply_header("ascii", 3, 1, "uchar int") + ascii_data + "3 0 1 2\n";
      text.replace(text.find("property float z"), 16, decl);
      spit(f, text);
      const Outcome o = parse_capped(f);
      INFO(decl << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, "line 6: vertex property 'z' must be a float or double"));
    }
  }
  SUBCASE("an ASCII value that is not one of its type (CGAL would read every later value uninitialized; found by fuzzing)") {
    // The regression input: a face index written 2x. CGAL's stream read takes the 2, fails at
    // the x and sets badbit; every later read leaves its variable uninitialized, and a list
    // count read so sized a 4.69 GB buffer under the fuzzer.
    const fs::path regression = fs::path(LFM_SOURCE_DIR) / "ref/fuzz/regressions/mesh_ply/index-not-a-number.ply";
    Outcome o = parse_capped(regression);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, regression.string() + ": line 17: element 'face' item 1 property 'vertex_indices' entry 1: "
                                                    "'2x' is not an integer of the signed 32-bit range"));
    // Each kind of token CGAL's read does not take whole: a count, an index and a coordinate.
    const std::string faces = "3 0 1 2\n";
    struct Case {
      std::string list_types, vertices, face, expected;
    };
    const Case cases[] = {
        {"uchar int", ascii_data, "300 0 1 2\n", "line 13: element 'face' item 0 property 'vertex_indices': the list count "
                                                "'300' is not an integer of the unsigned 8-bit range"},
        {"int int", ascii_data, "+3 0 1 2\n", "the list count '+3' is not an integer of the signed 32-bit range"},
        {"uchar uint", ascii_data, "3 0 -1 2\n", "entry 1: '-1' is not an integer of the unsigned 32-bit range"},
        {"uchar int", ascii_data, "3 0 1 2147483648\n", "entry 2: '2147483648' is not an integer of the signed 32-bit"},
        {"uchar int", "0 0 0\n1 0 nan\n0 1 0\n", faces,
         "line 11: element 'vertex' item 1 property 'z': 'nan' is not a finite float"},
        {"uchar int", "0 0 0\n1 0 0\n0 1e39 0\n", faces, "item 2 property 'y': '1e39' is not a finite float"},
        {"uchar int", "0 0 0\n1 0 0\n0 1 0.5.\n", faces, "item 2 property 'z': '0.5.' is not a finite float"},
        {"uchar int", std::string("0 0 0\n1 0 0\n0 1 0") + '\0' + "\n", faces, "item 2 property 'z': '0"},
    };
    for (const Case& c : cases) {
      spit(f, ply_header("ascii", 3, 1, c.list_types) + c.vertices + c.face);
      o = parse_capped(f);
      INFO(c.expected << ": " << o.message);
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, c.expected));
    }
    // The values that are one of their type still read: signs, exponents, a point alone.
    spit(f, ply_header("ascii", 3, 1, "uchar uint") + "-0 +0 .0\n1e0 0. -0.0\n0 1.0E+0 0\n" + "3 0 1 2\n");
    o = parse_capped(f);
    INFO(o.message);
    CHECK(o.kind == Outcome::accepted);
  }
  SUBCASE("a property type CGAL does not know (it would skip it and misread every later byte)") {
    std::string text = ply_header("ascii", 3, 1, "uchar int") + ascii_data + "3 0 1 2\n";
    text.replace(text.find("property float z"), 16, "property int64 z");
    spit(f, text);
    const Outcome o = parse_capped(f);
    INFO(o.message);
    REQUIRE(o.kind == Outcome::refused);
    CHECK(contains(o.message, "line 6: unknown property type 'int64'"));
  }
}

TEST_CASE("OBJ: a face with more corners than tinyobjloader keeps is refused by line, 255 read") {
  TempDir dir("limits_obj");
  const fs::path f = dir.path / "mesh.obj";
  for (const int corners : {255, 256}) {
    std::string text;
    for (int i = 0; i < corners; ++i) {
      const double a = 2 * 3.14159265358979 * i / corners;
      text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
    }
    text += "f";
    for (int i = 1; i <= corners; ++i) text += " " + std::to_string(i);
    text += "\nf 1 2 3\n";
    spit(f, text);
    const Outcome o = parse_capped(f);
    INFO(corners << ": " << o.message);
    if (corners == 255) {
      CHECK(o.kind == Outcome::accepted);
    } else {
      REQUIRE(o.kind == Outcome::refused);
      CHECK(contains(o.message, f.string() + ": line 257: face 1 has 256 corners; tinyobjloader keeps at most 255"));
    }
  }
}
