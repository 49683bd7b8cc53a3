#pragma once
// The one support path of `adapt` and `segment --support`: the same flags, the same blocks (cut as
// the checkpoint's blocks), the same recipe (the checkpoint's, unless flags override it).
#include <string>

#include "pointmaml/cli/command.h"
#include "pointmaml/infer/self_train.h"
#include "pointmaml/infer/site_adapt.h"

namespace pointmaml::cli {

/// Which command declares the support flags.
enum class SupportCommand { kAdapt, kSegment };

struct SupportFlags {
  SupportOptions support;  // --support, --block-ids, --shots, --seed
  std::string steps;       // "": the checkpoint's recipe; "auto": leave-one-block-out; else a count
  double lr = 0;           // 0: the recipe's
  std::string optimizer;   // "": the recipe's; sgd | adam
  bool head_only = false;
  bool scratch = false;                 // random weights of the same architecture instead of the prior
  std::string pick = "suggest";         // suggest | random: how --shots blocks are taken from a labelled scan
  std::string balance;                  // "": the recipe's; on | off: class-balanced loss
  SelfTrainOptions self_train;          // --self-train rounds on the unlabelled scan (segment only)
  std::string up = "auto";              // --up: which way is up in the scan and the support (data/levelling.h)
  std::string support_format = "auto";  // --support-format (auto: its extension, else the scan's --format)
  int support_label_column = -1;        // --support-label-column (-1: the scan's --label-column)

  UpAxis up_axis() const { return parse_up_axis(up); }

  /// Declares the flags: for `adapt` --support is required; `segment` has the scan to
  /// pseudo-label, so it also gets --self-train.
  void add(CLI::App& app, SupportCommand command);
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

/// How the --support file is read: as --support-format says, else as its extension says, else as
/// the scan (`scan`: its --format); a text support takes --support-label-column, else the scan's
/// label column, and the scan's class map (`class_map`: its codes are the scan's).
SupportRead support_reading(const SupportFlags& flags, const CloudReadOptions& scan, const std::string& class_map);
/// The same for the support file at `path` read as `format` (auto: as above), `label_column` (-1: the scan's).
SupportRead support_reading(const std::string& path, const std::string& format, int label_column,
                            const CloudReadOptions& scan, const std::string& class_map);

}  // namespace pointmaml::cli
