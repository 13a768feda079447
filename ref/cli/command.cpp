#include "ref/cli/command.h"

namespace lfm::cli {

std::vector<Registered>& registry() {
  static std::vector<Registered> commands;  // built during static initialization
  return commands;
}

Command::Command(std::string parent, std::string name, std::string description, Setup setup) {
  registry().push_back({std::move(parent), std::move(name), std::move(description),
                        std::move(setup)});
}

}  // namespace lfm::cli
