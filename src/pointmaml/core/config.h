#pragma once
// JSON configuration files: parse with a clear error, merge presets, fetch typed fields.
#include <nlohmann/json.hpp>

#include <string>

namespace pointmaml {

using Json = nlohmann::json;

/// Parses a JSON file; Error says path, line/byte and the parser's reason.
Json load_json(const std::string& path);
/// Writes pretty JSON atomically.
void save_json(const std::string& path, const Json& j);
/// Recursively merges `patch` into `base` (objects merge, everything else replaces).
void merge_json(Json& base, const Json& patch);

}  // namespace pointmaml
