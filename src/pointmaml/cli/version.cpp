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
#elif defined(POINTMAML_BUILD_TORCH_VERSION)
  // The torch-free program states the build's facts; pointmaml-torch --version also checks CUDA.
  const std::string dist = POINTMAML_BUILD_DISTRIBUTED;
  s += std::string(" (torch ") + POINTMAML_BUILD_TORCH_VERSION + ", distributed " +
       (dist.empty() ? "no" : "c10d " + dist) +
       "; tensor commands run in pointmaml-torch, whose --version checks CUDA)";
#else
  s += " (built without LibTorch: data commands only)";
#endif
  return s;
}

}  // namespace pointmaml::cli
