// The README's quick start runs as written. The test takes the first code block after the
// heading "## Quick start", swaps the bunny for the cube (cases/cube.json) and every
// --look-at value for a camera that sees the cube (its render camera from cases/cube.json),
// and runs each line literally through /bin/sh in a fresh folder that holds what a fresh
// clone after `./build.sh build` holds at those paths: build/lfm and cases/. Every line must
// exit 0 and leave the file its --out names. Everything else of the block (the command
// names, the options, the relative paths, the order of the steps) is the README's own, so a
// quick start that stops working for a newcomer stops this test.
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSource = LFM_SOURCE_DIR;

// stdout and stderr of a shell command, and its exit status (-1: it did not exit normally).
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

// The lines of the first ``` block after the line "## Quick start" (empty when there is none).
std::vector<std::string> quick_start_block(const std::string& readme) {
  std::istringstream in(readme);
  std::vector<std::string> lines;
  bool heading = false, code = false;
  for (std::string line; std::getline(in, line);) {
    if (!heading) {
      heading = line == "## Quick start";
      continue;
    }
    if (line.rfind("```", 0) == 0) {
      if (code) return lines;
      code = true;
      continue;
    }
    if (code && !line.empty()) lines.push_back(line);
  }
  return {};  // no heading, no block, or a block never closed
}

// The --out value of a command line ("" when it has none).
std::string out_of(const std::string& line) {
  static const std::regex out(R"(--out\s+(\S+))");
  std::smatch m;
  return std::regex_search(line, m, out) ? m[1].str() : "";
}

// "x,y,z,tx,ty,tz": the cube's first render camera, looking at its target (the rig's default,
// the centre of the mesh's bounding box: the cube of cases/meshes/cube.obj is centred at 0).
std::string cube_look_at() {
  const nlohmann::json c = nlohmann::json::parse(slurp(kSource / "cases" / "cube.json"));
  const nlohmann::json& cam = c.at("render_cameras").at(0);
  const nlohmann::json target = cam.contains("target") ? cam.at("target") : nlohmann::json{0, 0, 0};
  std::string s;
  for (const nlohmann::json* v : {&cam.at("position"), &target})
    for (const auto& x : *v) s += (s.empty() ? "" : ",") + x.dump();
  return s;
}

}  // namespace

TEST_CASE("the README's quick start runs to its end, on the cube") {
  const std::vector<std::string> block = quick_start_block(slurp(kSource / "README.md"));
  REQUIRE_MESSAGE(block.size() >= 5, "README.md: no quick-start block of lfm commands after '## Quick start'");

  TempDir dir("quickstart");
  // What a fresh clone holds at the paths the block uses: the built program and the cases.
  fs::create_directories(dir.path / "build");
  fs::create_symlink(fs::path(LFM_EXE), dir.path / "build" / "lfm");
  fs::create_directory_symlink(kSource / "cases", dir.path / "cases");

  static const std::regex look_at(R"(--look-at\s+\S+)");
  const std::string camera = "--look-at " + cube_look_at();
  int replaced_case = 0;
  for (std::string line : block) {
    for (std::size_t at; (at = line.find("cases/bunny.json")) != std::string::npos; ++replaced_case)
      line.replace(at, 16, "cases/cube.json");
    line = std::regex_replace(line, look_at, camera);
    INFO("quick-start line: " << line);
    CHECK_MESSAGE(line.rfind("build/lfm ", 0) == 0, "every line of the block is an lfm command");
    int status = 0;
    // In a subshell ended by a newline: the line's own "# ..." comment must not swallow the
    // redirection run() appends.
    const std::string output = run("(cd '" + dir.path.string() + "' && " + line + "\n)", status);
    INFO("output:\n" << output);
    REQUIRE(status == 0);
    const std::string out = out_of(line);
    if (!out.empty()) CHECK(fs::exists(dir.path / out));
  }
  CHECK_MESSAGE(replaced_case >= 1, "the block starts from a case (cases/bunny.json), captured or processed");
  // The steps' products (README: 1 capture, 2 bundle, 3 our image, 4 draw list, 5 yours).
  for (const char* f : {"cap/calibration.txt", "cap/mesh.obj", "bundle/manifest.json", "ours.png",
                        "view.drawlist", "yours.png"})
    CHECK_MESSAGE(fs::exists(dir.path / f), f);
}
