#pragma once
// The page on which a user labels the support blocks (`pointmaml label`): the scan with its block
// grid, the k suggested blocks outlined, a class palette, brush and box painting, eraser, undo.
// Every point of the k blocks is on the page (those are the points labelled); the rest of the scan
// is shown faded, subsampled beyond `max_context_points`. A written page keeps the labels in the
// browser (localStorage, keyed by the task's fingerprint) and saves them as a labels file; a served
// page sends each change to the server, which writes the support file.
#include <cstdint>
#include <string>

#include "pointmaml/core/config.h"
#include "pointmaml/data/support_labels.h"

namespace pointmaml {

struct LabelPageOptions {
  bool serve = false;                    // served by `label --serve` (changes POSTed to ./labels), else a written page
  std::string out;                       // the support file, as the page names it
  std::string labels_name;               // the labels file's name (downloaded by a written page)
  std::string apply_command;             // what a written page tells the user to run with the downloaded file
  int64_t max_context_points = 1000000;  // points outside the blocks shown at most
  uint64_t seed = 0;
};

/// The page's data: kind "label", the shown points (block points all, the others subsampled) as
/// the viewer's payload, `block` ([M] uint8: position in the chosen blocks, 255 outside), the grid.
Json label_payload(const LabelTask& task, const LabelPageOptions& options);

/// The whole page.
std::string label_page(const LabelTask& task, const LabelPageOptions& options);

}  // namespace pointmaml
