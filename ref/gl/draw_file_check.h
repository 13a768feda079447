// `lfm glcheck --draws` and `--export-scene`: draw-list files (raster/draw_list_io.h) through
// raster::execute under a profile and through a GL driver, each compared exactly (colour and
// fragment counts), with the GL image and the difference images written on request; and a
// random scene (random_scenes.h) written as such a file.
#pragma once

#include "raster/execute.h"
#include "raster/profile.h"
#include "ref/gl/compare.h"
#include "ref/gl/cross_check.h"
#include "ref/gl/gl_render.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lfm::gl {

struct DrawFileCheckOptions {
  raster::ExecuteOptions execute;
  GlVariant variant;     // how the GL side is set up (half_float_target for a half_float profile)
  std::string diff_dir;  // when set: diff_dir/<file stem>/{ours,gl,diff}.png per differing file
  std::string save_gl;   // when set: save_gl/<file stem>.gl.png for every file (RGB8, top row first)
  std::function<void(int done, int total)> progress;  // optional, after each file
};

struct DrawFileCheck {
  std::string file, stem, description;
  std::string gl_image;        // the file written under save_gl, if any
  ImageComparison comparison;
  SuiteComparison totals;      // of this one file
  std::vector<SceneFailure> failures;  // this file (index: its position), when not identical
  bool identical() const { return failures.empty(); }
};

// One check per file, in order. Image names come from the file stems: with diff_dir or
// save_gl, two files with the same stem are refused before any work (std::invalid_argument).
std::vector<DrawFileCheck> check_draw_files(GlSession& session, const raster::Profile& profile,
                                            const std::vector<std::string>& files,
                                            const DrawFileCheckOptions& options);

// The totals over every file and the failures of all (index: the file's position).
struct DrawFilesSummary {
  SuiteComparison totals;
  std::vector<SceneFailure> failures;
  bool pass() const { return failures.empty(); }
};
DrawFilesSummary summarize(const std::vector<DrawFileCheck>& checks);

// "WxH vp X,Y WxH; N triangles, N textures, N passes".
std::string describe_draw_list(const raster::DrawList& list);

// Random scene `index` under `seed` written as DIR/scene_NNNN.drawlist (DIR created).
struct ExportedScene {
  int index = 0;
  std::uint64_t seed = 0;
  std::string description, file;
};
ExportedScene export_random_scene(std::uint64_t seed, int index, const std::string& dir);

}  // namespace lfm::gl
