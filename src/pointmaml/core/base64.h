#pragma once
// Base64 (RFC 4648, with padding): images and binary arrays inside HTML pages and JSON files.
#include <cstddef>
#include <string>

namespace pointmaml {

std::string base64_encode(const std::string& bytes);
std::string base64_encode(const void* data, size_t bytes);
/// Error on characters outside the base64 alphabet or a bad length.
std::string base64_decode(const std::string& text);

}  // namespace pointmaml
