#include "core/memory.h"

#include <sys/mman.h>

#include <cstdint>

#include <tbb/parallel_for.h>

namespace dimkit {

void PrefaultParallel(void* data, size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  constexpr size_t kPiece = size_t{2} << 20;
  if (bytes < 4 * kPiece) return;
  // madvise takes page-aligned starts; the partial pages at both ends fault on first write.
  const uintptr_t page = 4096;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + page - 1) & ~(page - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(page - 1);
  if (end <= begin) return;
  const size_t pieces = (end - begin + kPiece - 1) / kPiece;
  tbb::parallel_for(size_t{0}, pieces, [&](size_t k) {
    const uintptr_t a = begin + k * kPiece, b = std::min<uintptr_t>(end, a + kPiece);
    // Failure (an old kernel: EINVAL) only means the pages fault in later, as without this.
    madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
  });
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace dimkit
