#pragma once
// "--device auto|cpu|cuda[:i]" and the number of CPU threads LibTorch uses.
#include <ATen/ATen.h>

#include <string>

namespace pointmaml {

/// auto: the first CUDA device when this LibTorch has one, else the CPU.
at::Device parse_device(const std::string& spec);
/// Sets LibTorch's intra-op threads (0: all cores; LibTorch defaults to one here).
void set_torch_threads(int threads);
bool cuda_available();

}  // namespace pointmaml
