// Reading whole files, and (re-exported from raster/atomic_file.h, the one implementation)
// the rule that output files are never half-written: temporary name, then rename.
#pragma once

#include "raster/atomic_file.h"

#include <filesystem>
#include <string>

namespace lfm {

// Reads a whole file. Throws std::runtime_error naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace lfm
