// `lfm demo`: what `./build.sh demo` runs. Renders an LFM-like multi-pass frame with each
// shipped profile and writes the images into the output folder.
#include "raster/execute.h"
#include "ref/cli/command.h"
#include "ref/framebuffer_image.h"
#include "ref/image_io.h"
#include "tests/bench/raster_frames.h"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace {

struct Options {
  std::string out = "out";
  int size = 512;
};

const lfm::cli::Command reg{
    "", "demo", "render the demonstration scene into a folder (what ./build.sh demo runs)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "output folder (created)");
      app.add_option("--size", o->size, "image size in pixels")->check(CLI::Range(16, 4096));
      return [o] {
        using namespace lfm;
        std::filesystem::create_directories(o->out);
        const raster::DrawList list = bench::lfm_like_frame(o->size, 3674, 9);
        std::printf("demo: an LFM-like frame, %zu triangles x %zu product passes, %dx%d\n",
                    list.triangles.size(), list.passes.size(), o->size, o->size);
        for (const raster::Profile* p : raster::all_profiles()) {
          const raster::Framebuffer fb = raster::execute(list, *p);
          const std::string path = (std::filesystem::path(o->out) / (p->name + ".png")).string();
          write_image(path, framebuffer_to_image(fb, true));
          std::printf("  %-9s %s\n", p->name.c_str(), path.c_str());
        }
        return 0;
      };
    }};

}  // namespace
