#pragma once
#include <string>

namespace pointmaml::cli {
/// "pointmaml 0.1.0 (torch 1.13.1, cuda no, distributed gloo)" — what this build can do.
std::string version_string();
}  // namespace pointmaml::cli
