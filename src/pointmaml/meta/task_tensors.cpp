#include "pointmaml/meta/task_tensors.h"

#include "pointmaml/core/check.h"

namespace pointmaml {

Batch to_batch(const BlockBatch& b, const at::Device& device) {
  PM_CHECK(static_cast<int64_t>(b.x.size()) == b.blocks * b.points * 9 &&
               static_cast<int64_t>(b.y.size()) == b.blocks * b.points,
           "to_batch: expected x [", b.blocks, ",", b.points, ",9] and y [", b.blocks, ",", b.points, "], got ",
           b.x.size(), " and ", b.y.size(), " values");
  Batch out;
  out.x = at::from_blob(const_cast<float*>(b.x.data()), {b.blocks, b.points, 9}, at::kFloat).clone().to(device);
  out.y = at::from_blob(const_cast<int64_t*>(b.y.data()), {b.blocks, b.points}, at::kLong).clone().to(device);
  return out;
}

TaskTensors to_tensors(const Task& task, const at::Device& device) {
  TaskTensors t;
  t.support = to_batch(task.support, device);
  t.query = to_batch(task.query, device);
  t.num_labels = task.num_labels();
  return t;
}

}  // namespace pointmaml
