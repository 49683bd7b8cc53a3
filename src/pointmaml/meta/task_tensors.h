#pragma once
// A task's blocks as tensors on the compute device.
#include <ATen/ATen.h>

#include <cstdint>
#include <optional>
#include <utility>

#include "pointmaml/data/task.h"

namespace pointmaml {

struct Batch {
  Batch() = default;
  Batch(at::Tensor x_, at::Tensor y_, at::Tensor class_weight_ = {})
      : x(std::move(x_)), y(std::move(y_)), class_weight(std::move(class_weight_)) {}
  at::Tensor x;             // [B, P, 9] float32
  at::Tensor y;             // [B, P] int64
  at::Tensor class_weight;  // [C] float32, weights of the cross-entropy per label; undefined: all 1
  int64_t blocks() const { return x.defined() ? x.size(0) : 0; }
};

struct TaskTensors {
  Batch support, query;
  int num_labels = 0;
  /// The seed of this task's dropout draws (meta/maml.h meta_gradient); none: LibTorch's default
  /// generator, and the tasks of a meta-batch then run one after another.
  std::optional<uint64_t> dropout_seed;
};

Batch to_batch(const BlockBatch& b, const at::Device& device);
TaskTensors to_tensors(const Task& task, const at::Device& device);

}  // namespace pointmaml
