#include "raster/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace lfm {

namespace fs = std::filesystem;

namespace {

// The interrupt handler may only call async-signal-safe functions, so the registry is a fixed
// table of NUL-terminated paths with an atomic state per slot (no locks, no allocation).
constexpr int kRegistrySlots = 256;
constexpr std::size_t kRegistryPathBytes = 4096;  // PATH_MAX on Linux
enum SlotState : int { kSlotFree = 0, kSlotWriting = 1, kSlotLive = 2 };
std::array<std::atomic<int>, kRegistrySlots> g_slot_state{};
char g_slot_path[kRegistrySlots][kRegistryPathBytes];

constexpr int kChildSlots = 64;
std::array<std::atomic<pid_t>, kChildSlots> g_children{};

// Set by the interrupt handler before it removes anything: a thread that registers a temporary
// afterwards waits for the process to end instead of creating it.
std::atomic<bool> g_dying{false};
// Other threads keep running while the handler works, and one that registered its temporary
// just before the signal may create the file after the handler's first pass (seen at a load
// of 12 on two cores: a thread descheduled between registering and opening). The handler
// therefore passes over the registry again every kInterruptRescanNs for kInterruptRescans
// passes (200 ms in all, which an interrupt may take) before the process ends.
constexpr long kInterruptRescanNs = 2'000'000;
constexpr int kInterruptRescans = 100;

// getdents64's record (linux/dirent.h, which glibc does not expose as a type).
struct Dirent64 {
  std::uint64_t ino;
  std::int64_t off;
  unsigned short reclen;
  unsigned char type;
  char name[1];
};

bool dot_or_dotdot(const char* n) { return n[0] == '.' && (n[1] == 0 || (n[1] == '.' && n[2] == 0)); }

// Removes `name` under the folder `dir_fd` and, if it is a folder, everything in it, with
// system calls only (no allocation, no opendir: async-signal-safe). Symbolic links are removed,
// never followed. Depth-limited so that the stack stays small (lfm's folders are shallow).
void remove_tree_signal_safe(int dir_fd, const char* name, int depth) {
  if (::unlinkat(dir_fd, name, 0) == 0 || errno == ENOENT) return;
  if (errno != EISDIR && errno != EPERM) return;
  if (depth > 24) return;
  const int fd = ::openat(dir_fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buf[2048];
  // Removing entries while reading the folder may make getdents skip some: read it again from
  // the start until a pass finds nothing.
  for (int pass = 0; pass < 8; ++pass) {
    bool any = false;
    ::lseek(fd, 0, SEEK_SET);
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
      if (n <= 0) break;
      for (long off = 0; off < n;) {
        const Dirent64* d = reinterpret_cast<const Dirent64*>(buf + off);
        off += d->reclen;
        if (dot_or_dotdot(d->name)) continue;
        any = true;
        remove_tree_signal_safe(fd, d->name, depth + 1);
      }
    }
    if (!any) break;
  }
  ::close(fd);
  ::unlinkat(dir_fd, name, AT_REMOVEDIR);
}

void remove_live_temporaries() {
  for (int i = 0; i < kRegistrySlots; ++i)
    if (g_slot_state[i].load() == kSlotLive) remove_tree_signal_safe(AT_FDCWD, g_slot_path[i], 0);
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  const int saved = errno;
  g_dying.store(true);
  for (int i = 0; i < kChildSlots; ++i) {
    const pid_t pid = g_children[i].load();
    if (pid <= 0) continue;
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
  }
  remove_live_temporaries();
  for (int pass = 0; pass < kInterruptRescans; ++pass) {
    const timespec pause_ns{0, kInterruptRescanNs};
    ::nanosleep(&pause_ns, nullptr);  // async-signal-safe
    remove_live_temporaries();
  }
  errno = saved;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

int register_temporary(const std::filesystem::path& path_in) {
  // The interrupt handler is at work on another thread: create nothing more, end with it.
  while (g_dying.load()) ::pause();
  std::error_code ec;
  // Absolute, so that the handler removes the right path whatever the current folder.
  const fs::path abs = fs::absolute(path_in, ec);
  const std::string s = (ec ? path_in : abs).string();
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

int register_child_process(pid_t pid) {
  for (int i = 0; i < kChildSlots; ++i) {
    pid_t expected = 0;
    if (g_children[i].compare_exchange_strong(expected, pid)) return i;
  }
  return -1;
}

void unregister_child_process(int slot) {
  if (slot >= 0 && slot < kChildSlots) g_children[slot].store(0);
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

// ---- the output rule ---------------------------------------------------------------------

namespace {

// `dir` without a trailing separator ("out/" -> "out"), so that the temporary and the lock sit
// beside it rather than in it.
fs::path folder_path(const fs::path& dir) {
  fs::path d = dir.lexically_normal();
  if (!d.has_filename() && d.has_parent_path() && d.parent_path() != d) d = d.parent_path();
  return d;
}

std::string marker_problem(const fs::path& dir, const std::string& kind) {
  std::ifstream in(dir / kOutputMarkerFile);
  std::string first;
  if (!in || !std::getline(in, first))
    return "it is not empty and has no " + std::string(kOutputMarkerFile) + " (the mark of a folder lfm wrote)";
  if (first != kind)
    return "its " + std::string(kOutputMarkerFile) + " says it is " + first + ", not " + kind;
  return "";
}

}  // namespace

std::string output_folder_problem(const fs::path& dir_in, const OutputFolderRule& rule) {
  const fs::path dir = folder_path(dir_in);
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return "";
  if (!fs::is_directory(st)) return dir.string() + " exists and is not a folder";
  const fs::path here = fs::weakly_canonical(fs::current_path(ec), ec);
  const fs::path target = fs::weakly_canonical(dir, ec);
  if (std::mismatch(target.begin(), target.end(), here.begin(), here.end()).first == target.end())
    return dir.string() + " is the current folder or holds it";
  if (fs::is_empty(dir, ec) && !ec) return "";
  std::string why;
  if (rule.uses_marker()) {
    why = marker_problem(dir, rule.kind);
    if (why.empty()) return "";
    if (rule.why_not_ours) {
      const std::string content = rule.why_not_ours(dir);
      if (content.empty()) return "";
      // Without a marker, what the content shows says more (the user's file it holds).
      if (!fs::exists(dir / kOutputMarkerFile)) why = content + ", and no " + kOutputMarkerFile;
    }
  } else {
    why = rule.why_not_ours(dir);
    if (why.empty()) return "";
  }
  return dir.string() + " is not " + rule.kind + " (" + why + ")";
}

namespace {

void refuse_if(const std::string& why) {
  if (!why.empty())
    throw std::runtime_error(why + ": lfm replaces an output folder whole and removes only a folder "
                             "it wrote, so this one is left alone; give a new or empty folder, or "
                             "move its files away");
}

}  // namespace

void check_output_folder(const fs::path& dir, const OutputFolderRule& rule, bool lock) {
  refuse_if(output_folder_problem(dir, rule));
  if (lock) lock_output_folder(dir);
}

// ---- locks -------------------------------------------------------------------------------

namespace {

struct HeldLock {
  std::string key;   // the folder, absolute and normal
  std::string file;  // "<key>.tmp.lock"
  int fd = -1;
  int users = 0;     // Temporary objects using it; 0 with until_exit: held by the process
  bool until_exit = false;
  int slot = -1;     // its interrupt registration
  pid_t owner = 0;   // a forked child that exits does not release its parent's lock
};

std::mutex g_lock_mutex;
std::vector<HeldLock>& held_locks() {
  static std::vector<HeldLock>* locks = new std::vector<HeldLock>;  // outlives atexit handlers
  return *locks;
}

bool same_file(int fd, const std::string& path) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

void drop(HeldLock& l) {
  if (l.owner != ::getpid()) return;
  // Unlinked only while it is still ours: a later run may have made a new one at the name.
  if (same_file(l.fd, l.file)) ::unlink(l.file.c_str());
  ::close(l.fd);
  unregister_temporary(l.slot);
}

void release_all_at_exit() {
  std::lock_guard<std::mutex> g(g_lock_mutex);
  for (HeldLock& l : held_locks()) drop(l);
  held_locks().clear();
}

std::string lock_key(const fs::path& dir) {
  std::error_code ec;
  const fs::path abs = fs::absolute(folder_path(dir), ec);
  return folder_path(fs::weakly_canonical(abs, ec)).string();
}

// Takes (or reuses) the lock of `dir`; returns its key, "" when none was taken.
std::string acquire(const fs::path& dir, bool until_exit) {
  const std::string key = lock_key(dir);
  if (key.empty() || !fs::is_directory(fs::path(key).parent_path())) return "";
  std::lock_guard<std::mutex> g(g_lock_mutex);
  static const bool registered = (std::atexit(release_all_at_exit), true);
  (void)registered;
  for (HeldLock& l : held_locks())
    if (l.key == key) {
      if (until_exit) l.until_exit = true;
      else ++l.users;
      return key;
    }
  const std::string file = key + ".tmp.lock";
  for (int attempt = 0; attempt < 16; ++attempt) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw std::runtime_error("cannot lock " + dir.string() + ": cannot create " + file + ": " +
                               std::strerror(errno) + " (is the folder above it writable?)");
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char pid[32] = {0};
      const ssize_t n = ::pread(fd, pid, sizeof pid - 1, 0);
      ::close(fd);
      std::string who = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string();
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      if (err == EWOULDBLOCK)
        throw std::runtime_error(dir.string() + " is being written by another lfm run (process " +
                                 (who.empty() ? std::string("unknown") : who) + ", lock " + file +
                                 "): wait for it to end, or give another folder");
      throw std::runtime_error("cannot lock " + file + ": " + std::strerror(err));
    }
    // The previous holder may have unlinked the file between our open and our flock: then the
    // lock is on a name nobody else sees, and we take a fresh one.
    if (!same_file(fd, file)) {
      ::close(fd);
      continue;
    }
    const std::string text = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) < 0) {
      // The pid is for the message only; the lock holds without it.
    }
    HeldLock l;
    l.key = key;
    l.file = file;
    l.fd = fd;
    l.users = until_exit ? 0 : 1;
    l.until_exit = until_exit;
    l.slot = register_temporary(file);
    l.owner = ::getpid();
    held_locks().push_back(std::move(l));
    return key;
  }
  throw std::runtime_error("cannot lock " + dir.string() + ": " + file + " keeps changing");
}

void release(const std::string& key) {
  if (key.empty()) return;
  std::lock_guard<std::mutex> g(g_lock_mutex);
  auto& locks = held_locks();
  for (std::size_t i = 0; i < locks.size(); ++i)
    if (locks[i].key == key) {
      if (locks[i].users > 0) --locks[i].users;
      if (locks[i].users == 0 && !locks[i].until_exit) {
        drop(locks[i]);
        locks.erase(locks.begin() + static_cast<std::ptrdiff_t>(i));
      }
      return;
    }
}

// Temporaries that an earlier run left beside `target` when it was killed (SIGKILL, or a
// folder the interrupt handler could not finish). "<target>.tmp.<pid>.<n>" whose process no
// longer exists is stale and removed.
void remove_stale_temporaries(const std::filesystem::path& target) {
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

void lock_output_folder(const fs::path& dir) { acquire(dir, true); }

Temporary::Temporary(std::filesystem::path target)
    : target_(std::move(target)), path_(temporary_path_for(target_)), slot_(register_temporary(path_)) {}

Temporary::Temporary(std::filesystem::path target, OutputFolderRule rule)
    : target_(folder_path(target)), folder_(true), rule_(std::move(rule)) {
  refuse_if(output_folder_problem(target_, rule_));
  if (target_.has_parent_path()) fs::create_directories(target_.parent_path());
  lock_ = acquire(target_, false);
  // Checked again under the lock: another run may have written the folder meanwhile.
  try {
    refuse_if(output_folder_problem(target_, rule_));
    path_ = temporary_path_for(target_);
    slot_ = register_temporary(path_);
    fs::create_directories(path_);
    if (rule_.uses_marker())
      write_file_atomic(path_ / kOutputMarkerFile,
                        rule_.kind + "\nThis folder was written by lfm. The next run of the same command into it "
                                     "replaces it whole; lfm replaces no non-empty folder without this file.\n");
  } catch (...) {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
    unregister_temporary(slot_);
    release(lock_);
    throw;
  }
}

Temporary::~Temporary() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  unregister_temporary(slot_);
  release(lock_);
}

void Temporary::commit() {
  std::error_code ec;
  // Only folders can outlive a killed run (files are unlinked by the interrupt handler), and a
  // folder is committed rarely: scanning the parent on every file write would cost a directory
  // listing per file in folders of thousands (resample --keep-intermediate).
  const bool new_folder = fs::is_directory(path_);
  if (new_folder) remove_stale_temporaries(target_);
  if (new_folder && fs::is_directory(target_)) {
    // The one place an old folder is removed: only under the output rule.
    if (!folder_) {
      if (!fs::is_empty(target_, ec))
        throw std::runtime_error("cannot replace " + target_.string() + ": it is not empty and no output "
                                 "rule says lfm wrote it (a folder is replaced through Temporary(target, rule))");
    } else {
      refuse_if(output_folder_problem(target_, rule_));
    }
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
