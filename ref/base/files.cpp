#include "ref/base/files.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace fs = std::filesystem;

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path().lexically_relative(dir).generic_string());
  std::sort(out.begin(), out.end());
  return out;
}

std::uintmax_t folder_bytes(const fs::path& dir) {
  std::uintmax_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

bool plain_name(std::string_view n) {
  if (n.empty() || n == "." || n == "..") return false;
  return std::none_of(n.begin(), n.end(), [](char c) { return c == '/' || static_cast<unsigned char>(c) < 0x20; });
}

fs::path path_inside(const fs::path& folder, std::string_view name, const std::string& what) {
  auto fail = [&](const std::string& why) -> void {
    throw std::runtime_error(what + ": '" + std::string(name) + "' " + why);
  };
  if (name.empty()) fail("is empty: it must name a file inside " + folder.string());
  if (name.front() == '/') fail("is an absolute path: it must be relative to " + folder.string());
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t slash = std::min(name.find('/', start), name.size());
    const std::string_view part = name.substr(start, slash - start);
    if (part.empty() || part == "." || part == "..")
      fail("has an empty, '.' or '..' part: it must name a file inside " + folder.string());
    if (std::any_of(part.begin(), part.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; }))
      fail("holds a control character");
    start = slash + 1;
  }
  const fs::path p = folder / fs::path(std::string(name));
  // Every symbolic link on the way is followed (weakly_canonical): the result must still be
  // inside the folder, itself with its links followed.
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(fs::absolute(folder, ec), ec);
  const fs::path real = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) fail("cannot be resolved inside " + folder.string() + ": " + ec.message());
  const fs::path rel = real.lexically_relative(base);
  if (rel.empty() || rel == "." || *rel.begin() == "..")
    fail("leads out of " + folder.string() + " through a symbolic link (to " + real.string() +
         "): lfm reads and writes only inside the folder");
  return p;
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

ScratchFolder::ScratchFolder(const std::string& prefix)
    : path_(fs::temp_directory_path() / (prefix + "-" + std::to_string(::getpid()))) {
  std::error_code ec;
  fs::remove_all(path_, ec);  // a folder of an earlier process with this pid is gone
  slot_ = register_temporary(path_);
  fs::create_directories(path_);
}

ScratchFolder::~ScratchFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
  unregister_temporary(slot_);
}

}  // namespace lfm
