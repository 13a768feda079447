// lfm: one program, many subcommands (pbrt's cmd/ pattern). See README for each command.
#include "ref/cli/command.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>

namespace lfm::cli {

std::vector<Registered>& registry() {
  static std::vector<Registered> commands;
  return commands;
}

Command::Command(std::string parent, std::string name, std::string description, Setup setup) {
  registry().push_back({std::move(parent), std::move(name), std::move(description),
                        std::move(setup)});
}

bool progress_enabled() { return isatty(STDERR_FILENO) != 0; }

}  // namespace lfm::cli

int main(int argc, char** argv) {
  using namespace lfm::cli;
  CLI::App app{"lfm: reference implementation of Light Field Mapping and an exact "
               "multi-pass rasterizer"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "lfm 0.1.0");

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfm: error: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}
