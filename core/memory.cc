#include "core/memory.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <iomanip>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace dimkit {

int64_t TotalRamBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? int64_t(pages) * size : int64_t(8) << 30;
}

void MemoryLimit::Check(int64_t estimate, const std::string& what) const {
  DIMKIT_REQUIRE(max_gb >= 0, "--max-memory: expected GB >= 0, got ", max_gb);
  const int64_t limit = max_gb > 0 ? int64_t(max_gb * 1e9) : TotalRamBytes() * 8 / 10;
  DIMKIT_REQUIRE(estimate <= limit, what, " needs about ", std::fixed, std::setprecision(2),
                 estimate / 1e9, " GB, more than --max-memory ", limit / 1e9,
                 " GB: use fewer views, a narrower --depth-range, more --levels, or raise --max-memory");
}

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
