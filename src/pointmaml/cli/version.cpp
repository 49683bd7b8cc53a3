#include "pointmaml/cli/version.h"

#include <string>

namespace pointmaml::cli {

std::string version_string() {
  std::string s = std::string("pointmaml ") + POINTMAML_VERSION;
#ifdef POINTMAML_TORCH_VERSION
  s += std::string(" (torch ") + POINTMAML_TORCH_VERSION + ")";
#else
  s += " (built without LibTorch: data commands only)";
#endif
  return s;
}

}  // namespace pointmaml::cli
