// pointmaml: few-shot semantic segmentation of 3D point clouds (PointNet + MAML).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "pointmaml/cli/command.h"
#ifdef POINTMAML_FORWARD_TENSOR_COMMANDS
#include "pointmaml/cli/tensor_forward.h"
#endif
#include "pointmaml/cli/version.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/heap.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"

int main(int argc, char** argv) {
  using namespace pointmaml;
  keep_freed_buffers();
  // The build asks each program for its commands (the torch-free one lists the tensor ones).
  if (argc == 2 && std::string(argv[1]) == "--commands") {
    for (const auto& c : cli::registry()) std::printf("%s\t%s\n", c.name.c_str(), c.help.c_str());
    return 0;
  }
  CLI::App app{"pointmaml: few-shot semantic segmentation of 3D point clouds (PointNet + MAML)"};
  app.require_subcommand(0, 1);
  auto& g = cli::global();
  app.add_option("--threads", g.threads, "worker threads (0: all cores)")->capture_default_str();
  app.add_flag("--quiet,-q", g.quiet, "no progress bars; warnings and errors only");
  app.add_flag_callback(
      "--version",
      [] {
        std::printf("%s\n", cli::version_string().c_str());
        throw CLI::Success();
      },
      "print the version and the build's features");

  auto commands = cli::registry();
#ifdef POINTMAML_FORWARD_TENSOR_COMMANDS
  for (auto& c : cli::forwarded_commands(commands, argc, argv)) commands.push_back(std::move(c));
#endif
  std::sort(commands.begin(), commands.end(),
            [](const cli::CommandInfo& a, const cli::CommandInfo& b) { return a.name < b.name; });
  for (const auto& c : commands) {
    // "bench parse" nests under "bench": groups of related commands share a parent.
    const auto space = c.name.find(' ');
    CLI::App* parent = &app;
    std::string name = c.name;
    if (space != std::string::npos) {
      const std::string group = c.name.substr(0, space);
      name = c.name.substr(space + 1);
      try {
        parent = app.get_subcommand(group);
      } catch (const CLI::OptionNotFound&) {
        parent = app.add_subcommand(group, group + " commands (see --help)");
        parent->require_subcommand(1);
      }
    }
    CLI::App* sub = parent->add_subcommand(name, c.help);
    c.setup(*sub);
  }
  app.parse_complete_callback([&] {
    if (g.quiet) {
      ProgressBar::set_enabled(false);
      log::set_level(log::Level::kWarn);
    }
  });
  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      std::printf("%s", app.help().c_str());
      return 0;
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
