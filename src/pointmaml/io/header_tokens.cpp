#include "pointmaml/io/header_tokens.h"

#include <fmt/format.h>

namespace pointmaml::header {

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string quote(const char* b, size_t n) {
  std::string s = "\"";
  for (size_t i = 0; i < n && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(b[i]);
    s += (c < 32 || c >= 127) ? fmt::format("\\x{:02x}", c) : std::string(1, static_cast<char>(c));
  }
  if (n > 40) s += "...";
  return s + "\"";
}

std::string quote(const std::string& s) { return quote(s.data(), s.size()); }

std::vector<std::string> comment_class_names(const std::string& comment) {
  std::vector<std::string> tok = split_ws(comment);
  if (tok.size() < 2 || tok[0] != "classes") return {};
  tok.erase(tok.begin());
  return tok;
}

std::string class_names_comment(const std::vector<std::string>& names) {
  std::string out = "classes";
  for (const std::string& n : names) {
    if (const std::vector<std::string> t = split_ws(n); t.size() != 1 || t[0] != n) return {};
    out += " " + n;
  }
  return names.empty() ? std::string() : out;
}

}  // namespace pointmaml::header
