// Reading whole files, and (re-exported from raster/atomic_file.h, the one implementation)
// the rule that output files are never half-written: temporary name, then rename.
#pragma once

#include "raster/atomic_file.h"

#include <filesystem>
#include <string>

namespace lfm {

// Reads a whole file. Throws std::runtime_error naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

// Folders a command is about to create, removed again if it fails: construct before creating
// `dir` (it notes the outermost of `dir` and its parents that does not exist yet); unless
// keep() is called, the destructor removes that folder with everything in it. Nothing that
// existed before is ever removed.
class CreatedFolder {
 public:
  explicit CreatedFolder(const std::filesystem::path& dir);
  ~CreatedFolder();
  CreatedFolder(const CreatedFolder&) = delete;
  CreatedFolder& operator=(const CreatedFolder&) = delete;
  void keep() { outermost_.clear(); }

 private:
  std::filesystem::path outermost_;  // empty: nothing to remove
};

}  // namespace lfm
