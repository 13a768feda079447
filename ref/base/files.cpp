#include "ref/base/files.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lfm {

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CreatedFolder::CreatedFolder(const std::filesystem::path& dir) {
  std::error_code ec;
  for (std::filesystem::path p = std::filesystem::absolute(dir, ec).lexically_normal();
       !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    if (!p.has_filename()) {  // "out/": the folder is its parent path
      if (p.parent_path() == p) break;
      continue;
    }
    outermost_ = p;
    if (p.parent_path() == p) break;
  }
}

CreatedFolder::~CreatedFolder() {
  if (outermost_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(outermost_, ec);
}

}  // namespace lfm
