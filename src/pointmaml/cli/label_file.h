#pragma once
// Per-point label files for `score` and `render --pred`: .npy ([N] integer or integral float)
// or text (one integer per line), or any labelled point cloud.
#include <string>
#include <vector>

namespace pointmaml::cli {

std::vector<int64_t> read_labels(const std::string& path);
void write_labels(const std::string& path, const std::vector<int32_t>& labels);  // .npy (int32) or .txt

}  // namespace pointmaml::cli
