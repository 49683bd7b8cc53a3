#include "pointmaml/cli/command.h"

namespace pointmaml::cli {

GlobalOptions& global() {
  static GlobalOptions options;
  return options;
}

std::vector<CommandInfo>& registry() {
  static std::vector<CommandInfo> commands;
  return commands;
}

Registrar::Registrar(std::string name, std::string help, Setup setup) {
  registry().push_back({std::move(name), std::move(help), std::move(setup)});
}

}  // namespace pointmaml::cli
