// lfm_count_frame (ref/bench/count_frame/): the program callgrind counts a frame's
// instructions with executes the frame it is given, fused or plain, and refuses bad arguments.
#include "temp_dir.h"

#include "raster/draw_list.h"
#include "raster/draw_list_io.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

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

// One quad over an 8x8 framebuffer and three passes whose texel lines are worked out by hand
// (pixel x's centre at s = (x + 0.5) / 8, the same for t and y):
//  pass 0: A, 16x16 RGBA8 bilinear, s and t over [0, 1]: u = 16 s - 1/2 = 2x + 1/2, so texels
//          2x and 2x + 1 of rows 2y and 2y + 1: all 16 rows, each row 64 bytes, one line: 16;
//  pass 1: A modulated by B, 4x4 RGB8 nearest (48 bytes: 1 line), added: no new line of A;
//  pass 2: C, 64x64 RGBA8 nearest (rows of 256 bytes, 4 lines), s over [0, 1/4], added:
//          texel 64 s = 2x + 1 (bytes 4 to 63 of its row: line 0), row 64 t = 8y + 4: 8 lines.
// 16 + 1 + 8 = 25 lines; 64 pixels x 3 passes; 64 + 128 + 64 lookups; 256 + 256 + 64 + 64
// texels filtered; the framebuffer 64 x (4 + 4 + 1) bytes.
lfm::raster::DrawList quad_with_three_passes() {
  using namespace lfm::raster;
  DrawList l;
  l.width = l.height = 8;
  l.viewport = {0, 0, 8, 8};
  l.positions = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  l.triangles = {{0, 1, 2}, {0, 2, 3}};
  const auto texture = [](int size, TextureFormat format, Filter filter) {
    Texture t{.width = size, .height = size, .format = format, .filter = filter, .texels = {}};
    t.texels.assign(t.texel_bytes(), 200);
    return t;
  };
  l.textures = {texture(16, TextureFormat::rgba8, Filter::bilinear), texture(4, TextureFormat::rgb8, Filter::nearest),
                texture(64, TextureFormat::rgba8, Filter::nearest)};
  const std::vector<TexCoord> full = {{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}};
  std::vector<TexCoord> quarter = full;
  for (TexCoord& c : quarter) c.s *= 0.25f;
  l.passes = {Pass{.triangles = {0, 1}, .texture0 = 0, .texcoord0 = full, .depth = DepthMode::less_write},
              Pass{.triangles = {0, 1}, .texture0 = 0, .texture1 = 1, .texcoord0 = full, .texcoord1 = full,
                   .combine = Combine::modulate, .blend = Blend::add, .depth = DepthMode::equal},
              Pass{.triangles = {0, 1}, .texture0 = 2, .texcoord0 = quarter, .blend = Blend::add,
                   .depth = DepthMode::equal}};
  return l;
}

}  // namespace

TEST_CASE("lfm_count_frame lines counts the texel lines of a quad's three passes worked out by hand") {
  TempDir t("count-frame-lines");
  const std::string file = t.file("quad.drawlist");
  REQUIRE(lfm::raster::validate(quad_with_three_passes()).empty());
  lfm::raster::write_draw_list(quad_with_three_passes(), file);
  const Run run = count_frame(t, "lines " + file + " exact --json");
  REQUIRE(run.status == 0);
  const nlohmann::json j = nlohmann::json::parse(run.out);
  CHECK(j["covered_pixels"] == 64);
  CHECK(j["pixel_passes"] == 192);
  CHECK(j["lookups"] == 256);
  CHECK(j["texels_filtered"] == 640);
  CHECK(j["texel_lines"] == 25);
  CHECK(j["texel_line_bytes"] == 25 * 64);
  CHECK(j["textures_read"] == 3);
  CHECK(j["texture_bytes"] == 1024 + 48 + 16384);
  CHECK(j["framebuffer_bytes"] == 576);
  CHECK(j["bytes"] == 25 * 64 + 576);
  CHECK(j["tied_bands"] == 0);
  CHECK(j["write_mismatches"] == 0);
  // The kernels' 8-byte loads touch at least the lines of the texels they hold.
  CHECK(j["load_lines"].get<int>() >= 25);

  // The text form says the same; the bench frame's count visits exactly execute()'s fragments.
  const Run text = count_frame(t, "lines " + file + " exact");
  REQUIRE(text.status == 0);
  CHECK(text.out.find("texel lines 25 of 64 bytes: 1600 bytes") != std::string::npos);
  const Run bench = count_frame(t, "lines bench exact --json");
  REQUIRE(bench.status == 0);
  CHECK(nlohmann::json::parse(bench.out)["write_mismatches"] == 0);
  // The bench frame's passes read nine surface atlases of one size at the same coordinates
  // (each triangle's cell, ref/bench/raster_frames.cpp) and each its own view coordinates:
  // pass 0 addresses both of its lookups, every later pass its view lookup only.
  const nlohmann::json addressed = nlohmann::json::parse(bench.out)["passes_addressed"];
  CHECK(addressed["own"] == 1);
  CHECK(addressed["shared"] == 8);
  CHECK(addressed["lookups_shared"] == 8);
  CHECK(addressed["reused"] == 0);
  CHECK(addressed["other"] == 0);

  // Usage errors: a profile the exact kernel does not run, missing or extra arguments.
  CHECK(count_frame(t, "lines " + file + " wide").status == 2);
  CHECK(count_frame(t, "lines " + file).status == 2);
  CHECK(count_frame(t, "lines " + file + " exact --yaml").status == 2);
  CHECK(count_frame(t, "lines " + file + " nope").status == 2);
  const Run missing = count_frame(t, "lines " + t.file("none.drawlist") + " exact");
  CHECK(missing.status == 3);
  CHECK(missing.err.find("none.drawlist") != std::string::npos);
  // The quad drawn twice in pass 0 at one depth: a depth tie, so the executor runs the later
  // passes of the band pass by pass; the same fragments shaded, the same lines.
  lfm::raster::DrawList tied = quad_with_three_passes();
  tied.triangles.push_back(tied.triangles[0]);
  tied.triangles.push_back(tied.triangles[1]);
  tied.passes[0].triangles = {0, 1, 2, 3};
  for (int k = 0; k < 6; ++k) tied.passes[0].texcoord0.push_back(tied.passes[0].texcoord0[k]);
  REQUIRE(lfm::raster::validate(tied).empty());
  lfm::raster::write_draw_list(tied, t.file("tied.drawlist"));
  const Run tie = count_frame(t, "lines " + t.file("tied.drawlist") + " exact --json");
  REQUIRE(tie.status == 0);
  const nlohmann::json k = nlohmann::json::parse(tie.out);
  CHECK(k["tied_bands"] == 1);
  CHECK(k["write_mismatches"] == 0);
  CHECK(k["texel_lines"] == 25);
  CHECK(k["pixel_passes"] == 192);

  // A list the fused executor does not take (pass 1 without depth EQUAL): bad input, named.
  lfm::raster::DrawList plain = quad_with_three_passes();
  plain.passes[1].depth = lfm::raster::DepthMode::off;
  lfm::raster::write_draw_list(plain, t.file("plain.drawlist"));
  const Run refused = count_frame(t, "lines " + t.file("plain.drawlist") + " exact");
  CHECK(refused.status == 3);
  CHECK(refused.err.find("fused executor") != std::string::npos);
}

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
