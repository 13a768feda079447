// Test scratch space: a folder under the system's temporary directory, created empty and
// removed with everything in it when the TempDir goes out of scope; and whole-file reads and
// writes. One definition for every test file.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

struct TempDir {
  std::filesystem::path path;
  // lfm_test_TAG_PID_N: unique within the process (N counts) and across concurrent tests (PID).
  explicit TempDir(const std::string& tag = "scratch") {
    static int n = 0;
    path = std::filesystem::temp_directory_path() /
           ("lfm_test_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path / name).string(); }
  // Writes `text` to the file `name` in the folder; returns its path.
  std::string write(const std::string& name, const std::string& text) const;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

inline std::string TempDir::write(const std::string& name, const std::string& text) const {
  spit(path / name, text);
  return file(name);
}
