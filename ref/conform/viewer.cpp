#include "ref/conform/viewer.h"

#include "raster/atomic_file.h"
#include "ref/base/base64.h"
#include "ref/base/files.h"

#include <nlohmann/json.hpp>

#include <set>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

ViewerStats write_viewer(const fs::path& bundle, const fs::path& out) {
  const fs::path manifest_path = bundle / "manifest.json";
  if (!fs::exists(manifest_path))
    throw std::runtime_error(bundle.string() + " is not a bundle (no manifest.json; make one with "
                             "lfm process CASE.json --out BUNDLE)");
  const std::string manifest = read_file(manifest_path);
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(manifest);
  } catch (const std::exception& e) {
    throw std::runtime_error(manifest_path.string() + ": not JSON (" + e.what() + ")");
  }
  if (m.value("format", "") != "lfm-bundle")
    throw std::runtime_error(manifest_path.string() + ": not an lfm bundle manifest");
  std::set<std::string> files;
  for (const auto& t : m.at("terms"))
    for (const char* part : {"surface", "view"})
      for (const char* sign : {"pos", "neg"})
        if (t.at(part).contains(sign) && t.at(part).at(sign).is_string())
          files.insert(t.at(part).at(sign).get<std::string>());
  std::string js = "// lfm view: the bundle " + bundle.filename().string() +
                   " (manifest.json and its atlases), written by lfm view.\nwindow.LFM_BUNDLE = " +
                   manifest + ";\nwindow.LFM_ATLASES = {\n";
  for (const std::string& f : files) {
    const fs::path p = bundle / f;
    if (!fs::exists(p))
      throw std::runtime_error(p.string() + ": atlas named by the manifest is missing (rerun lfm process)");
    js += "  " + nlohmann::json(f).dump() + ": \"" + png_data_url(read_file(p)) + "\",\n";
  }
  js += "};\n";
  Temporary folder(out);  // built beside the target, swapped in whole
  fs::create_directories(folder.path());
  write_file_atomic(folder.path() / "bundle.js", js);
  write_file_atomic(folder.path() / "index.html", viewer_page_html());
  folder.commit();
  return {js.size() + viewer_page_html().size(), static_cast<int>(files.size())};
}

}  // namespace lfm
