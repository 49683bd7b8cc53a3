#include "pointmaml/cli/version.h"

#include <string>

#ifdef POINTMAML_TORCH_VERSION
// Declared here rather than included: this file also builds without LibTorch, and the headers
// that declare them (model/device.h, meta/collective.h) include it.
namespace pointmaml {
bool cuda_available();
std::string distributed_backends();
}  // namespace pointmaml
#endif

namespace pointmaml::cli {

std::string version_string() {
  std::string s = std::string("pointmaml ") + POINTMAML_VERSION;
#ifdef POINTMAML_TORCH_VERSION
  const std::string dist = distributed_backends();
  s += std::string(" (torch ") + POINTMAML_TORCH_VERSION + ", cuda " + (cuda_available() ? "yes" : "no") +
       ", distributed " + (dist.empty() ? "no" : "c10d " + dist) + ")";
#else
  s += " (built without LibTorch: data commands only)";
#endif
  return s;
}

}  // namespace pointmaml::cli
