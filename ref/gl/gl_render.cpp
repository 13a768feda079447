// The client side of GlSession: starts the worker process with posix_spawn (safe in a
// multithreaded parent, unlike a bare fork that goes on to run GL), sends draw lists, and
// receives images. The GL itself lives in worker/.
#include "ref/gl/gl_render.h"

#include "ref/gl/gl_wire.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>

extern char** environ;

#ifndef LFM_GL_WORKER_PATH
#define LFM_GL_WORKER_PATH "lfm_gl_worker"
#endif

namespace lfm::gl {

namespace {

constexpr const char* kWorkerName = "lfm_gl_worker";

bool is_executable(const std::string& path) { return ::access(path.c_str(), X_OK) == 0; }

// LFM_GL_WORKER overrides; else the worker beside the running program (an installed lfm);
// else the one this build made.
std::string worker_path() {
  if (const char* env = std::getenv("LFM_GL_WORKER"); env && *env) return env;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::string beside = (self.parent_path() / kWorkerName).string();
    if (is_executable(beside)) return beside;
  }
  return LFM_GL_WORKER_PATH;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

}  // namespace

Driver driver_by_name(std::string_view name) {
  if (name == "llvmpipe") return Driver::llvmpipe;
  if (name == "softpipe") return Driver::softpipe;
  if (name == "egl") return Driver::egl;
  throw std::invalid_argument("unknown GL driver '" + std::string(name) +
                              "': use llvmpipe, softpipe or egl");
}

std::string_view driver_name(Driver d) {
  switch (d) {
    case Driver::llvmpipe: return "llvmpipe";
    case Driver::softpipe: return "softpipe";
    case Driver::egl: return "egl";
  }
  return "?";
}

GlSession::GlSession(Driver driver) : driver_(driver) {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  // dup2 onto stdin must change the descriptor (that is what clears close-on-exec).
  if (fds[1] <= STDERR_FILENO) {
    const int moved = ::fcntl(fds[1], F_DUPFD_CLOEXEC, STDERR_FILENO + 1);
    ::close(fds[1]);
    fds[1] = moved;
  }

  const std::string path = worker_path();
  std::vector<std::string> args{path};
  if (driver == Driver::egl) {
    args.emplace_back("egl");
  } else {
    args.emplace_back("osmesa");
    args.emplace_back(driver_name(driver));
  }
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e)
    if (driver == Driver::egl || std::strncmp(*e, "GALLIUM_DRIVER=", 15) != 0) env.emplace_back(*e);
  if (driver != Driver::egl) env.push_back("GALLIUM_DRIVER=" + std::string(driver_name(driver)));
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  // The worker talks on its stdin (a bidirectional socket); its stdout goes to our stderr so
  // that nothing it or Mesa prints can corrupt a --json report on our stdout.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, path.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    throw std::runtime_error("cannot start the GL worker '" + path + "': " + std::strerror(rc) +
                             " (build the lfm_gl_worker target, or set LFM_GL_WORKER)");
  }
  socket_ = fds[0];
  pid_ = pid;

  wire::MessageType type{};
  std::vector<std::uint8_t> payload;
  bool got = false;
  try {
    got = wire::receive_message(socket_, type, payload);
  } catch (...) {
    close();
    throw;
  }
  if (!got || (type != wire::MessageType::hello && type != wire::MessageType::error)) {
    int status = 0;
    ::close(socket_);
    socket_ = -1;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    throw std::runtime_error("GL worker '" + path + "' for " + std::string(driver_name(driver)) +
                             " ended before creating a context (" + describe_status(status) + ")");
  }
  wire::Reader r(payload);
  if (type == wire::MessageType::error) {
    const std::string message = r.get_string();
    close();
    throw std::runtime_error(std::string(driver_name(driver)) + ": " + message);
  }
  renderer_ = r.get_string();
  version_ = r.get_string();
  platform_ = r.get_string();
  s3tc_ = r.get<std::uint8_t>() != 0;
}

GlSession::~GlSession() { close(); }

GlSession::GlSession(GlSession&& other) noexcept
    : driver_(other.driver_),
      socket_(std::exchange(other.socket_, -1)),
      pid_(std::exchange(other.pid_, -1)),
      renderer_(std::move(other.renderer_)),
      version_(std::move(other.version_)),
      platform_(std::move(other.platform_)),
      s3tc_(other.s3tc_) {}

GlSession& GlSession::operator=(GlSession&& other) noexcept {
  if (this != &other) {
    close();
    driver_ = other.driver_;
    socket_ = std::exchange(other.socket_, -1);
    pid_ = std::exchange(other.pid_, -1);
    renderer_ = std::move(other.renderer_);
    version_ = std::move(other.version_);
    platform_ = std::move(other.platform_);
    s3tc_ = other.s3tc_;
  }
  return *this;
}

void GlSession::close() {
  // End of stream tells the worker to destroy its context and exit.
  if (socket_ >= 0) ::close(socket_);
  socket_ = -1;
  if (pid_ > 0) {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
}

namespace {

// One request/answer exchange; turns a dead worker or an error answer into an exception.
std::vector<std::uint8_t> exchange(int socket, Driver driver, wire::MessageType request,
                                   const wire::Writer& w, wire::MessageType expected) {
  const std::string who = "GL worker (" + std::string(driver_name(driver)) + ")";
  if (socket < 0) throw std::runtime_error(who + " is not running");
  if (!wire::send_message(socket, request, w.bytes()))
    throw std::runtime_error(who + " is gone (it may have crashed on the previous list)");
  wire::MessageType type{};
  std::vector<std::uint8_t> payload;
  if (!wire::receive_message(socket, type, payload))
    throw std::runtime_error(who + " ended while rendering (crash in the driver?)");
  if (type == wire::MessageType::error) {
    wire::Reader r(payload);
    throw std::runtime_error(who + ": " + r.get_string());
  }
  if (type != expected) throw std::runtime_error(who + " answered with an unexpected message");
  return payload;
}

void check_valid(const raster::DrawList& list) {
  if (std::string e = raster::validate(list); !e.empty()) throw std::invalid_argument(e);
}

}  // namespace

GlImage GlSession::render(const raster::DrawList& list) { return render(list, GlVariant{}); }

GlImage GlSession::render(const raster::DrawList& list, const GlVariant& variant) {
  check_valid(list);
  wire::Writer w;
  const bool plain = variant.flags() == 0;
  if (!plain) w.put<std::uint32_t>(variant.flags());
  wire::put_draw_list(w, list);
  const auto payload = exchange(socket_, driver_,
                                plain ? wire::MessageType::render : wire::MessageType::render_variant,
                                w, wire::MessageType::image);
  wire::Reader r(payload);
  GlImage image;
  image.width = r.get<std::int32_t>();
  image.height = r.get<std::int32_t>();
  image.color = r.get_vector<std::uint8_t>();
  image.writes = r.get_vector<std::uint8_t>();
  image.renderer = renderer_;
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  if (image.width != list.width || image.height != list.height || image.color.size() != n * 4 ||
      image.writes.size() != n)
    throw std::runtime_error("GL worker returned an image of the wrong size");
  return image;
}

std::vector<double> GlSession::time_frames(const raster::DrawList& list, int frames) {
  check_valid(list);
  if (frames < 1) throw std::invalid_argument("time_frames: frames must be at least 1");
  wire::Writer w;
  w.put<std::int32_t>(frames);
  wire::put_draw_list(w, list);
  const auto payload =
      exchange(socket_, driver_, wire::MessageType::time, w, wire::MessageType::times);
  wire::Reader r(payload);
  return r.get_vector<double>();
}

}  // namespace lfm::gl
