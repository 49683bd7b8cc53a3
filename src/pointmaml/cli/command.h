#pragma once
// Subcommands register themselves: one file per subcommand, each with a static Registrar.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace pointmaml::cli {

/// Options every subcommand sees (set by main before the subcommand's callback runs).
struct GlobalOptions {
  int threads = 0;     // 0: all cores
  bool quiet = false;  // no progress bars, warnings only
};
GlobalOptions& global();

/// Adds the subcommand's options to `app` and sets its callback (app.callback(...)).
using Setup = std::function<void(CLI::App& app)>;

struct CommandInfo {
  std::string name;
  std::string help;
  Setup setup;
};

std::vector<CommandInfo>& registry();

/// name: "prepare", or "group sub" (e.g. "bench parse") for a nested subcommand.
struct Registrar {
  Registrar(std::string name, std::string help, Setup setup);
};

}  // namespace pointmaml::cli
