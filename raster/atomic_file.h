// Output files are never half-written: every writer in lfm (the rasterizer's draw-list files,
// every stage's outputs, golden images, bundles) writes to a temporary name beside the target
// and renames it over the target only when complete (rename(2) is atomic within a filesystem).
// This is the one implementation of that rule; it lives in raster/, the bottom layer, because
// both libraries write files and raster/ depends on nothing above it.
//
// Temporaries are registered while they exist: install_interrupt_cleanup() makes SIGINT and
// SIGTERM remove them (unlink(2) only, async-signal-safe) before the process ends, so an
// interrupted run leaves no *.tmp.* files behind. A temporary folder (a bundle being built)
// cannot be removed from a signal handler; the next folder committed to the same target removes
// the stale ones whose process is gone, so a rerun leaves nothing behind either.
//
// Does not implement: fsync (a power cut may lose a completed file, never expose a partial
// one), cross-filesystem moves (temporaries always sit beside their target).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace lfm {

// A temporary path in the same directory as `target`, unique to this process and call:
// "<target>.tmp.<pid>.<n>".
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// Writes `bytes` to `path` atomically. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Renames `temporary` to `target`, removing `temporary` and throwing on failure.
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& target);

// A temporary file or folder beside `target`, registered for interrupt cleanup and removed when
// the object goes out of scope unless commit() renamed it over the target first. A folder
// target is replaced whole: the old folder moves aside, the new one takes its name, the old one
// is removed (and put back if the rename fails), so readers see the old or the new, never a mix.
class Temporary {
 public:
  explicit Temporary(std::filesystem::path target);
  ~Temporary();
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();

 private:
  std::filesystem::path target_, path_;
  int slot_ = -1;
  bool committed_ = false;
};

// Installs SIGINT and SIGTERM handlers that remove every registered temporary file, then end
// the process with the signal's default action. Idempotent.
void install_interrupt_cleanup();

// Registration used by Temporary (and by writers that name their temporary themselves, such
// as OpenImageIO's): a slot number to pass to unregister_temporary, or -1 when the table is
// full (the file is then only removed by its owner).
int register_temporary(const std::filesystem::path& path);
void unregister_temporary(int slot);

}  // namespace lfm
