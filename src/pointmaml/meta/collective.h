#pragma once
// The workers of a distributed meta-training: c10d process groups (Gloo on CPU, NCCL on GPUs
// when LibTorch has it), rendezvous through a FileStore or a TCPStore. One worker (world size 1)
// needs no library and no rendezvous: every collective is then the identity.
#include <ATen/core/Tensor.h>

#include <memory>
#include <string>
#include <vector>

namespace pointmaml {

struct GroupOptions {
  int world_size = 1;
  int rank = 0;
  std::string rendezvous;  // "file:PATH" (a fresh file every worker can reach) or "tcp://HOST:PORT" (rank 0 listens)
  double timeout_s = 300;  // a collective waiting longer fails: a worker died or hangs
  void validate() const;
};

class Collective {
 public:
  explicit Collective(const GroupOptions& options);
  ~Collective();
  Collective(const Collective&) = delete;
  Collective& operator=(const Collective&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  bool is_root() const { return options_.rank == 0; }

  /// Sums each tensor over the workers, in place (one flat buffer per call; any device, one dtype).
  void all_reduce_sum(std::vector<at::Tensor>& tensors);
  /// Every worker's `local` (same shape and dtype on all), in rank order; {local} for one worker.
  std::vector<at::Tensor> all_gather(const at::Tensor& local);
  void barrier();

 private:
  struct Impl;
  GroupOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// The backends this build can use ("gloo", "gloo, nccl"), or empty when built without c10d.
std::string distributed_backends();

}  // namespace pointmaml
