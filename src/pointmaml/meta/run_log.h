#pragma once
// A run folder's log: one JSON object per line (log.jsonl). On resume, lines written after the
// checkpoint being resumed are dropped, so the log always matches the weights on disk.
#include <fstream>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"

namespace pointmaml {

/// A trainer's start in its run folder: afresh, or continuing from last.ckpt when there is one.
enum class RunStart { kFresh, kResume };

class RunLog {
 public:
  /// Opens <dir>/log.jsonl; keeps only entries with "step" <= keep_until_step (-1: start afresh).
  RunLog(const std::string& dir, int64_t keep_until_step);
  void write(const Json& entry);
  const std::string& path() const { return path_; }

  /// All entries of a log file (for plots and reports); torn last lines are skipped.
  static std::vector<Json> read(const std::string& path);

 private:
  std::string path_;
  std::ofstream out_;
};

/// Error when a run folder's checkpoint `path` was trained with another config than `want`
/// (other than the keys in `may_differ`, e.g. "meta_train.epochs" to extend a run): names the
/// keys that differ and says to use a new --out or --no-resume.
void check_resumable(const std::string& path, const Json& want, const Json& have,
                     const std::vector<std::string>& may_differ);

}  // namespace pointmaml
