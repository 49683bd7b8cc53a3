#pragma once
// Small helpers for the text headers of PLY and PCD files: whitespace tokens, and a token quoted
// for an error message (cut at 40 bytes, control bytes escaped).
#include <cstddef>
#include <string>
#include <vector>

namespace pointmaml::header {

std::vector<std::string> split_ws(const std::string& line);
std::string quote(const char* b, size_t n);
std::string quote(const std::string& s);

}  // namespace pointmaml::header
