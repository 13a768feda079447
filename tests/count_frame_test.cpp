// lfm_count_frame (ref/bench/count_frame/): the program callgrind counts a frame's
// instructions with executes the frame it is given, fused or plain, and refuses bad arguments.
#include "temp_dir.h"


#include <doctest/doctest.h>

#include <cstdlib>
#include <string>
#include <sys/wait.h>

namespace {

struct Run {
  int status = -1;
  std::string out, err;
};

Run count_frame(const TempDir& t, const std::string& args) {
  const std::string out = t.file("stdout.txt"), err = t.file("stderr.txt");
  const std::string cmd = std::string(LFM_COUNT_FRAME_EXE) + " " + args + " > '" + out + "' 2> '" + err + "'";
  const int rc = std::system(cmd.c_str());
  Run r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace

TEST_CASE("lfm_count_frame executes the bench frame, fused and plain alike, and refuses bad arguments") {
  TempDir t("count-frame");
  const Run fused = count_frame(t, "bench exact 1");
  REQUIRE(fused.status == 0);
  CHECK(fused.out.rfind("hash ", 0) == 0);
  CHECK(fused.out.size() == std::string("hash 0123456789abcdef\n").size());
  const Run plain = count_frame(t, "bench exact 1 plain");
  REQUIRE(plain.status == 0);
  CHECK(plain.out == fused.out);
  // Another profile's frame is another framebuffer (wide keeps more bits than exact's 8).
  const Run wide = count_frame(t, "bench wide 1");
  REQUIRE(wide.status == 0);
  CHECK(wide.out != fused.out);

  // The bandwidth a frame's limit is stated against (raster/README.md "A frame's limit").
  const Run copy = count_frame(t, "memcpy");
  REQUIRE(copy.status == 0);
  CHECK(copy.out.rfind("memcpy 256 MiB x 10: best ", 0) == 0);
  CHECK(copy.out.find(" GB/s (bytes read + written)") != std::string::npos);
  CHECK(count_frame(t, "memcpy 1").status == 2);

  CHECK(count_frame(t, "bench exact").status == 2);
  CHECK(count_frame(t, "bench exact 0").status == 2);
  CHECK(count_frame(t, "bench exact 2x").status == 2);
  CHECK(count_frame(t, "bench exact 1 threaded").status == 2);
  const Run profile = count_frame(t, "bench nope 1");
  CHECK(profile.status == 2);
  CHECK(profile.err.find("nope") != std::string::npos);
  std::string missing_args = t.file("none.drawlist");
  missing_args.append(" exact 1");
  const Run missing = count_frame(t, missing_args);
  CHECK(missing.status == 3);
  CHECK(missing.err.find("none.drawlist") != std::string::npos);
}
