#include "pointmaml/cli/tensor_forward.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "pointmaml/core/check.h"

namespace pointmaml::cli {
namespace {

// "name<TAB>help" per line, as `pointmaml-torch --commands` printed it when this was built.
const char* const kTensorCommands =
#include "tensor_commands.inc"
    ;

[[noreturn]] void run_tensor_program(int argc, char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  PM_CHECK(!ec, "pointmaml: could not find this executable (/proc/self/exe): ", ec.message());
  const std::string program = (self.parent_path() / "pointmaml-torch").string();
  PM_CHECK(access(program.c_str(), X_OK) == 0, "pointmaml: expected the tensor commands' program at ", program,
           " (built beside pointmaml with LibTorch); rebuild with `make build`");
  std::vector<char*> args(argv, argv + argc);
  args.push_back(nullptr);
  execv(program.c_str(), args.data());
  fail(cat("pointmaml: could not run ", program, ": ", std::strerror(errno)));
}

}  // namespace

std::vector<CommandInfo> forwarded_commands(const std::vector<CommandInfo>& own, int argc, char** argv) {
  std::set<std::string> have;
  for (const CommandInfo& c : own) have.insert(c.name);
  std::vector<CommandInfo> out;
  std::istringstream table(kTensorCommands);
  std::string line;
  while (std::getline(table, line)) {
    const size_t tab = line.find('\t');
    if (tab == std::string::npos || have.count(line.substr(0, tab)) != 0) continue;
    out.push_back({line.substr(0, tab), line.substr(tab + 1), [argc, argv](CLI::App& app) {
                     // Everything after the command name, --help included, is the tensor program's to parse.
                     app.set_help_flag();
                     app.allow_extras();
                     app.prefix_command();
                     app.callback([argc, argv] { run_tensor_program(argc, argv); });
                   }});
  }
  return out;
}

}  // namespace pointmaml::cli
