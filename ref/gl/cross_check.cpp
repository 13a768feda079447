#include "ref/gl/cross_check.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace lfm::gl {

void write_diff_images(const std::filesystem::path& dir, const raster::Framebuffer& ours,
                       const GlImage& gl) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  write_png_rgb((dir / "ours.png").string(), ours.width, ours.height, ours.color.data(), 4);
  write_png_rgb((dir / "gl.png").string(), gl.width, gl.height, gl.color.data(), 4);
  const std::vector<std::uint8_t> mask = diff_mask(view(ours), view(gl));
  write_png_rgb((dir / "diff.png").string(), gl.width, gl.height, mask.data(), 3);
}

std::string default_profile_for(const GlSession& session) {
  const std::string& r = session.renderer();
  if (r.find("llvmpipe") != std::string::npos) return "llvmpipe";
  if (r.find("softpipe") != std::string::npos) return "softpipe";
  return "exact";
}

CrossCheckReport cross_check(GlSession& session, const raster::Profile& profile,
                             const CrossCheckOptions& options) {
  if (options.count < 0 || options.first < 0)
    throw std::invalid_argument("cross_check: scene range must not be negative");
  CrossCheckReport report;
  for (int k = 0; k < options.count; ++k) {
    const int index = options.first + k;
    const RandomScene scene =
        options.bc1 ? make_random_bc1_scene(options.seed, index) : make_random_scene(options.seed, index);
    const raster::Framebuffer ours = raster::execute(scene.list, profile, options.execute);
    const GlImage theirs = session.render(scene.list, options.variant);
    const ImageComparison c = compare_images(view(ours), view(theirs));
    report.totals.add(c);
    if (c.differing() > 0 || c.writes_mismatch > 0) {
      report.failures.push_back({index, scene.description, c});
      if (!options.diff_dir.empty()) {
        char name[32];
        std::snprintf(name, sizeof name, "scene_%04d", index);
        write_diff_images(std::filesystem::path(options.diff_dir) / name, ours, theirs);
      }
    }
    if (options.progress) options.progress(k + 1, options.count);
  }
  return report;
}

}  // namespace lfm::gl
