#pragma once
// d loss / d each tensor, zero for a tensor the loss does not use (a bias before a batch-statistics
// norm: model/pointnet.cpp skips it there).
#include <torch/csrc/autograd/autograd.h>

#include <vector>

namespace pointmaml::testing {

inline std::vector<at::Tensor> gradients(const at::Tensor& loss, const std::vector<at::Tensor>& wrt) {
  std::vector<at::Tensor> g = torch::autograd::grad({loss}, wrt, {}, false, false, /*allow_unused=*/true);
  for (size_t k = 0; k < g.size(); ++k)
    if (!g[k].defined()) g[k] = at::zeros_like(wrt[k]);
  return g;
}

}  // namespace pointmaml::testing
