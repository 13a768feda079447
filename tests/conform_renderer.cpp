// An outside renderer for the tests of `lfm conform run --driver command` (tests/conform_ci_test.cpp):
// a separate program, run once per test from the command template, that renders the kit's
// bundle at the test's camera with this project's rasterizer (profile exact) and writes the
// PNG, or misbehaves on request for one test, as a renderer under development does:
//   conform_renderer BUNDLE CAMERA OUT --camera-json FILE --width W --height H --test T
//                    [--misbehave TEST=MODE ...] [--state DIR]
// MODE: crash (SIGSEGV), hang (sleeps, with a child in its process group that sleeps too and
// writes its pid to DIR/hang.pid), wrong-size (half the width), exit3 (exit status 3, no
// image), no-image (exit 0, no image), black (a wrong image of the right size), flaky (black
// the first time, DIR/flaky.T marks it, right afterwards). It checks that the camera file and
// the size it is given are the test's, and says what it does on stderr (the logs the kit keeps).
#include "raster/profile.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/render/render.h"

#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace {

[[noreturn]] void die(const std::string& why) {
  std::fprintf(stderr, "conform_renderer: %s\n", why.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) die("usage: conform_renderer BUNDLE CAMERA OUT --camera-json F --width W --height H --test T ...");
  const std::string bundle_dir = argv[1], camera = argv[2], out = argv[3];
  std::string camera_json, test, state = ".";
  int width = 0, height = 0;
  std::map<std::string, std::string> misbehave;
  for (int i = 4; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--camera-json") camera_json = v;
    else if (k == "--width") width = std::atoi(v.c_str());
    else if (k == "--height") height = std::atoi(v.c_str());
    else if (k == "--test") test = v;
    else if (k == "--state") state = v;
    else if (k == "--misbehave") misbehave[v.substr(0, v.find('='))] = v.substr(v.find('=') + 1);
    else die("unknown option " + k);
  }
  const nlohmann::json cam = nlohmann::json::parse(lfm::read_file(camera_json));
  if (cam.at("name") != camera || cam.at("width") != width || cam.at("height") != height)
    die("the camera file " + camera_json + " is not camera " + camera + " at " + std::to_string(width) + "x" +
        std::to_string(height));
  const std::string mode = misbehave.count(test) ? misbehave[test] : "";
  std::fprintf(stderr, "conform_renderer: %s %s\n", test.c_str(), mode.empty() ? "render" : mode.c_str());
  std::printf("rendering %s into %s\n", test.c_str(), out.c_str());
  std::fflush(nullptr);
  if (mode == "crash") {
    const rlimit no_core{0, 0};
    setrlimit(RLIMIT_CORE, &no_core);
    std::raise(SIGSEGV);
  }
  if (mode == "hang") {
    if (fork() == 0) {
      std::ofstream(std::filesystem::path(state) / "hang.pid") << getpid() << "\n";
      for (;;) pause();
    }
    for (;;) pause();
  }
  if (mode == "exit3") return 3;
  if (mode == "no-image") return 0;
  const lfm::Bundle b = lfm::read_bundle(bundle_dir);
  lfm::ImageU8 img = lfm::render_frame(b, lfm::bundle_camera(b, camera), lfm::raster::profile_exact(),
                                       lfm::RenderFault::none, 1);
  bool black = mode == "black";
  if (mode == "flaky") {
    const std::filesystem::path mark = std::filesystem::path(state) / ("flaky." + camera);
    black = !std::filesystem::exists(mark);
    std::ofstream(mark) << "ran\n";
  }
  if (black)
    for (auto& p : img.pixels) p = 0;
  if (mode == "wrong-size") {
    lfm::ImageU8 half;
    half.width = img.width / 2;
    half.height = img.height;
    half.channels = img.channels;
    half.pixels.assign(static_cast<std::size_t>(half.width) * half.height * half.channels, 128);
    img = half;
  }
  lfm::write_image(out, img);
  return 0;
}
