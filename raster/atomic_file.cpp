#include "raster/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace lfm {

namespace {

// The interrupt handler may only call async-signal-safe functions, so the registry is a fixed
// table of NUL-terminated paths with an atomic state per slot (no locks, no allocation).
constexpr int kRegistrySlots = 256;
constexpr std::size_t kRegistryPathBytes = 4096;  // PATH_MAX on Linux
enum SlotState : int { kSlotFree = 0, kSlotWriting = 1, kSlotLive = 2 };
std::array<std::atomic<int>, kRegistrySlots> g_slot_state{};
char g_slot_path[kRegistrySlots][kRegistryPathBytes];

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (int i = 0; i < kRegistrySlots; ++i)
    if (g_slot_state[i].load() == kSlotLive) ::unlink(g_slot_path[i]);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

int register_temporary(const std::filesystem::path& path) {
  const std::string s = path.string();
  if (s.size() + 1 > kRegistryPathBytes) return -1;
  for (int i = 0; i < kRegistrySlots; ++i) {
    int expected = kSlotFree;
    if (g_slot_state[i].compare_exchange_strong(expected, kSlotWriting)) {
      std::memcpy(g_slot_path[i], s.c_str(), s.size() + 1);
      g_slot_state[i].store(kSlotLive);
      return i;
    }
  }
  return -1;
}

void unregister_temporary(int slot) {
  if (slot >= 0 && slot < kRegistrySlots) g_slot_state[slot].store(kSlotFree);
}

void install_interrupt_cleanup() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  std::signal(SIGINT, remove_temporaries_and_reraise);
  std::signal(SIGTERM, remove_temporaries_and_reraise);
}

std::filesystem::path temporary_path_for(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = target;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  return tmp;
}

void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& target) {
  std::error_code ec;
  std::filesystem::rename(temporary, target, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw std::runtime_error("cannot write " + target.string() + ": rename failed: " + ec.message());
  }
}

namespace {

// Temporaries that an earlier run left beside `target` when it was killed (a folder's
// temporary cannot be removed from a signal handler: only unlink(2) is async-signal-safe).
// "<target>.tmp.<pid>.<n>" whose process no longer exists is stale and removed.
void remove_stale_temporaries(const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp.";
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const std::size_t dot = rest.find('.');
    if (dot == std::string::npos || dot == 0) continue;
    pid_t pid = 0;
    for (std::size_t i = 0; i < dot; ++i) {
      if (rest[i] < '0' || rest[i] > '9') { pid = -1; break; }
      pid = pid * 10 + (rest[i] - '0');
    }
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // still running (or not ours to judge)
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

}  // namespace

Temporary::Temporary(std::filesystem::path target)
    : target_(std::move(target)), path_(temporary_path_for(target_)), slot_(register_temporary(path_)) {}

Temporary::~Temporary() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  unregister_temporary(slot_);
}

void Temporary::commit() {
  namespace fs = std::filesystem;
  std::error_code ec;
  // Only folders can outlive a killed run (files are unlinked by the interrupt handler), and a
  // folder is committed rarely: scanning the parent on every file write would cost a directory
  // listing per file in folders of thousands (resample --keep-intermediate).
  if (fs::is_directory(path_)) remove_stale_temporaries(target_);
  if (fs::is_directory(path_) && fs::is_directory(target_)) {
    // A folder replaces a folder: the old one steps aside and comes back if the swap fails.
    const fs::path old = temporary_path_for(target_);
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error("cannot replace " + target_.string() + ": " + ec.message());
    fs::rename(path_, target_, ec);
    if (ec) {
      std::error_code ignored;
      fs::rename(old, target_, ignored);
      throw std::runtime_error("cannot replace " + target_.string() + ": " + ec.message());
    }
    committed_ = true;
    fs::remove_all(old, ec);
    return;
  }
  commit_temporary(path_, target_);
  committed_ = true;
}

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  Temporary tmp(path);
  {
    std::ofstream out(tmp.path(), std::ios::binary | std::ios::trunc);
    if (!out)
      throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno) +
                               " (does the folder exist and is it writable?)");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + path.string() + ": write failed (disk full?)");
  }
  tmp.commit();
}

}  // namespace lfm
