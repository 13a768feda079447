// The conformance kit the tests share (tests/CMakeLists.txt: the ctest fixture conform_kit
// exports it once, with `lfm conform export --threads 2`, into LFM_BINARY_DIR/test-kit before
// conform_test and viewer_test run). Processing the bunny is most of an export (about 60 s on
// an idle machine, over 200 s on 2 loaded cores), so it is done once per test run. A test
// binary run by hand, outside ctest, exports the kit itself when it is missing.
#pragma once

#include "raster/atomic_file.h"
#include "ref/conform/conform_kit.h"
#include "ref/golden/golden.h"

#include <unistd.h>

#include <filesystem>
#include <string>

namespace lfm::test {

inline std::filesystem::path shared_kit_dir() { return std::filesystem::path(LFM_BINARY_DIR) / "test-kit"; }

inline const Kit& shared_kit() {
  static const Kit kit = [] {
    const std::filesystem::path dir = shared_kit_dir();
    if (!std::filesystem::exists(dir / kKitManifestFile)) {
      KitExportOptions o;
      o.threads = 2;
      export_kit(list_cases(std::filesystem::path(LFM_SOURCE_DIR) / "cases"), dir, o);
    }
    return read_kit(dir);
  }();
  return kit;
}

// A private copy of the shared kit (the checks write actual/ and results/ into it, and tests
// run in parallel), removed with the object.
struct KitCopy {
  std::filesystem::path dir;
  explicit KitCopy(const std::string& what)
      : dir(std::filesystem::temp_directory_path() / ("lfm-kit-" + what + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir);
    std::filesystem::copy(shared_kit().dir, dir, std::filesystem::copy_options::recursive);
    std::filesystem::remove_all(dir / kKitActualDir);
    std::filesystem::remove_all(dir / kKitResultsDir);
  }
  ~KitCopy() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  Kit kit() const { return read_kit(dir); }
};

}  // namespace lfm::test
