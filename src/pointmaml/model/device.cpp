#include "pointmaml/model/device.h"

#include <ATen/Context.h>
#include <ATen/Parallel.h>

#include "pointmaml/core/check.h"
#include "pointmaml/core/thread_pool.h"

namespace pointmaml {

bool cuda_available() { return at::hasCUDA(); }

at::Device parse_device(const std::string& spec) {
  if (spec == "auto") return cuda_available() ? at::Device(at::kCUDA, 0) : at::Device(at::kCPU);
  if (spec == "cpu") return at::Device(at::kCPU);
  if (spec.rfind("cuda", 0) == 0) {
    PM_CHECK(cuda_available(), "--device ", spec,
             ": expected a CUDA build of LibTorch with a GPU, got a CPU-only LibTorch; use --device cpu");
    int index = 0;
    if (spec.size() > 4) {
      PM_CHECK(spec[4] == ':' && spec.size() > 5, "--device: expected cuda or cuda:<index>, got '", spec, "'");
      try {
        index = std::stoi(spec.substr(5));
      } catch (...) {
        fail(cat("--device: expected cuda:<index>, got '", spec, "'"));
      }
    }
    return at::Device(at::kCUDA, static_cast<c10::DeviceIndex>(index));
  }
  fail(cat("--device: expected one of auto, cpu, cuda, cuda:<i>; got '", spec, "'"));
}

void set_torch_threads(int threads) { at::set_num_threads(resolve_threads(threads)); }

}  // namespace pointmaml
