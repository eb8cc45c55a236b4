// Memory helpers. Fresh pages are what large rasters spend their time on here (page faults on
// virtual machines cost microseconds each): large buffers ask for 2 MB pages where the kernel
// allows it (transparent huge pages in "madvise" mode).
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dimkit {

inline void AdviseHugePages(const void* data, size_t bytes) {
  constexpr uintptr_t kHuge = 2u << 20;
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Capacity for n elements on advised pages, nothing touched (for vectors filled by push_back):
// the first touch then faults 2 MB pages. On this VM a 4 KB fault costs ~2.7 ms per MB filled,
// a huge page ~0.1 ms per MB, and a 10 M point GT run fills over a gigabyte.
template <class T>
void ReserveHuge(std::vector<T>* v, size_t n) {
  if (v->capacity() >= n) return;
  std::vector<T> fresh;
  fresh.reserve(n);
  AdviseHugePages(fresh.data(), n * sizeof(T));
  fresh.assign(v->begin(), v->end());
  v->swap(fresh);
}

// resize(n, value) on advised pages.
template <class T>
void ResizeHuge(std::vector<T>* v, size_t n, const T& value = T()) {
  ReserveHuge(v, n);
  v->resize(n, value);
}

}  // namespace dimkit
