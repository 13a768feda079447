// `lfm conform run --driver command`: any renderer, run once per test from a command template,
// so that a GPU team's own program (their viewer, their test harness) is checked by the kit
// without glue. The template is split into an argument vector once, by these rules (a subset
// of the POSIX shell's word splitting, with nothing a shell would expand):
//   - blanks (space, tab, newline) separate arguments;
//   - '...' keeps everything up to the next ' literally;
//   - "..." keeps everything up to the next unescaped ", where \" and \\ stand for " and \;
//   - outside quotes a backslash makes the next character literal;
//   - $, `, *, ?, |, >, <, ;, & and ~ are ordinary characters: there are no variables, globs,
//     pipes or redirections, and no shell is ever run (the program is started with
//     posix_spawnp, found on PATH like execvp does).
// Then, in every argument, placeholders are replaced per test (several may share an argument,
// "{{" and "}}" stand for "{" and "}"; an unknown name is a usage error):
//   {kit}           the kit folder (absolute)
//   {bundle}        the test's bundle folder (absolute): KIT/cases/CASE/bundle
//   {cameras_json}  the case's KIT/cases/CASE/cameras.json (every camera of the case)
//   {camera_json}   a file holding this test's camera alone: the object of cameras.json (pinhole,
//                   position, axes, fields of view, viewport, near/far, GL matrices; KIT/README.md)
//   {out}           the PNG file the program must write (absolute; ends in .png)
//   {width} {height} the image's size in pixels
//   {case} {camera} {test}   CASE, CAMERA and CASE/CAMERA
// Each test's process runs in a process group of its own, stdin /dev/null, stdout and stderr
// into ACTUAL/logs/CASE/CAMERA.stdout and .stderr; --jobs of them at a time; one that runs past
// --timeout has its whole group killed (SIGKILL). Its result: Timeout; Crash for a signal, a
// non-zero exit or no image written; Fail for an image of the wrong size (kept, so that check
// shows it); else the image becomes ACTUAL/CASE/CAMERA.png for check to judge. Every test
// runs whatever the others did. The results go to ACTUAL/run.json (per test: result, detail,
// seconds), which `lfm conform check` reads for Crash and Timeout.
#pragma once

#include "ref/conform/conform_check.h"
#include "ref/conform/conform_expect.h"
#include "ref/conform/conform_kit.h"

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

inline constexpr double kDefaultTestTimeoutS = 60;      // deqp-runner's default per-test timeout
inline constexpr double kMaxTestTimeoutS = 86400;

// The template split into arguments by the rules above; throws std::invalid_argument for an
// unterminated quote, a trailing backslash, an empty template or an unknown placeholder.
std::vector<std::string> split_command_template(std::string_view text);
// The placeholder names, in the order the header lists them.
const std::vector<std::string>& command_placeholders();
// One argument with its placeholders replaced; throws std::invalid_argument naming an unknown
// placeholder or an unmatched brace.
std::string substitute_placeholders(std::string_view arg, const std::map<std::string, std::string>& values);

struct KitCommandOptions {
  std::vector<std::string> argv;         // split_command_template's
  std::filesystem::path actual;          // empty: KIT/actual
  std::string cases;                     // select_tests filter
  KitShard shard;                        // the tests of this shard only
  int jobs = 1;                          // tests at a time
  double timeout_s = kDefaultTestTimeoutS;
  bool progress = false;                 // one line per test on stderr
};

struct KitCommandTest {
  std::string name;
  KitRunRecord record;
};

struct KitCommandRun {
  std::vector<KitCommandTest> tests;     // kit order
  double seconds = 0;
};

// Runs the selected tests of the shard (see the header). Throws std::runtime_error when the
// program cannot be started at all (not found, not executable): that is no test's result.
KitCommandRun run_kit_command(const Kit& kit, const KitCommandOptions& options);

// One test rendered by the command into `actual` (its image, logs and camera file there).
KitCommandTest run_command_test(const Kit& kit, const KitTest& test, const KitCommandOptions& options,
                                const std::filesystem::path& actual);

// conform check's --rerun-failures: reruns a test `times` times with the command the run of
// `actual` recorded in ACTUAL/implementation.json, each into a scratch folder, and says whether
// any rerun passed `check`'s rule (base's profile and precision). Throws std::runtime_error when
// the actual folder was not written by --driver command.
std::function<bool(const KitTest&)> command_rerun(const Kit& kit, const std::filesystem::path& actual,
                                                  const KitCheckOptions& base, int times);

}  // namespace lfm
