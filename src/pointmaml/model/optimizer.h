#pragma once
// Adam (and plain SGD) over Params, with its state as Params so it is saved in checkpoints.
#include "pointmaml/model/params.h"

namespace pointmaml {

struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
};

class Adam {
 public:
  Adam(const Params& params, AdamOptions opts);
  /// params ← params − lr·m̂/(√v̂+ε), in place, without recording autograd.
  void step(Params& params, const std::vector<at::Tensor>& grads);
  void set_lr(double lr) { opts_.lr = lr; }
  double lr() const { return opts_.lr; }
  int64_t steps() const { return step_; }

  const Params& m() const { return m_; }
  const Params& v() const { return v_; }
  void load_state(const Params& m, const Params& v, int64_t step);

 private:
  AdamOptions opts_;
  Params m_, v_;
  int64_t step_ = 0;
};

/// Scales grads in place so that their global L2 norm is at most max_norm; returns the norm before.
double clip_grad_norm(std::vector<at::Tensor>& grads, double max_norm);

}  // namespace pointmaml
