#pragma once
// The flags shared by train, meta-train and experiment: a preset file plus overrides.
#include <memory>
#include <string>

#include "pointmaml/cli/json_flags.h"
#include "pointmaml/eval/study.h"

namespace pointmaml::cli {

struct PresetFlags {
  std::string config;  // preset JSON (configs/*.json); empty: built-in defaults
  std::unique_ptr<JsonFlags> flags;

  /// Declares --config and every override flag with its default from the options structs.
  void add(CLI::App& app);
  /// The preset from --config, with the given flags applied, global --threads set.
  Preset resolve() const;
};

}  // namespace pointmaml::cli
