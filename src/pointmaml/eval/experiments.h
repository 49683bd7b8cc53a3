#pragma once
// The paper's experiments and the field's benchmark as commands (`pointmaml experiment NAME`).
// Each writes NAME.md, NAME.csv, NAME.json and, where a figure fits, its data as NAME.figure.json
// (viz/plot_spec.h; `pointmaml experiment` draws it to NAME.png) into out_dir.
#include <string>
#include <vector>

#include "pointmaml/eval/study.h"

namespace pointmaml {

struct ExperimentOptions {
  std::string data_dir;  // Area_1.h5 ... Area_6.h5 (from `pointmaml blocks --out-dir`)
  std::string out_dir;
  std::string runs_dir;                 // cached training runs (default: out_dir/runs)
  bool s3dis = false;                   // the data is real S3DIS: the paper's numbers are comparable anchors
  std::vector<std::string> methods;     // `methods` experiment: which (empty: all)
  StaleRun stale = StaleRun::kRetrain;  // cached runs trained with another config
};

/// Names: nway-kshot, cross-area, leave-one-area, methods, cross-class, lr-sweep.
const std::vector<std::string>& experiment_names();
/// Runs one experiment; returns its JSON summary (also written to out_dir/NAME.json).
Json run_experiment(const std::string& name, const Preset& preset, const ExperimentOptions& opts);

/// A results table written as Markdown, CSV and JSON (atomically) into out_dir/NAME.*.
struct Table {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> notes;
  std::string markdown() const;
  std::string csv() const;
};
void write_table(const std::string& out_dir, const std::string& name, const Table& table, const Json& json);

}  // namespace pointmaml
