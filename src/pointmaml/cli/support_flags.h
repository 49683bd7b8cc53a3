#pragma once
// The one support path of `adapt` and `segment --support`: the same flags, the same blocks (cut as
// the checkpoint's blocks), the same recipe (the checkpoint's, unless flags override it).
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/infer/site_adapt.h"

namespace pointmaml::cli {

struct SupportFlags {
  SupportOptions support;  // --support, --block-ids, --shots, --seed
  std::string steps;       // "": the checkpoint's recipe; "auto": leave-one-block-out; else a count
  double lr = 0;           // 0: the recipe's
  std::string optimizer;   // "": the recipe's; sgd | adam
  bool head_only = false;
  bool scratch = false;    // random weights of the same architecture instead of the prior
  std::string pick = "suggest";  // suggest | random: how --shots blocks are taken from a labelled scan

  /// Declares the flags; --support is required when `required`.
  void add(CLI::App& app, bool required);
};

/// What to adapt, on what, how: the support blocks, the model (the prior or, with --scratch, random
/// weights), the recipe, and a line saying where each setting came from.
struct SupportPlan {
  BlockSet blocks;
  Checkpoint model;
  AdaptOptions adapt;
  std::string recipe_line;  // printed by the commands; with --steps auto, the choice and its reason first
  std::string steps_why;
};
SupportPlan plan_support(const SupportFlags& flags, const Checkpoint& prior, const at::Device& device);

}  // namespace pointmaml::cli
