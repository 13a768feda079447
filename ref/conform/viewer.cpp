#include "ref/conform/viewer.h"

#include "raster/atomic_file.h"
#include "ref/base/base64.h"
#include "ref/base/escape.h"
#include "ref/base/files.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/bundle/manifest_arrays.h"

#include <fstream>
#include <map>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

const OutputFolderRule& viewer_folder_rule() {
  // The marker; and a page lfm view wrote before markers: index.html and bundle.js only, the
  // script beginning with its comment.
  static const OutputFolderRule rule{"an lfm view page", [](const fs::path& dir) -> std::string {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n != "index.html" && n != "bundle.js") return "it holds " + n;
    }
    std::ifstream in(dir / "bundle.js");
    std::string first;
    std::getline(in, first);
    return first.rfind("// lfm view: ", 0) == 0 ? "" : "no bundle.js of lfm view";
  }, true};
  return rule;
}

// Deflate level of the PNG a VQ atlas's decoded texels travel in (zlib's default: the page's
// size, not its writing time, is what a reader waits on).
constexpr int kDecodedPngLevel = 6;

ViewerStats write_viewer(const fs::path& bundle, const fs::path& out) {
  // Refused before any work; the Temporary below locks the folder while it is written.
  check_output_folder(out, viewer_folder_rule(), false);
  // The one validating reader (bundle.h read_bundle, as lfm render reads it): every field,
  // every atlas name inside the bundle (the path rule) and every atlas decoded at its size, so
  // the page embeds nothing that render would refuse and nothing from outside the bundle.
  const Bundle b = read_bundle(bundle);
  // A compact manifest (manifest_arrays.h) travels as the full text: the page reads one JSON.
  const std::string manifest = manifest_json_text(bundle / kBundleManifest);
  std::map<std::string, const Atlas*> files;  // by name: the page's order
  for (const BundleTerm& t : b.terms)
    for (const auto* atlases : {&t.surface, &t.view})
      for (const Atlas& a : *atlases)
        if (a.present()) files[a.file] = &a;
  // The folder's name is the user's: written as an escaped string literal, it cannot end the
  // comment line and run as script.
  fs::path folder_name = bundle.lexically_normal();
  if (!folder_name.has_filename()) folder_name = folder_name.parent_path();
  const std::string name = folder_name.filename().string();
  std::string js = "// lfm view: the bundle " + js_string(name.empty() ? bundle.string() : name) +
                   " (manifest.json and its atlases), written by lfm view.\nwindow.LFM_BUNDLE = " +
                   manifest + ";\nwindow.LFM_ATLASES = {\n";
  for (const auto& [f, a] : files) {
    // A PNG atlas (uncompressed or quant) travels as its file, a BC1 atlas as its KTX file,
    // whose blocks the page uploads (viewer.h). The VQ and pack files are decoded here, by the
    // reader that decoded them for lfm render: a vq or pack atlas as a PNG of its texels, a
    // vq+bc1 atlas as the KTX file of its assembled blocks; the page tells the two kinds by
    // their data URL.
    std::string url;
    if (a->format == AtlasFormat::png) url = png_data_url(read_file(path_inside(bundle, f, "atlas")));
    else if (a->format == AtlasFormat::vq || a->format == AtlasFormat::pack)
      url = png_data_url(png_bytes(a->width, a->height, 3, a->rgb.data(), kDecodedPngLevel));
    else
      url = "data:application/octet-stream;base64," +
            base64_encode(a->format == AtlasFormat::bc1 ? read_file(path_inside(bundle, f, "atlas"))
                                                        : ktx_bc1_bytes(a->width, a->height, a->bc1));
    js += "  " + js_string(f) + ": \"" + url + "\",\n";
  }
  js += "};\n";
  Temporary folder(out, viewer_folder_rule());  // built beside the target, swapped in whole
  write_file_atomic(folder.path() / "bundle.js", js);
  write_file_atomic(folder.path() / "index.html", viewer_page_html());
  folder.commit();
  return {js.size() + viewer_page_html().size(), static_cast<int>(files.size())};
}

}  // namespace lfm
