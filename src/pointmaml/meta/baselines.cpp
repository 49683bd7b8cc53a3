#include "pointmaml/meta/baselines.h"

#include <ATen/core/grad_mode.h>

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {
at::Tensor nn_normalize_rows(const at::Tensor& x) { return x / x.norm(2, {1}, true).clamp_min(1e-8); }

// The adaptation draws its dropout from the task's own stream when the task has one.
AdaptOptions with_seed(AdaptOptions a, const TaskTensors& t) {
  a.dropout_seed = t.dropout_seed;
  return a;
}
}  // namespace

Predictor maml_predictor(Params theta, PointNetOptions arch, AdaptOptions adapt_opts) {
  return [theta = std::move(theta), arch, adapt_opts](const TaskTensors& t) {
    const Params phi = adapt(theta, arch, t.support, with_seed(adapt_opts, t));
    return predict_logits(phi, arch, t.query.x).argmax(-1);
  };
}

Predictor scratch_predictor(PointNetOptions arch, AdaptOptions adapt_opts, uint64_t seed) {
  return [arch, adapt_opts, seed](const TaskTensors& t) {
    PointNetOptions a = arch;
    a.classes = t.num_labels;
    const Params init = init_pointnet(a, seed).to(t.support.x.device());
    const Params phi = adapt(init, a, t.support, with_seed(adapt_opts, t));
    return predict_logits(phi, a, t.query.x).argmax(-1);
  };
}

Predictor finetune_predictor(Params pretrained, PointNetOptions arch, AdaptOptions adapt_opts, uint64_t seed) {
  return [pretrained = std::move(pretrained), arch, adapt_opts, seed](const TaskTensors& t) {
    PointNetOptions a = arch;
    const Params start = replace_head(pretrained, a, t.num_labels, seed);
    const Params phi = adapt(start, a, t.support, with_seed(adapt_opts, t));
    return predict_logits(phi, a, t.query.x).argmax(-1);
  };
}

at::Tensor prototype_predict(const at::Tensor& sf, const at::Tensor& sl, const at::Tensor& qf, int64_t labels) {
  PM_CHECK(sf.dim() == 3 && qf.dim() == 3 && sl.sizes() == sf.sizes().slice(0, 2),
           "prototype_predict: expected features [B,P,D] and labels [B,P], got ", sf.sizes(), " and ", sl.sizes());
  const int64_t d = sf.size(2);
  const at::Tensor all_y = sl.reshape({-1});
  const at::Tensor known = all_y.ge(0);  // kIgnoreLabel points make no prototype
  const at::Tensor s = nn_normalize_rows(sf.reshape({-1, d}).index_select(0, known.nonzero().squeeze(1)));
  const at::Tensor y = all_y.masked_select(known);
  // Prototypes: mean of the normalised support features of each label.
  at::Tensor proto = at::zeros({labels, d}, s.options()).index_add_(0, y, s);
  const at::Tensor count = at::zeros({labels}, s.options()).index_add_(0, y, at::ones_like(y, s.options()));
  proto = nn_normalize_rows(proto / count.clamp_min(1).unsqueeze(1));
  at::Tensor sim = at::matmul(nn_normalize_rows(qf.reshape({-1, d})), proto.t());  // [Nq, labels]
  // A label with no support points can never be the nearest prototype.
  sim = sim.masked_fill(count.eq(0).unsqueeze(0), -1e9);
  return sim.argmax(1).reshape({qf.size(0), qf.size(1)});
}

Predictor protonet_predictor(Params pretrained, PointNetOptions arch) {
  return [pretrained = std::move(pretrained), arch](const TaskTensors& t) {
    at::NoGradGuard no_grad;
    const at::Tensor sf = forward(pretrained, arch, t.support.x).features;
    const at::Tensor qf = forward(pretrained, arch, t.query.x).features;
    return prototype_predict(sf, t.support.y, qf, t.num_labels);
  };
}

}  // namespace pointmaml
