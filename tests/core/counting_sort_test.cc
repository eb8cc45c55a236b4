#include "core/counting_sort.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

namespace dimkit {
namespace {

// Against std::stable_sort, for inputs small and large (one block and many), few keys and many,
// and with items left out (keys >= nkeys).
TEST(StableCountingSort, EqualsStableSort) {
  std::mt19937 rng(3);
  for (size_t n : {size_t{0}, size_t{1}, size_t{1000}, size_t{300000}, size_t{2000000}}) {
    for (uint32_t nkeys : {1u, 7u, 64u, 5000u}) {
      std::uniform_int_distribution<uint32_t> key(0, nkeys + nkeys / 4);  // some out of range
      std::vector<uint32_t> keys(n);
      for (auto& k : keys) k = key(rng);
      std::vector<uint32_t> order;
      std::vector<size_t> start;
      StableCountingSort(n, nkeys, [&](size_t i) { return keys[i]; }, &order, &start);
      std::vector<uint32_t> expect;
      for (uint32_t i = 0; i < n; ++i)
        if (keys[i] < nkeys) expect.push_back(i);
      std::stable_sort(expect.begin(), expect.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
      ASSERT_EQ(order, expect) << "n " << n << " keys " << nkeys;
      ASSERT_EQ(start.size(), nkeys + 1u);
      for (uint32_t k = 0; k < nkeys; ++k)
        for (size_t t = start[k]; t < start[k + 1]; ++t) ASSERT_EQ(keys[order[t]], k);
      ASSERT_EQ(start[nkeys], expect.size());
    }
  }
}

TEST(HugePageArena, AllocatesAlignedAndOwnsItsMemory) {
  HugePageArena arena;
  std::vector<void*> got;
  for (size_t bytes : {size_t{24}, size_t{1} << 20, size_t{70} << 20, size_t{8}}) {
    void* p = arena.Allocate(bytes, 16);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 16, 0u);
    EXPECT_TRUE(arena.Owns(p));
    std::fill_n(static_cast<char*>(p), bytes, 1);  // writable over its whole size
    got.push_back(p);
  }
  int on_heap = 0;
  EXPECT_FALSE(arena.Owns(&on_heap));
  {
    const ScopedArena scope(&arena);
    std::vector<int, ArenaAllocator<int>> v(1000, 7);
    EXPECT_TRUE(arena.Owns(v.data()));
  }
  std::vector<int, ArenaAllocator<int>> heap(10, 1);  // no arena: the heap
  EXPECT_FALSE(arena.Owns(heap.data()));
}

}  // namespace
}  // namespace dimkit
