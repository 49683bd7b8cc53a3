#pragma once
// ../shared/data/survey_formats/truth.json: an independent decode of every LAS/E57 sample (see
// its TRUTH.md), as (full path, relative name, decoded figures) per file of one folder.
#include <string>
#include <vector>

#include "pointmaml/core/config.h"

namespace pointmaml::testing {

struct SurveyTruth {
  std::string path, file;
  Json decoded;
};

/// The entries of `truth_json` whose file lies in `folder` ("las/", "e57/").
inline std::vector<SurveyTruth> survey_truth(const std::string& truth_json, const std::string& folder) {
  const Json truth = load_json(truth_json);
  const std::string root = truth_json.substr(0, truth_json.size() - std::string("truth.json").size());
  std::vector<SurveyTruth> out;
  for (const Json& entry : truth) {
    const std::string file = entry["file"];
    if (file.rfind(folder, 0) == 0) out.push_back({root + file, file, entry["decoded"]});
  }
  return out;
}

}  // namespace pointmaml::testing
