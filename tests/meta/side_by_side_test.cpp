// Tasks side by side on the CPU's threads (meta/side_by_side.h).
#include "pointmaml/meta/side_by_side.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "pointmaml/core/check.h"

using namespace pointmaml;

// Full rounds of one thread per task, then the tasks left over share all the threads; the caller
// keeps its thread count; the error of the lowest-numbered failing task comes back.
TEST(SideBySide, RoundsOfOneThreadThenTheLeftoversShareTheThreads) {
  if (!tasks_side_by_side_built()) GTEST_SKIP() << "built without libgomp: the tasks run in turn";
  const int threads = at::get_num_threads();
  at::set_num_threads(2);
  std::vector<int> seen(5, 0);
  run_tasks(5, [&](int64_t i) { seen[static_cast<size_t>(i)] = at::get_num_threads(); });
  EXPECT_EQ(seen, (std::vector<int>{1, 1, 1, 1, 2}));
  EXPECT_EQ(at::get_num_threads(), 2);
  try {
    run_tasks(4, [](int64_t i) {
      if (i >= 1) throw Error(cat("task ", i));
    });
    ADD_FAILURE() << "expected the tasks' error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "task 1");
  }
  at::set_num_threads(1);
  std::vector<int> alone(3, 0);
  run_tasks(3, [&](int64_t i) { alone[static_cast<size_t>(i)] = at::get_num_threads(); });
  EXPECT_EQ(alone, (std::vector<int>{1, 1, 1}));  // one thread: in turn on the caller's
  at::set_num_threads(threads);
}
