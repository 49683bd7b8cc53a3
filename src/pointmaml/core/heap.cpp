#include "pointmaml/core/heap.h"

#ifdef __GLIBC__
#include <malloc.h>
#include <sys/mman.h>
#endif

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace pointmaml {

namespace {
constexpr size_t kMappingThreshold = size_t{32} << 20;
constexpr size_t kHugePage = size_t{2} << 20;
}  // namespace

void keep_freed_buffers() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMappingThreshold));
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

void warm_heap(size_t bytes) {
#ifdef __GLIBC__
  if (bytes == 0 || bytes + kHugePage >= kMappingThreshold) return;  // a mapped block would be returned on free
  auto* p = static_cast<char*>(std::malloc(bytes + kHugePage));
  if (p == nullptr) return;
  const auto from = (reinterpret_cast<uintptr_t>(p) + kHugePage - 1) & ~(kHugePage - 1);
  ::madvise(reinterpret_cast<void*>(from), bytes, MADV_HUGEPAGE);  // best effort: fails harmlessly where THP is off
  std::memset(p, 0, bytes + kHugePage);
  std::free(p);
#else
  (void)bytes;
#endif
}

}  // namespace pointmaml
