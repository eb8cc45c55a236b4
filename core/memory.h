// Memory helpers. Fresh pages are what large rasters spend their time on here (page faults on
// virtual machines cost microseconds each): large buffers ask for 2 MB pages where the kernel
// allows it (transparent huge pages in "madvise" mode).
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <string>
#include <vector>

namespace dimkit {

// Physical memory of this machine, bytes (8 GB when the system does not say).
int64_t TotalRamBytes();

// A ceiling on what one command may allocate, checked against its estimate before any work.
struct MemoryLimit {
  double max_gb = 0;  // GB; 0 = 80 % of the physical memory
  // InputError with the estimate and the limit when `estimate` bytes exceed it; `what` names
  // the work ("matching v02 with 4 queries").
  void Check(int64_t estimate, const std::string& what) const;
};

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

// Makes the pages of [data, data + bytes) present, faulting them in from several threads
// (MADV_POPULATE_WRITE on 2 MB pieces): the kernel's zeroing of fresh pages is most of what
// filling a new buffer costs here, and one thread does it at a fraction of the memory's speed.
// Buffers under 8 MB, and kernels without the advice (before Linux 5.14), are left alone.
void PrefaultParallel(void* data, size_t bytes);

// resize(n, value) on advised pages; a fresh tail is faulted in in parallel first, so that the
// (serial) fill only writes. Capacity grows at least twofold when it must grow, so that a vector
// grown chunk by chunk is not copied once per chunk.
template <class T>
void ResizeHuge(std::vector<T>* v, size_t n, const T& value = T()) {
  const size_t old = v->size();
  if (n > v->capacity()) ReserveHuge(v, std::max(n, 2 * v->capacity()));
  if (n > old) PrefaultParallel(v->data() + old, (n - old) * sizeof(T));
  v->resize(n, value);
}

// Chunks of 64 MB on advised pages, kept for reuse: a fresh page costs a kernel zeroing (about
// 1 ms per MB here), a reused one nothing. Thread-safe; frees everything when destroyed.
class ChunkPool {
 public:
  static constexpr size_t kHuge = size_t{2} << 20, kChunk = size_t{64} << 20;
  ChunkPool() = default;
  ChunkPool(const ChunkPool&) = delete;
  ChunkPool& operator=(const ChunkPool&) = delete;
  ~ChunkPool() {
    for (void* c : free_) std::free(c);
  }
  // A chunk of kChunk bytes (2 MB aligned).
  char* Take() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        void* c = free_.back();
        free_.pop_back();
        return static_cast<char*>(c);
      }
    }
    return NewChunk(kChunk);
  }
  void Give(char* chunk) {
    const std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(chunk);
  }
  static char* NewChunk(size_t size) {
    void* base = std::aligned_alloc(kHuge, size);
    if (base == nullptr) throw std::bad_alloc();
    madvise(base, size, MADV_HUGEPAGE);
    return static_cast<char*>(base);
  }

 private:
  std::mutex mutex_;
  std::vector<void*> free_;
};

// A bump allocator over 64 MB chunks on advised pages, released all at once (to `pool` when
// given, for the next arena, else to the system). For containers that grow by many mid-sized
// blocks and free them only at the end (CGAL's Compact_container: 7 M Delaunay faces fault
// about a gigabyte of fresh 4 KB pages otherwise, seconds on this VM).
class HugePageArena {
 public:
  explicit HugePageArena(ChunkPool* pool = nullptr) : pool_(pool) {}
  HugePageArena(const HugePageArena&) = delete;
  HugePageArena& operator=(const HugePageArena&) = delete;
  ~HugePageArena() {
    for (const Chunk& c : chunks_) {
      if (pool_ != nullptr && c.size == ChunkPool::kChunk) pool_->Give(c.base);
      else std::free(c.base);
    }
  }

  void* Allocate(size_t bytes, size_t align) {
    size_t at = (used_ + align - 1) & ~(align - 1);
    if (chunks_.empty() || at + bytes > chunks_.back().size) {
      constexpr size_t kHuge = ChunkPool::kHuge;
      const size_t size = std::max(ChunkPool::kChunk, (bytes + kHuge - 1) & ~(kHuge - 1));
      char* base = size == ChunkPool::kChunk && pool_ != nullptr ? pool_->Take() : ChunkPool::NewChunk(size);
      chunks_.push_back({base, size});
      at = 0;
    }
    used_ = at + bytes;
    return chunks_.back().base + at;
  }

  bool Owns(const void* p) const {
    for (const Chunk& c : chunks_)
      if (p >= c.base && p < c.base + c.size) return true;
    return false;
  }

  // The arena ArenaAllocator draws from on this thread (nullptr: the heap).
  static HugePageArena*& Current() {
    thread_local HugePageArena* current = nullptr;
    return current;
  }

 private:
  struct Chunk {
    char* base;
    size_t size;
  };
  ChunkPool* pool_;
  std::vector<Chunk> chunks_;
  size_t used_ = 0;
};

// Sets the thread's current arena for a scope.
class ScopedArena {
 public:
  explicit ScopedArena(HugePageArena* a) : previous_(HugePageArena::Current()) { HugePageArena::Current() = a; }
  ~ScopedArena() { HugePageArena::Current() = previous_; }
  ScopedArena(const ScopedArena&) = delete;
  ScopedArena& operator=(const ScopedArena&) = delete;

 private:
  HugePageArena* previous_;
};

// Standard allocator drawing from the thread's current arena, or the heap when none is set.
// Deallocation of arena memory is a no-op (the arena frees it); the container must be destroyed
// on the thread, and inside the scope, that allocated it.
template <class T>
struct ArenaAllocator {
  using value_type = T;
  ArenaAllocator() = default;
  template <class U>
  ArenaAllocator(const ArenaAllocator<U>&) {}  // NOLINT: rebinding is implicit by design
  T* allocate(size_t n) {
    if (HugePageArena* a = HugePageArena::Current()) return static_cast<T*>(a->Allocate(n * sizeof(T), alignof(T)));
    return static_cast<T*>(::operator new(n * sizeof(T)));
  }
  void deallocate(T* p, size_t) {
    const HugePageArena* a = HugePageArena::Current();
    if (a == nullptr || !a->Owns(p)) ::operator delete(p);
  }
  template <class U>
  bool operator==(const ArenaAllocator<U>&) const { return true; }
};

}  // namespace dimkit
