#pragma once
// A fixed set of episodes (e.g. the cross-class test set) as one JSON file: block ids and classes
// per episode, not the data, plus the identity of the blocks they index, so that loading them
// against other blocks fails loudly instead of evaluating on the wrong points.
//   {"format": "pointmaml-episodes", "version": 1,
//    "blocks": {"path": ..., "blocks": B, "points": P, "label_checksum": "<fnv1a64 hex>"},
//    "meta": {...free-form: protocol, fold, n_way, k_shot, seed...},
//    "episodes": [{"classes": [..], "support": [..], "query": [..]}, ...],
//    "checksum": "<fnv1a64 hex of the compact dump of everything else>"}
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/episodes.h"
#include "pointmaml/data/task.h"

namespace pointmaml {

struct BlocksIdentity {
  std::string path;  // informational (files move); not compared
  int64_t blocks = 0;
  int points = 0;
  std::string label_checksum;  // fnv1a64 of the labels, hex
};
BlocksIdentity blocks_identity(const BlockSet& blocks, const std::string& path);

struct EpisodeSet {
  BlocksIdentity blocks;
  Json meta = Json::object();
  std::vector<EpisodeSpec> episodes;
};

/// The specs of tasks (their classes and block ids).
std::vector<EpisodeSpec> specs_of(const std::vector<Task>& tasks);

/// Writes atomically.
void save_episodes(const std::string& path, const EpisodeSet& set);
/// Checks format, version and checksum; Error naming the file for truncated/corrupt/edited files.
EpisodeSet read_episodes(const std::string& path);
/// read_episodes + a check that `blocks` are the blocks the episodes were made from (count, P,
/// label checksum) and that every id is in range.
EpisodeSet load_episodes(const std::string& path, const BlockSet& blocks);

}  // namespace pointmaml
