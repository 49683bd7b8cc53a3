#include "pointmaml/core/config.h"

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace pointmaml {

Json load_json(const std::string& path) {
  const std::string text = read_file(path);
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // Byte offset to line number, so the message points at the line to fix.
    size_t line = 1;
    for (size_t i = 0; i < std::min(text.size(), static_cast<size_t>(e.byte)); ++i) line += text[i] == '\n';
    fail(cat(path, ":", line, ": expected valid JSON, got a syntax error (", e.what(), ")"));
  }
}

void save_json(const std::string& path, const Json& j) { write_file_atomic(path, j.dump(2) + "\n"); }

void merge_json(Json& base, const Json& patch) {
  if (!base.is_object() || !patch.is_object()) {
    base = patch;
    return;
  }
  for (auto it = patch.begin(); it != patch.end(); ++it) merge_json(base[it.key()], it.value());
}

}  // namespace pointmaml
