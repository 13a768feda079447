// The lfm program's subcommand registry. Each ref/cli/*.cpp file defines its subcommands
// with a static `lfm::cli::Command` object; main.cpp builds the CLI11 app from the registry.
// The CLI is thin: it parses arguments and calls the stages in ref/ and raster/.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace lfm::cli {

// Exit statuses shared by all subcommands (verify adds its own, documented in README).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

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

// True when stderr is a terminal: long work prints progress only then.
bool progress_enabled();

}  // namespace lfm::cli
