#pragma once
// parallel_for over independent items (rooms, blocks); the first exception is rethrown.
#include <cstdint>
#include <functional>

namespace pointmaml {

/// Number of worker threads to use: `requested` if positive, else all hardware threads.
int resolve_threads(int requested);

/// Calls fn(i) for i in [0, n) on up to `threads` threads (0: all cores). Items are handed out
/// dynamically; if any call throws, no new items start and the first exception is rethrown.
void parallel_for(int64_t n, int threads, const std::function<void(int64_t)>& fn);

}  // namespace pointmaml
