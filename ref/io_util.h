// Output files are never half-written: everything is written to a temporary name beside the
// target and renamed over it only when complete (rename(2) is atomic within a filesystem).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace lfm {

// A temporary path in the same directory as `target`, unique to this process and call.
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// Writes `bytes` to `path` atomically. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file. Throws std::runtime_error naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

// Renames `temporary` to `target`, removing `temporary` and throwing on failure.
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& target);

}  // namespace lfm
