// The lfm program's subcommand registry. Each ref/cli/*.cpp file defines its subcommands
// with a static `lfm::cli::Command` object; main.cpp builds the CLI11 app from the registry.
// The CLI is thin: it parses arguments, checks them, calls the stages in ref/ and raster/ and
// prints what they return.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfm::cli {

// Exit statuses of every command (README "Exit statuses"). `lfm verify` keeps idiff's own
// (ref/compare/verify.h kVerifyExit*: 0 pass, 1 warn, 2 fail, 3 size mismatch, 4 file error,
// 5 usage error).
inline constexpr int kExitOk = 0;       // done; a check passed
inline constexpr int kExitFailure = 1;  // a check ran and failed (glcheck, check, golden --check, bench raster)
inline constexpr int kExitUsage = 2;    // unknown command or option, bad, out-of-range or contradictory values
inline constexpr int kExitError = 3;    // the work could not be done: an input unreadable or invalid,
                                        // a write failed, out of memory

// Thrown by an action for a usage error found after parsing (contradictory options, a value
// that only the stage can judge): main prints "lfm CMD: usage error: WHAT" and exits kExitUsage.
// WHAT names the option.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Command {
  // `setup` adds options to `sub` and returns the action to run once parsing succeeded;
  // the action returns the process exit status.
  using Action = std::function<int()>;
  using Setup = std::function<Action(CLI::App& sub)>;

  // `parent` is empty for a top-level subcommand, or the name of a group such as "bench".
  Command(std::string parent, std::string name, std::string description, Setup setup);
};

struct Registered {
  std::string parent, name, description;
  Command::Setup setup;
};
std::vector<Registered>& registry();

}  // namespace lfm::cli
