#include "pointmaml/model/optimizer.h"

#include <ATen/core/grad_mode.h>

#include <cmath>

#include "pointmaml/core/check.h"

namespace pointmaml {

Adam::Adam(const Params& params, AdamOptions opts) : opts_(opts) {
  std::vector<at::Tensor> zm, zv;
  for (const auto& t : params.tensors()) {
    zm.push_back(at::zeros_like(t.detach()));
    zv.push_back(at::zeros_like(t.detach()));
  }
  m_ = params.with_tensors(std::move(zm)).detached();
  v_ = params.with_tensors(std::move(zv)).detached();
}

void Adam::step(Params& params, const std::vector<at::Tensor>& grads) {
  PM_CHECK(static_cast<int64_t>(grads.size()) == params.size(), "Adam::step: expected ", params.size(),
           " gradients, got ", grads.size());
  at::NoGradGuard no_grad;
  ++step_;
  const double bc1 = 1 - std::pow(opts_.beta1, static_cast<double>(step_));
  const double bc2 = 1 - std::pow(opts_.beta2, static_cast<double>(step_));
  for (size_t i = 0; i < grads.size(); ++i) {
    if (!grads[i].defined()) continue;
    at::Tensor& p = params.tensors()[i];
    at::Tensor g = grads[i];
    if (opts_.weight_decay > 0) g = g + opts_.weight_decay * p.detach();
    at::Tensor& m = m_.tensors()[i];
    at::Tensor& v = v_.tensors()[i];
    m.mul_(opts_.beta1).add_(g, 1 - opts_.beta1);
    v.mul_(opts_.beta2).addcmul_(g, g, 1 - opts_.beta2);
    const at::Tensor denom = (v / bc2).sqrt_().add_(opts_.eps);
    p.detach().addcdiv_(m, denom, -opts_.lr / bc1);
  }
}

void Adam::load_state(const Params& m, const Params& v, int64_t step) {
  PM_CHECK(m.names() == m_.names() && v.names() == v_.names(),
           "Adam::load_state: expected optimizer state for the same ", m_.size(), " tensors");
  for (int64_t i = 0; i < m.size(); ++i) {
    PM_CHECK(m.tensors()[i].sizes() == m_.tensors()[i].sizes(), "Adam::load_state: shape mismatch for ", m.names()[i]);
    m_.tensors()[i].copy_(m.tensors()[i]);
    v_.tensors()[i].copy_(v.tensors()[i]);
  }
  step_ = step;
}

double clip_grad_norm(std::vector<at::Tensor>& grads, double max_norm) {
  at::NoGradGuard no_grad;
  double sq = 0;
  for (const auto& g : grads) {
    if (g.defined()) sq += g.pow(2).sum().item<double>();
  }
  const double norm = std::sqrt(sq);
  if (max_norm > 0 && norm > max_norm) {
    const double scale = max_norm / (norm + 1e-12);
    for (auto& g : grads) {
      if (g.defined()) g = g * scale;
    }
  }
  return norm;
}

}  // namespace pointmaml
