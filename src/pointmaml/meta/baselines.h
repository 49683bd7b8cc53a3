#pragma once
// Few-shot methods behind one interface: given a task, predict its query points.
//   maml      adapt(θ_meta, support) then predict (second order, first order or ANIL: θ decides)
//   scratch   PointNet from random weights trained on the support only
//   finetune  supervised pre-training, new head, then the support (whole network or head only)
//   protonet  class prototypes of pre-trained features of the support; nearest prototype (cosine)
#include <functional>
#include <string>

#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/task_tensors.h"

namespace pointmaml {

/// Returns the query predictions [B, P] int64 in the task's labels.
using Predictor = std::function<at::Tensor(const TaskTensors& task)>;

Predictor maml_predictor(Params theta, PointNetOptions arch, AdaptOptions adapt);
Predictor scratch_predictor(PointNetOptions arch, AdaptOptions adapt, uint64_t seed);
Predictor finetune_predictor(Params pretrained, PointNetOptions arch, AdaptOptions adapt, uint64_t seed);
Predictor protonet_predictor(Params pretrained, PointNetOptions arch);

/// Prototype classification of query features [Bq,P,D] from support features [Bs,P,D] with
/// labels [Bs,P] in 0..labels-1 (a label without support points is never predicted).
at::Tensor prototype_predict(const at::Tensor& support_features, const at::Tensor& support_labels,
                             const at::Tensor& query_features, int64_t labels);

}  // namespace pointmaml
