#pragma once
// The torch-free `pointmaml` starts at once: commands that compute with tensors live in
// pointmaml-torch (built beside it, the same commands and flags), and this program hands them
// over by replacing itself with it (execv, same arguments). Data commands never load LibTorch.
#include <vector>

#include "pointmaml/cli/command.h"

namespace pointmaml::cli {

/// Stand-ins for the tensor commands that `own` does not have (names and help from the table
/// pointmaml-torch printed at build time): each passes every argument on, --help included.
std::vector<CommandInfo> forwarded_commands(const std::vector<CommandInfo>& own, int argc, char** argv);

}  // namespace pointmaml::cli
