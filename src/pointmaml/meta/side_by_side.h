#pragma once
// Independent tasks (a meta-batch's, a test's episodes) side by side on the CPU: one thread per
// task, LibTorch's intra-op threads shared out among them, each task drawing its dropout from a
// generator of its own.
#include <ATen/core/Generator.h>
#include <c10/core/Device.h>
#include <c10/util/Optional.h>

#include <cstdint>
#include <functional>
#include <optional>

namespace pointmaml {

/// Whether this build can run tasks side by side (LibTorch with OpenMP, libgomp linked).
bool tasks_side_by_side_built();

/// Whether `tasks` tasks run side by side here: the build can, there are 2 or more tasks and 2 or
/// more of LibTorch's threads, and the caller is not already inside a parallel region.
bool tasks_side_by_side_possible(int64_t tasks);

/// fn(i) for every i in [0, tasks): side by side where the caller allows it (`side_by_side`: the
/// tasks draw from their own streams, on the CPU) and tasks_side_by_side_possible(tasks), otherwise
/// in turn on the caller's thread. Side by side: rounds of min(threads, tasks) tasks on worker
/// threads, the threads shared out among a round's tasks (the leftovers to its first tasks), then
/// the tasks left over in a last round that shares all the threads (one such task runs on the
/// caller's thread with all of them); so task i's thread count depends only on i, the thread count
/// and the task count, never on which task finishes first. The caller's thread-local state, grad
/// mode included, goes into each worker; the error of the lowest-numbered task that failed is
/// rethrown.
void run_tasks(int64_t tasks, const std::function<void(int64_t)>& fn, bool side_by_side = true);

/// A task's dropout stream from its seed: a generator of its own on the CPU; on another device
/// LibTorch's generators (CPU and CUDA) are reseeded instead and none is returned (tasks there
/// run in turn); none for no seed (the caller's generator as it stands).
c10::optional<at::Generator> task_dropout_generator(const std::optional<uint64_t>& seed, const c10::Device& device);

}  // namespace pointmaml
