// Memory helpers. Fresh pages are what large rasters spend their time on here (page faults on
// virtual machines cost microseconds each): large buffers ask for 2 MB pages where the kernel
// allows it (transparent huge pages in "madvise" mode).
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>

namespace dimkit {

inline void AdviseHugePages(const void* data, size_t bytes) {
  constexpr uintptr_t kHuge = 2u << 20;
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

}  // namespace dimkit
