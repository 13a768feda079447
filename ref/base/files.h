// Reading whole files, the path rule for names read from files, scratch folders, and
// (re-exported from raster/atomic_file.h, the one implementation) the rules that output files
// are never half-written and that an output folder is replaced only when it is lfm's.
#pragma once

#include "raster/atomic_file.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// Reads a whole file. Throws std::runtime_error naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

// The path rule: a name read from a file (a bundle manifest's atlas, a kit's test case, bundle
// and expected image, a camera's photograph in calibration.txt) names something inside the
// folder the file describes, and nothing outside it. `name` must be relative, '/'-separated,
// without "." or ".." components or empty ones, and `folder / name` must stay inside `folder`
// when every symbolic link on the way is followed (a link inside the folder is fine, one out
// of it is not); the part that does not exist yet counts as inside. Returns folder / name.
// Throws std::runtime_error "<what>: '<name>' must ..." otherwise; `what` names the file and
// field ("B/manifest.json: terms[0].surface.pos").
std::filesystem::path path_inside(const std::filesystem::path& folder, std::string_view name,
                                  const std::string& what);

// Every regular file under `dir`, relative to it, '/'-separated, sorted (a folder's listing
// in the same order on every machine: checksums, kit listings, comparisons).
std::vector<std::string> files_under(const std::filesystem::path& dir);

// The bytes of every regular file under `dir` (a bundle's or a kit's size on disk).
std::uintmax_t folder_bytes(const std::filesystem::path& dir);

// Whether `name` is one plain path component (not empty, no '/', not "." or "..", no control
// character): a case or camera name that becomes a file or folder name.
bool plain_name(std::string_view name);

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

// A scratch folder of this process (created empty; "<TMPDIR>/<prefix>-<pid>" unless a path is
// given), registered for interrupt cleanup (SIGINT, SIGTERM) and removed with everything in it
// when the object ends.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& prefix);
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int slot_ = -1;
};

}  // namespace lfm
