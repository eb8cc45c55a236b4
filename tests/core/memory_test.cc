#include "core/memory.h"

#include <cstdint>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

namespace dimkit {
namespace {

// ResizeHuge grows in steps: old elements kept, each new tail filled with the value asked for,
// also past the size where the tail is faulted in in parallel first (8 MB).
TEST(ResizeHuge, KeepsContentsAndFillsTheTail) {
  std::vector<uint32_t> v;
  ResizeHuge(&v, 1000, 7u);
  std::iota(v.begin(), v.end(), 0u);
  ResizeHuge(&v, size_t{6} << 20, 9u);  // 24 MB: reallocated, prefaulted
  ASSERT_EQ(v.size(), size_t{6} << 20);
  for (uint32_t i = 0; i < 1000; ++i) ASSERT_EQ(v[i], i);
  for (size_t i = 1000; i < v.size(); ++i) ASSERT_EQ(v[i], 9u) << i;
  // Growing step by step does not reallocate at every step.
  std::vector<uint32_t> g;
  int reallocations = 0;
  for (size_t n = 1000; n <= 1000000; n += 1000) {
    const uint32_t* before = g.data();
    ResizeHuge(&g, n, 1u);
    reallocations += g.data() != before;
  }
  EXPECT_LE(reallocations, 12);
  ResizeHuge(&v, 10);  // shrinking keeps the head
  ASSERT_EQ(v.size(), 10u);
  EXPECT_EQ(v[9], 9u);
}

// Prefaulting changes no byte, on an unaligned range inside a larger buffer.
TEST(PrefaultParallel, ChangesNothing) {
  std::vector<uint8_t> buffer(size_t{40} << 20);
  for (size_t i = 0; i < buffer.size(); i += 4093) buffer[i] = static_cast<uint8_t>(i * 31);
  PrefaultParallel(buffer.data() + 12345, buffer.size() - 2 * 12345);
  PrefaultParallel(buffer.data(), 100);  // too small: nothing to do
  for (size_t i = 0; i < buffer.size(); ++i)
    ASSERT_EQ(buffer[i], i % 4093 == 0 ? static_cast<uint8_t>(i * 31) : 0) << i;
}

}  // namespace
}  // namespace dimkit
