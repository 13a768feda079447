#include "ref/conform/conform_webgl.h"

#include "raster/atomic_file.h"
#include "ref/base/files.h"
#include "ref/conform/viewer.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

KitWebglRun run_kit_webgl(const Kit& kit, const KitRunOptions& o, const std::string& variant) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.fault != RenderFault::none || o.variant != KitVariant::none)
    throw std::invalid_argument("the WebGL viewer renders the bundle itself: no --fault or draw-list --variant");
  const auto& variants = viewer_variants();
  if (!variant.empty() && variant != "none" && std::find(variants.begin(), variants.end(), variant) == variants.end()) {
    std::string names;
    for (const std::string& v : variants) names += (names.empty() ? "" : ", ") + v;
    throw std::invalid_argument("the WebGL viewer has no variant '" + variant + "' (it has: " + names + ")");
  }
  if (!chromium_available())
    throw std::runtime_error("--driver webgl needs headless Chromium: install the Debian package chromium");
  const fs::path actual = o.actual.empty() ? kit.dir / kKitActualDir : o.actual;
  const fs::path pages = fs::temp_directory_path() / ("lfm-conform-webgl-" + std::to_string(::getpid()));
  const int slot = register_temporary(pages);  // removed if the run is interrupted
  KitWebglRun r;
  ViewerRenderOptions vo;
  vo.variant = variant == "none" ? "" : variant;
  const std::vector<const KitTest*> tests = select_tests(kit, o.cases);
  try {
    for (std::size_t i = 0; i < tests.size();) {
      // The tests of one case (the kit lists them together): one page, one browser.
      std::size_t j = i;
      std::vector<nlohmann::json> cameras;
      while (j < tests.size() && tests[j]->case_name == tests[i]->case_name) cameras.push_back(tests[j++]->camera);
      const fs::path page_dir = pages / tests[i]->case_name;
      write_viewer(kit.dir / tests[i]->bundle, page_dir);
      const ViewerRender v = render_viewer(page_dir / "index.html", cameras, vo);
      r.webgl = v.webgl;
      for (std::size_t k = i; k < j; ++k) {
        const KitTest& t = *tests[k];
        const ImageU8& img = v.frames[k - i];
        if (img.width != t.width || img.height != t.height)
          throw std::runtime_error(t.name + ": the page drew " + std::to_string(img.width) + "x" +
                                   std::to_string(img.height) + ", the camera is " + std::to_string(t.width) + "x" +
                                   std::to_string(t.height));
        // The path rule (ref/base/files.h): no link out of the actual folder is written through.
        const fs::path file = path_inside(actual, t.case_name + "/" + t.camera + ".png", "test " + t.name);
        fs::create_directories(file.parent_path());
        write_image(file.string(), img);
        ++r.run.images;
        if (o.progress) std::fprintf(stderr, "conform run: %s\n", t.name.c_str());
      }
      fs::remove_all(page_dir);
      i = j;
    }
  } catch (...) {
    std::error_code ec;
    fs::remove_all(pages, ec);
    unregister_temporary(slot);
    throw;
  }
  std::error_code ec;
  fs::remove_all(pages, ec);
  unregister_temporary(slot);
  r.run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace lfm
