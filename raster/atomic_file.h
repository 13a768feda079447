// Output files are never half-written: every writer in lfm (the rasterizer's draw-list files,
// every stage's outputs, golden images, bundles) writes to a temporary name beside the target
// and renames it over the target only when complete (rename(2) is atomic within a filesystem).
// This is the one implementation of that rule; it lives in raster/, the bottom layer, because
// both libraries write files and raster/ depends on nothing above it.
//
// Temporaries are registered while they exist: install_interrupt_cleanup() makes SIGINT and
// SIGTERM end the registered child processes (gnuplot) and remove the registered temporaries,
// files and folders, with system calls only (async-signal-safe), before the process ends, so
// an interrupted run leaves no *.tmp.* behind. A folder temporary that a SIGKILL left is
// removed by the next folder committed to the same target.
//
// The output rule (one for every --out of every command): lfm replaces an output folder whole,
// and removes the old folder only when it is absent, empty or lfm's own: recognised by its
// content (a bundle, a kit, a golden folder, an explain page: OutputFolderRule::why_not_ours)
// or, for folders with no recognisable content (the view page, the kit report), by the marker
// file kOutputMarkerFile that lfm writes into them. Anything else is refused, naming the folder
// and what to do, before any work. The same check locks the folder (flock(2) on
// "<folder>.tmp.lock" beside it, released when the process ends), so a second run into the
// same --out refuses instead of mixing its files with the first's.
//
// Does not implement: fsync (a power cut may lose a completed file, never expose a partial
// one), cross-filesystem moves (temporaries always sit beside their target), locks over NFS
// (flock there is per client).
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <functional>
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

// The marker of an output folder that has no content of its own to be recognised by: its
// first line is the rule's kind.
inline constexpr const char* kOutputMarkerFile = ".lfm-output";

// What an output folder is, for the output rule.
struct OutputFolderRule {
  // What lfm writes there, for messages and the marker: "an lfm view page".
  std::string kind;
  // Whether an existing, non-empty folder is one lfm wrote of this kind, by its content: ""
  // when it is, else why not ("it holds notes.txt, which is not part of a bundle").
  std::function<std::string(const std::filesystem::path&)> why_not_ours;
  // By the marker: the folder holds kOutputMarkerFile naming `kind` (Temporary writes it into
  // the new folder). Always so when why_not_ours is empty; with both, why_not_ours recognises
  // the folders that lfm wrote before it wrote markers.
  bool marker = false;
  bool uses_marker() const { return marker || !why_not_ours; }
};

// Why `dir` may not be replaced under `rule`, or "" when it may: absent, empty or lfm's. Never
// the current folder or one above it (replacing it would pull the ground from under the user).
std::string output_folder_problem(const std::filesystem::path& dir, const OutputFolderRule& rule);

// Throws std::runtime_error naming `dir` and what to do when output_folder_problem finds one,
// else (lock true) locks `dir` for the rest of the process (lock_output_folder). Commands call
// it before any work; Temporary's folder constructor checks again, under its own lock.
void check_output_folder(const std::filesystem::path& dir, const OutputFolderRule& rule, bool lock = true);

// Takes the advisory lock of the output `dir` ("<dir>.tmp.lock" beside it, holding the pid)
// until the process ends; throws std::runtime_error naming the process that holds it. A lock
// this process holds already is kept. No lock is taken while the folder above `dir` does not
// exist (nothing can be written there yet; Temporary locks again once it does).
void lock_output_folder(const std::filesystem::path& dir);

// A temporary file or folder beside `target`, registered for interrupt cleanup and removed when
// the object goes out of scope unless commit() renamed it over the target first.
class Temporary {
 public:
  // A file: path() is a name for the caller to write.
  explicit Temporary(std::filesystem::path target);
  // A folder that replaces `target` whole under `rule`: checks the rule (throws as
  // check_output_folder), locks `target` while the object lives, creates path() (and the
  // folders above `target`) and, for a marker rule, writes the marker into it. commit() moves
  // the old folder aside, gives the new one its name and removes the old (putting it back if
  // the rename fails), so readers see the old or the new, never a mix; it checks the rule again
  // first.
  Temporary(std::filesystem::path target, OutputFolderRule rule);
  ~Temporary();
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& target() const { return target_; }
  // Throws std::runtime_error (removing nothing) when a folder would replace a non-empty
  // folder without a rule, or the rule refuses it.
  void commit();

 private:
  std::filesystem::path target_, path_;
  int slot_ = -1;
  bool committed_ = false;
  bool folder_ = false;
  OutputFolderRule rule_;
  std::string lock_;  // the lock this object released when it ends ("" when none)
};

// Installs SIGINT and SIGTERM handlers that end the registered child processes, remove every
// registered temporary file and folder, then end the process with the signal's default action.
// Idempotent.
void install_interrupt_cleanup();

// Registration used by Temporary (and by writers that name their temporary themselves, such
// as OpenImageIO's, and scratch folders): a slot number to pass to unregister_temporary, or -1
// when the table is full (the path is then only removed by its owner). A folder is removed
// with everything in it.
int register_temporary(const std::filesystem::path& path);
void unregister_temporary(int slot);

// A child process (gnuplot) that writes a registered temporary: the interrupt handler kills it
// (SIGKILL) and waits for it before removing the temporaries, so it cannot write one after.
// Returns a slot for unregister_child_process, or -1 when the table is full.
int register_child_process(pid_t pid);
void unregister_child_process(int slot);

}  // namespace lfm
