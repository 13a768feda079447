// The lfm program's subcommand registry. Each ref/cli/*.cpp file defines its subcommands
// with a static `lfm::cli::Command` object; main.cpp builds the CLI11 app from the registry.
// The CLI is thin: it parses arguments, checks them, calls the stages in ref/ and raster/ and
// prints what they return.
#pragma once

#include "ref/base/exit_status.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfm::cli {

// Exit statuses of every command, verify and conform included (ref/base/exit_status.h defines
// them, below the layers that write them into their reports; ref/cli/README.md "Exit
// statuses"): 0 done or passed (warnings printed), 1 a check failed, 2 usage error, 3 error.
using lfm::kExitOk;
using lfm::kExitFailure;
using lfm::kExitUsage;
using lfm::kExitError;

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
