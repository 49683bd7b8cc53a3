#pragma once
// The flags shared by train, meta-train, experiment and lr-sweep: a preset file plus overrides.
// Each command declares the parts of the preset it reads, and only their flags exist for it.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pointmaml/cli/json_flags.h"
#include "pointmaml/eval/study.h"

namespace pointmaml::cli {

/// Parts of a preset; a command's flags are declared for the parts it reads.
enum PresetPart : unsigned {
  kArchPart = 1,         // arch.*
  kMetaTrainPart = 2,    // meta_train.*
  kTrainPart = 4,        // train.* (supervised)
  kEvalAdaptPart = 8,    // eval.maml.* (adaptation of validation and test tasks)
  kEvalTablesPart = 16,  // eval.test_episodes, eval.episodes_per_combination
};

struct PresetFlags {
  std::string config;  // preset JSON (configs/*.json); empty: built-in defaults
  std::unique_ptr<JsonFlags> flags;

  /// Declares --config and the override flags of `parts` with their defaults from the options
  /// structs (plus --seed and --device). The supervised flags are --epochs, --batch, --lr, ...
  /// where the command trains nothing else, --train-epochs, --train-batch, ... beside meta_train.
  void add(CLI::App& app, unsigned parts);
  /// The preset from --config, with the given flags applied, global --threads set.
  Preset resolve() const;
  /// (flag, JSON path) of each override given on the command line.
  std::vector<std::pair<std::string, std::string>> given() const { return flags->given(); }
};

/// Error when a given flag's path starts with one of `ignored` (JSON path prefixes): the
/// command would not read it. `why` says what the command does instead.
void refuse_unread(const PresetFlags& flags, const std::string& command, const std::vector<std::string>& ignored,
                   const std::string& why);

}  // namespace pointmaml::cli
