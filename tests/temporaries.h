// The temporaries an interrupted or refused write would leave behind: raster/atomic_file.h
// names each one NAME.tmp.PID.N beside its target, so a ".tmp." in a file name under a folder
// is one left there. One definition for the tests that check none is left.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

// The paths under `dir` (recursively; none when it does not exist) whose name holds ".tmp.".
inline std::vector<std::string> temporaries_under(const std::filesystem::path& dir) {
  std::vector<std::string> found;
  if (!std::filesystem::exists(dir)) return found;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) found.push_back(e.path().string());
  return found;
}
