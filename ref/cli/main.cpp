// lfm: one program, many subcommands (pbrt's cmd/ pattern). See ref/cli/README.md for each command
// and "Exit statuses" for what the program returns: every error is a message on stderr that names
// the command and the option or file, never a CLI11 code.
#include "raster/atomic_file.h"
#include "ref/base/eigen_blocking.h"
#include "ref/base/version.h"
#include "ref/cli/command.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <new>
#include <set>
#include <string>
#include <vector>

namespace lfm::cli {

namespace {

bool is_help(const std::string& a) { return a == "--help" || a == "-h" || a == "--help-all"; }

int usage(const std::string& command, const std::string& what) {
  std::fprintf(stderr, "lfm%s%s: usage error: %s\nRun lfm%s%s --help for the options.\n",
               command.empty() ? "" : " ", command.c_str(), what.c_str(),
               command.empty() ? "" : " ", command.c_str());
  return kExitUsage;
}

// The command named on the command line, checked before CLI11 sees it (CLI11 reports an
// unknown command as "A subcommand is required"): "" for a top-level --help or --version;
// otherwise "NAME" or "GROUP NAME". On an error, `status` is set and the message printed.
std::string command_of(int argc, char** argv, const std::vector<Registered>& commands, int& status) {
  std::set<std::string> top, groups;
  std::map<std::string, std::set<std::string>> members;
  for (const Registered& c : commands) {
    if (c.parent.empty()) {
      top.insert(c.name);
    } else {
      groups.insert(c.parent);
      members[c.parent].insert(c.name);
    }
  }
  status = -1;
  if (argc < 2) {
    std::fprintf(stderr, "lfm: usage error: no command given; run lfm --help for the list of commands\n");
    status = kExitUsage;
    return {};
  }
  const std::string first = argv[1];
  if (is_help(first) || first == "--version") return {};
  if (first.rfind("-", 0) == 0) {
    std::fprintf(stderr, "lfm: usage error: unknown option '%s' (a command comes first); run lfm --help\n",
                 first.c_str());
    status = kExitUsage;
    return {};
  }
  if (top.count(first)) return first;
  if (!groups.count(first)) {
    std::fprintf(stderr, "lfm: usage error: unknown command '%s'; run lfm --help\n", first.c_str());
    status = kExitUsage;
    return {};
  }
  std::string names;
  for (const std::string& m : members[first]) names += (names.empty() ? "" : ", ") + m;
  if (argc < 3) {
    std::fprintf(stderr, "lfm %s: usage error: which one? (%s); run lfm %s --help\n", first.c_str(),
                 names.c_str(), first.c_str());
    status = kExitUsage;
    return {};
  }
  const std::string second = argv[2];
  if (is_help(second)) return first;
  if (second.rfind("-", 0) == 0) {
    std::fprintf(stderr, "lfm %s: usage error: unknown option '%s' (a command of lfm %s comes first: %s); "
                 "run lfm %s --help\n", first.c_str(), second.c_str(), first.c_str(), names.c_str(), first.c_str());
    status = kExitUsage;
    return {};
  }
  if (!members[first].count(second)) {
    std::fprintf(stderr, "lfm: usage error: unknown command '%s %s' (lfm %s has: %s); run lfm %s --help\n",
                 first.c_str(), second.c_str(), first.c_str(), names.c_str(), first.c_str());
    status = kExitUsage;
    return {};
  }
  return first + " " + second;
}

}  // namespace

}  // namespace lfm::cli

int main(int argc, char** argv) {
  using namespace lfm::cli;
  // SIGINT and SIGTERM remove the temporaries of files being written (raster/atomic_file.h).
  lfm::install_interrupt_cleanup();
  // Every Eigen product in one summation order, whatever this machine's caches
  // (ref/base/eigen_blocking.h).
  lfm::pin_eigen_blocking();
  CLI::App app{"lfm: reference implementation of Light Field Mapping and an exact "
               "multi-pass rasterizer. Exit status, every command: 0 done or every check passed "
               "(warnings are printed), 1 a check failed, 2 usage error, 3 error."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("lfm ") + lfm::kLfmVersion);

  // Registration order depends on static initialization order across files: sort by name so
  // --help is stable.
  auto commands = registry();
  std::sort(commands.begin(), commands.end(), [](const Registered& a, const Registered& b) {
    return a.parent != b.parent ? a.parent < b.parent : a.name < b.name;
  });
  std::map<std::string, CLI::App*> groups;
  std::vector<std::pair<CLI::App*, Command::Action>> actions;
  actions.reserve(commands.size());
  for (const Registered& c : commands) {
    CLI::App* parent = &app;
    if (!c.parent.empty()) {
      auto it = groups.find(c.parent);
      if (it == groups.end()) {
        CLI::App* g = app.add_subcommand(c.parent, c.parent + " subcommands");
        g->require_subcommand(1);
        it = groups.emplace(c.parent, g).first;
      }
      parent = it->second;
    }
    CLI::App* sub = parent->add_subcommand(c.name, c.description);
    actions.emplace_back(sub, c.setup(*sub));
  }
  int status = -1;
  const std::string command = command_of(argc, argv, commands, status);
  if (status >= 0) return status;
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // An argument that no option or positional took is named first: CLI11 reports a missing
    // required option (or a bad value) before leftovers, so `lfm render B --bogus` would say
    // "--out is required" and never name --bogus, the likelier mistake.
    const std::vector<std::string> extra = app.remaining(true);
    if (!extra.empty() && !dynamic_cast<const CLI::ExtrasError*>(&e))
      return usage(command, CLI::ExtrasError(extra).what());
    return usage(command, e.what());
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const UsageError& e) {
    return usage(command, e.what());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "lfm %s: error: out of memory (std::bad_alloc); the input is too large "
                 "for this machine: use smaller images or sizes, or fewer --threads\n", command.c_str());
    return kExitError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm %s: error: %s\n", command.c_str(), e.what());
    return kExitError;
  }
  return usage(command, "no command ran");
}
