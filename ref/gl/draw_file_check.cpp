#include "ref/gl/draw_file_check.h"

#include "raster/draw_list_io.h"
#include "ref/gl/random_scenes.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

namespace lfm::gl {

namespace fs = std::filesystem;

namespace {

void create_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
}

// Image names come from the file stems: two files with the same stem would overwrite each
// other's images, so they are refused before any work.
void check_stems(const std::vector<std::string>& files) {
  std::map<std::string, std::string> seen;
  for (const std::string& f : files) {
    const std::string stem = fs::path(f).stem().string();
    if (auto [it, fresh] = seen.emplace(stem, f); !fresh)
      throw std::invalid_argument("--draws: " + it->second + " and " + f + " have the same name " +
                                  stem + "; their images would collide (rename one)");
  }
}

}  // namespace

std::string describe_draw_list(const raster::DrawList& l) {
  const auto& v = l.viewport;
  return std::to_string(l.width) + "x" + std::to_string(l.height) + " vp " + std::to_string(v.x) +
         "," + std::to_string(v.y) + " " + std::to_string(v.width) + "x" +
         std::to_string(v.height) + "; " + std::to_string(l.triangles.size()) + " triangles, " +
         std::to_string(l.textures.size()) + " textures, " + std::to_string(l.passes.size()) +
         " passes";
}

std::vector<DrawFileCheck> check_draw_files(GlSession& session, const raster::Profile& profile,
                                            const std::vector<std::string>& files,
                                            const DrawFileCheckOptions& o) {
  if (!o.save_gl.empty() || !o.diff_dir.empty()) check_stems(files);
  if (!o.save_gl.empty()) create_folder(o.save_gl);
  std::vector<DrawFileCheck> checks;
  for (std::size_t i = 0; i < files.size(); ++i) {
    DrawFileCheck fc;
    fc.file = files[i];
    fc.stem = fs::path(fc.file).stem().string();
    const raster::DrawList list = raster::read_draw_list(fc.file);
    fc.description = describe_draw_list(list);
    const raster::Framebuffer ours = raster::execute(list, profile, o.execute);
    const GlImage theirs = session.render(list, o.variant);
    const ImageComparison c = compare_images(view(ours), view(theirs));
    fc.comparison = c;
    fc.totals.add(c);
    if (c.differing() > 0 || c.writes_mismatch > 0) {
      fc.failures.push_back({static_cast<int>(i), fc.description, c});
      if (!o.diff_dir.empty()) write_diff_images(fs::path(o.diff_dir) / fc.stem, ours, theirs);
    }
    if (!o.save_gl.empty()) {
      fc.gl_image = (fs::path(o.save_gl) / (fc.stem + ".gl.png")).string();
      write_png_rgb(fc.gl_image, theirs.width, theirs.height, theirs.color.data(), 4);
    }
    checks.push_back(std::move(fc));
    if (o.progress) o.progress(static_cast<int>(i + 1), static_cast<int>(files.size()));
  }
  return checks;
}

DrawFilesSummary summarize(const std::vector<DrawFileCheck>& checks) {
  DrawFilesSummary s;
  for (const DrawFileCheck& fc : checks) {
    s.totals.add(fc.comparison);
    s.failures.insert(s.failures.end(), fc.failures.begin(), fc.failures.end());
  }
  return s;
}

ExportedScene export_random_scene(std::uint64_t seed, int index, const std::string& dir) {
  if (index < 0) throw std::invalid_argument("export_random_scene: the scene index must not be negative");
  create_folder(dir);
  char name[48];
  std::snprintf(name, sizeof name, "scene_%04d%s", index, raster::kDrawListExtension);
  ExportedScene e;
  e.index = index;
  e.seed = seed;
  e.file = (fs::path(dir) / name).string();
  const RandomScene scene = make_random_scene(seed, index);
  e.description = scene.description;
  raster::write_draw_list(scene.list, e.file);
  return e;
}

}  // namespace lfm::gl
