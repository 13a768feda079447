#include "ref/conform/conform_command.h"

#include "raster/atomic_file.h"
#include "raster/parallel.h"
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/compare/verify.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// How often a running test's process is polled: short enough that a test's time is not
// rounded up noticeably, long enough that a waiting thread costs nothing.
constexpr auto kPollInterval = std::chrono::milliseconds(5);

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A file of the run, unique to this process and call: "<target>.tmp.<pid>.<n><ext>", the
// pattern raster/atomic_file.h sweeps after a killed process, with the extension kept so that
// a program choosing its writer by the name sees ".png".
fs::path scratch_name(const fs::path& target, const std::string& ext) {
  static std::atomic<unsigned> counter{0};
  fs::path p = target;
  p += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1)) + ext;
  return p;
}

struct Spawned {
  KitResult result = KitResult::pass;
  std::string detail;
};

// Runs argv in a new process group with stdin /dev/null and stdout, stderr into the files;
// kills the group at the timeout. Throws std::runtime_error when the program cannot start.
Spawned spawn_and_wait(const std::vector<std::string>& argv, const fs::path& out_log, const fs::path& err_log,
                       double timeout_s) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&fa);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // Its own group (so that a timeout kills whatever it started), the default signal actions
  // and an empty mask (lfm's interrupt handlers and blocked signals are not the program's).
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGPIPE, SIGHUP, SIGQUIT, SIGCHLD}) sigaddset(&defaults, s);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0)
    throw std::runtime_error("--command: cannot run '" + argv[0] + "': " + std::strerror(rc) +
                             " (the template's first word is the program, looked up on PATH; no shell runs it)");
  const int slot = register_child_process(pid);  // an interrupted lfm kills it first
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  bool timed_out = false;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if (since(t0) > timeout_s) {
      ::kill(-pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(kPollInterval);
  }
  ::kill(-pid, SIGKILL);  // what it left running in its group (ESRCH when nothing: fine)
  unregister_child_process(slot);
  Spawned s;
  char buf[128];
  if (timed_out) {
    s.result = KitResult::timeout;
    std::snprintf(buf, sizeof buf, "killed after the %g s timeout", timeout_s);
    s.detail = buf;
  } else if (WIFSIGNALED(status)) {
    s.result = KitResult::crash;
    std::snprintf(buf, sizeof buf, "signal %d (%s)", WTERMSIG(status), strsignal(WTERMSIG(status)));
    s.detail = buf;
  } else if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    s.result = KitResult::crash;
    s.detail = "exit status " + std::to_string(WEXITSTATUS(status));
  }
  return s;
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

const std::vector<std::string>& command_placeholders() {
  static const std::vector<std::string> names = {"kit",    "bundle", "cameras_json", "camera_json", "out",
                                                 "width",  "height", "case",         "camera",      "test"};
  return names;
}

std::vector<std::string> split_command_template(std::string_view text) {
  std::vector<std::string> out;
  std::string cur;
  bool in_word = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) out.push_back(std::move(cur));
      cur.clear();
      in_word = false;
    } else if (c == '\'') {
      const std::size_t end = text.find('\'', i + 1);
      if (end == std::string_view::npos) throw std::invalid_argument("--command: a ' is not closed");
      cur.append(text.substr(i + 1, end - i - 1));
      i = end;
      in_word = true;
    } else if (c == '"') {
      std::size_t j = i + 1;
      for (; j < text.size() && text[j] != '"'; ++j) {
        if (text[j] == '\\' && j + 1 < text.size() && (text[j + 1] == '"' || text[j + 1] == '\\')) ++j;
        cur += text[j];
      }
      if (j >= text.size()) throw std::invalid_argument("--command: a \" is not closed");
      i = j;
      in_word = true;
    } else if (c == '\\') {
      if (i + 1 >= text.size()) throw std::invalid_argument("--command: a backslash ends the template");
      cur += text[++i];
      in_word = true;
    } else {
      cur += c;
      in_word = true;
    }
  }
  if (in_word) out.push_back(std::move(cur));
  if (out.empty()) throw std::invalid_argument("--command: empty (give the program and its arguments)");
  // Every placeholder must be known before anything runs.
  std::map<std::string, std::string> probe;
  for (const std::string& n : command_placeholders()) probe[n] = "";
  for (const std::string& a : out) substitute_placeholders(a, probe);
  return out;
}

std::string substitute_placeholders(std::string_view arg, const std::map<std::string, std::string>& values) {
  std::string s;
  for (std::size_t i = 0; i < arg.size(); ++i) {
    const char c = arg[i];
    if ((c == '{' || c == '}') && i + 1 < arg.size() && arg[i + 1] == c) {
      s += c;
      ++i;
    } else if (c == '{') {
      const std::size_t end = arg.find('}', i);
      if (end == std::string_view::npos)
        throw std::invalid_argument("--command: '{' without '}' in '" + std::string(arg) + "' (write {{ for a brace)");
      const std::string name(arg.substr(i + 1, end - i - 1));
      const auto it = values.find(name);
      if (it == values.end()) {
        std::string list;
        for (const std::string& n : command_placeholders()) list += (list.empty() ? "{" : ", {") + n + "}";
        throw std::invalid_argument("--command: unknown placeholder {" + name + "} (known: " + list + ")");
      }
      s += it->second;
      i = end;
    } else if (c == '}') {
      throw std::invalid_argument("--command: '}' without '{' in '" + std::string(arg) + "' (write }} for a brace)");
    } else {
      s += c;
    }
  }
  return s;
}

KitCommandTest run_command_test(const Kit& kit, const KitTest& t, const KitCommandOptions& o, const fs::path& actual_in) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path actual = fs::absolute(actual_in).lexically_normal();
  const fs::path kit_dir = fs::absolute(kit.dir).lexically_normal();
  // The path rule (ref/base/files.h): the test's names become files only inside these folders.
  const fs::path image = path_inside(actual, t.case_name + "/" + t.camera + ".png", "test " + t.name);
  const fs::path logs = path_inside(actual, std::string(kKitLogsDir) + "/" + t.case_name, "test " + t.name);
  fs::create_directories(image.parent_path());
  fs::create_directories(logs);
  // No image of an earlier run may stand in for this one's.
  for (fs::path old; !(old = find_actual_image(actual, t)).empty();) remove_quietly(old);

  // The test's camera alone, from the case's cameras.json.
  const fs::path cameras = path_inside(kit_dir, "cases/" + t.case_name + "/" + kKitCamerasFile, "test " + t.name);
  json camera;
  try {
    const json all = json::parse(read_file(cameras));  // kept alive for the loop
    for (const json& c : all.at("cameras"))
      if (c.at("name") == t.camera) camera = c;
  } catch (const json::exception& e) {
    throw std::runtime_error(cameras.string() + ": " + e.what());
  }
  if (camera.is_null()) throw std::runtime_error(cameras.string() + ": no camera " + t.camera);
  const fs::path camera_file = logs / (t.camera + ".camera.json");
  write_file_atomic(camera_file, lfm::json_text(camera, 1) + "\n");

  const fs::path out = scratch_name(image, ".png");
  const int out_slot = register_temporary(out);
  const std::map<std::string, std::string> values = {
      {"kit", kit_dir.string()},
      {"bundle", (kit_dir / t.bundle).string()},
      {"cameras_json", cameras.string()},
      {"camera_json", camera_file.string()},
      {"out", out.string()},
      {"width", std::to_string(t.width)},
      {"height", std::to_string(t.height)},
      {"case", t.case_name},
      {"camera", t.camera},
      {"test", t.name}};
  std::vector<std::string> argv;
  for (const std::string& a : o.argv) argv.push_back(substitute_placeholders(a, values));

  const fs::path out_log = logs / (t.camera + ".stdout"), err_log = logs / (t.camera + ".stderr");
  const fs::path out_tmp = scratch_name(out_log, ""), err_tmp = scratch_name(err_log, "");
  const int s1 = register_temporary(out_tmp), s2 = register_temporary(err_tmp);
  Spawned s;
  try {
    s = spawn_and_wait(argv, out_tmp, err_tmp, o.timeout_s);
  } catch (...) {
    for (const fs::path& p : {out, out_tmp, err_tmp}) remove_quietly(p);
    for (int slot : {out_slot, s1, s2}) unregister_temporary(slot);
    throw;
  }
  fs::rename(out_tmp, out_log);
  fs::rename(err_tmp, err_log);
  unregister_temporary(s1);
  unregister_temporary(s2);

  KitCommandTest r;
  r.name = t.name;
  r.record.result = s.result;
  r.record.detail = s.detail;
  if (s.result == KitResult::pass && !fs::is_regular_file(out)) {
    r.record.result = KitResult::crash;
    r.record.detail = "exit status 0 but no image written to {out}";
  }
  if (r.record.result == KitResult::pass) {
    // The image is check's to judge; only its size is the run's business (a wrong size is a
    // Fail of its own, the image kept so that the report shows it).
    try {
      const ImageU8 img = load_image8(out.string());
      if (img.width != t.width || img.height != t.height) {
        r.record.result = KitResult::fail;
        r.record.detail = "wrote a " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                          " image, the test is " + std::to_string(t.width) + "x" + std::to_string(t.height);
      }
    } catch (const std::exception& e) {
      r.record.result = KitResult::fail;
      r.record.detail = std::string("wrote an image lfm cannot read: ") + e.what();
    }
    fs::rename(out, image);
  }
  remove_quietly(out);
  unregister_temporary(out_slot);
  r.record.seconds = since(t0);
  return r;
}

KitCommandRun run_kit_command(const Kit& kit, const KitCommandOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path actual = o.actual.empty() ? kit.dir / kKitActualDir : o.actual;
  std::vector<const KitTest*> tests;
  const std::vector<const KitTest*> selected = select_tests(kit, o.cases);
  for (std::size_t k = 0; k < selected.size(); ++k)
    if (o.shard.holds(k)) tests.push_back(selected[k]);
  KitCommandRun run;
  run.tests.resize(tests.size());
  std::mutex print;
  parallel_for(static_cast<int>(tests.size()), std::max(1, o.jobs), [&](int i) {
    run.tests[i] = run_command_test(kit, *tests[i], o, actual);
    if (o.progress) {
      std::lock_guard<std::mutex> lock(print);
      std::fprintf(stderr, "conform run: %s %s%s%s (%.1f s)\n", run.tests[i].name.c_str(),
                   result_name(run.tests[i].record.result), run.tests[i].record.detail.empty() ? "" : ": ",
                   run.tests[i].record.detail.c_str(), run.tests[i].record.seconds);
    }
  });
  std::map<std::string, KitRunRecord> records;
  for (const KitCommandTest& t : run.tests) records[t.name] = t.record;
  write_file_atomic(actual / kKitRunFile, run_records_text(actual, records));
  run.seconds = since(t0);
  return run;
}

std::function<bool(const KitTest&)> command_rerun(const Kit& kit, const fs::path& actual, const KitCheckOptions& base,
                                                  int times) {
  const fs::path f = actual / kKitImplementationFile;
  json j;
  try {
    j = json::parse(read_file(f));
  } catch (const std::exception& e) {
    throw std::runtime_error(f.string() + ": cannot read the run report (" + e.what() +
                             "): --rerun-failures reruns what lfm conform run --driver command ran");
  }
  if (!j.is_object() || j.value("driver", "") != "command" || !j.contains("command_argv") ||
      !j["command_argv"].is_array() || j["command_argv"].empty())
    throw std::runtime_error(f.string() + ": not a run of --driver command: --rerun-failures reruns only a command's tests");
  KitCommandOptions o;
  for (const json& a : j["command_argv"]) o.argv.push_back(a.get<std::string>());
  o.timeout_s = j.value("timeout_s", kDefaultTestTimeoutS);
  return [&kit, o, base, times](const KitTest& t) {
    for (int i = 0; i < times; ++i) {
      ScratchFolder scratch("lfm-conform-rerun");
      run_command_test(kit, t, o, scratch.path());
      KitCheckOptions c = base;
      c.actual = scratch.path();
      c.cases = t.name;
      c.reports = false;
      c.baseline = {};
      c.flakes = {};
      c.rerun = {};
      c.shard = {};
      const KitCheckReport r = check_kit(kit, c);
      if (!r.results.empty() && !result_fails(r.results.front().raw)) return true;
    }
    return false;
  };
}

}  // namespace lfm
