#pragma once
// The process heap: kept, and grown ahead of jobs that allocate and free many buffers, so that
// pages are not faulted in again and again (a page fault costs several µs on a virtual machine).
#include <cstddef>

namespace pointmaml {

/// Freed buffers stay in malloc's heap: rooms and blocks are buffers of tens of MB allocated and
/// freed per file, which glibc would otherwise map and unmap each time, faulting every page in
/// again (half of `prepare`'s time). Called once at start; a no-op off glibc.
void keep_freed_buffers();

/// Grows the heap by `bytes` (under keep_freed_buffers' 32 MB mapping threshold), backed by
/// transparent huge pages where the kernel allows it and touched once, then handed back to malloc:
/// the buffers a job allocates next reuse these pages instead of faulting 4 KB pages in one at a
/// time (`prepare` of the synthetic tree: 1,800 faults → 500, 104 → 90 ms). A no-op off glibc.
void warm_heap(size_t bytes);

}  // namespace pointmaml
