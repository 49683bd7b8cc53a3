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

namespace {

// Tasks [from, to) side by side on `threads` of LibTorch's threads: min(threads, to - from) worker
// threads, the threads shared out among them (the leftovers to the first tasks of the round).
void run_round(int64_t from, int64_t to, int threads, const std::function<void(int64_t)>& fn,
               std::vector<std::exception_ptr>& failed) {
  const int64_t n = to - from;
  if (n == 1) {  // alone: on the caller's thread, with all its threads
    try {
      fn(from);
    } catch (...) {
      failed[static_cast<size_t>(from)] = std::current_exception();
    }
    return;
  }
  const int workers = static_cast<int>(std::min<int64_t>(threads, n));
  auto threads_of = [&](int64_t j) {
    return threads / workers + (static_cast<int>(j % workers) < threads % workers ? 1 : 0);
  };
  const at::ThreadLocalState caller;
  parallel_for(n, workers, [&](int64_t j) {
    const at::ThreadLocalStateGuard guard(caller);
    try {
#if PM_SIDE_BY_SIDE
      at::get_num_threads();  // LibTorch's per-thread set-up first: it would undo the next line
      omp_set_num_threads(threads_of(j));
#else
      (void)threads_of;
#endif
      fn(from + j);
    } catch (...) {
      failed[static_cast<size_t>(from + j)] = std::current_exception();
    }
  });
}

}  // namespace

// A task's GEMMs are then whole on one core, with no barrier between a product's halves (libgomp's
// waiting was 10% of a 2-task 2,048-point meta-step on 2 cores) and no core idle during the small
// element-wise kernels. Tasks go in rounds of min(threads, tasks), one thread each, and the tasks
// left over in a last round share all the threads (3 tasks on 2 threads: 2 side by side, then the
// third on both threads, not alone on one while the other core idles).
void run_tasks(int64_t tasks, const std::function<void(int64_t)>& fn, bool side_by_side) {
  if (!side_by_side || !tasks_side_by_side_possible(tasks)) {
    for (int64_t i = 0; i < tasks; ++i) fn(i);
    return;
  }
  const int threads = at::get_num_threads();
  const int64_t workers = std::min<int64_t>(threads, tasks);
  const int64_t full = tasks - tasks % workers;  // the tasks of the full rounds
  std::vector<std::exception_ptr> failed(static_cast<size_t>(tasks));
  run_round(0, full, threads, fn, failed);
  if (full < tasks) run_round(full, tasks, threads, fn, failed);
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
