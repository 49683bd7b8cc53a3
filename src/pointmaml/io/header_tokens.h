#pragma once
// Small helpers for the text headers of PLY and PCD files: whitespace tokens, and a token quoted
// for an error message (cut at 40 bytes, control bytes escaped), and the class names a header
// comment may carry.
#include <cstddef>
#include <string>
#include <vector>

namespace pointmaml::header {

std::vector<std::string> split_ws(const std::string& line);
std::string quote(const char* b, size_t n);
std::string quote(const std::string& s);

/// The class names a header comment states, "classes ground tree clutter" (PLY: `comment classes
/// ...`, PCD: `# classes ...`; label value i names the i-th), or empty when it states none.
std::vector<std::string> comment_class_names(const std::string& comment);
/// That comment for `names` (empty when there are none or a name holds whitespace: the sidecar
/// then carries them alone).
std::string class_names_comment(const std::vector<std::string>& names);

}  // namespace pointmaml::header
