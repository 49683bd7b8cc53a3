#include "pointmaml/meta/side_by_side.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <ATen/ThreadLocalState.h>

#include <algorithm>
#include <exception>
#include <vector>

#if AT_PARALLEL_OPENMP && defined(POINTMAML_OPENMP)
#include <omp.h>
#define PM_SIDE_BY_SIDE 1
#else
#define PM_SIDE_BY_SIDE 0
#endif

#include "pointmaml/core/thread_pool.h"

namespace pointmaml {

bool tasks_side_by_side_built() { return PM_SIDE_BY_SIDE != 0; }

bool tasks_side_by_side_possible(int64_t tasks) {
  return tasks_side_by_side_built() && tasks >= 2 && at::get_num_threads() >= 2 && !at::in_parallel_region();
}

// A task's GEMMs are then whole on one core, with no barrier between a product's halves (libgomp's
// waiting was 10% of a 2-task 2,048-point meta-step on 2 cores) and no core idle during the small
// element-wise kernels.
void run_tasks(int64_t tasks, const std::function<void(int64_t)>& fn) {
  if (!tasks_side_by_side_possible(tasks)) {
    for (int64_t i = 0; i < tasks; ++i) fn(i);
    return;
  }
  const int threads = at::get_num_threads();
  const int workers = static_cast<int>(std::min<int64_t>(threads, tasks));
  // When every task has a thread (workers == tasks), the threads left over go to the first tasks.
  auto threads_of = [&](int64_t i) {
    return threads / workers + (static_cast<int>(i % workers) < threads % workers ? 1 : 0);
  };
  const at::ThreadLocalState caller;
  std::vector<std::exception_ptr> failed(static_cast<size_t>(tasks));
  parallel_for(tasks, workers, [&](int64_t i) {
    const at::ThreadLocalStateGuard guard(caller);
    try {
#if PM_SIDE_BY_SIDE
      at::get_num_threads();  // LibTorch's per-thread set-up first: it would undo the next line
      omp_set_num_threads(threads_of(i));
#else
      (void)threads_of;
#endif
      fn(i);
    } catch (...) {
      failed[static_cast<size_t>(i)] = std::current_exception();
    }
  });
  for (const auto& e : failed)
    if (e) std::rethrow_exception(e);
}

c10::optional<at::Generator> task_dropout_generator(const std::optional<uint64_t>& seed, const c10::Device& device) {
  if (!seed) return c10::nullopt;
  if (device.is_cpu()) return at::make_generator<at::CPUGeneratorImpl>(*seed);
  at::manual_seed(*seed);
  return c10::nullopt;
}

}  // namespace pointmaml
