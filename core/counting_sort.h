// Stable counting sort by small integer keys, in parallel: the input is cut into blocks, each
// block counts its keys, the offsets follow from the counts, then every block writes its items
// in order. The result is the same as one serial stable pass (tests/core/counting_sort_test.cc
// holds it to std::stable_sort), whatever the number of threads.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/memory.h"

namespace dimkit {

// Sorts the items 0 .. n-1 by key(i) in [0, nkeys); items whose key is >= nkeys are left out.
// On return (*start)[k] .. (*start)[k + 1] - 1 are the positions in *order of the items with
// key k, in increasing item order. key must be callable concurrently and give the same key
// every time.
template <class KeyFn>
void StableCountingSort(size_t n, uint32_t nkeys, KeyFn key, std::vector<uint32_t>* order,
                        std::vector<size_t>* start) {
  // Blocks of at least 64 K items; no more than the key count allows (each block has a count
  // per key, and the offsets are summed serially over blocks x keys).
  const size_t by_size = n / 65536;
  const size_t by_keys = std::max<size_t>(1, (n / 4) / std::max<uint32_t>(1, nkeys));
  const size_t blocks = std::clamp<size_t>(std::min(by_size, by_keys), 1, 64);
  // Keys are computed twice (count, then fill) rather than stored: a key is a division or two,
  // a stored key array is 4 bytes a point of fresh memory.
  std::vector<size_t> counts(blocks * (size_t{nkeys} + 1), 0);
  auto block_range = [&](size_t b, size_t* lo, size_t* hi) {
    *lo = n * b / blocks;
    *hi = n * (b + 1) / blocks;
  };
  tbb::parallel_for(size_t{0}, blocks, [&](size_t b) {
    size_t lo, hi;
    block_range(b, &lo, &hi);
    size_t* c = &counts[b * (size_t{nkeys} + 1)];
    for (size_t i = lo; i < hi; ++i) {
      ++c[std::min<uint32_t>(key(i), nkeys)];
    }
  });
  // Offsets: key-major, then block, so that the items of one key stay in item order.
  start->assign(size_t{nkeys} + 1, 0);
  size_t at = 0;
  for (uint32_t k = 0; k < nkeys; ++k) {
    (*start)[k] = at;
    for (size_t b = 0; b < blocks; ++b) {
      size_t& c = counts[b * (size_t{nkeys} + 1) + k];
      const size_t here = c;
      c = at;
      at += here;
    }
  }
  (*start)[nkeys] = at;
  ResizeHuge(order, at);
  tbb::parallel_for(size_t{0}, blocks, [&](size_t b) {
    size_t lo, hi;
    block_range(b, &lo, &hi);
    size_t* c = &counts[b * (size_t{nkeys} + 1)];
    for (size_t i = lo; i < hi; ++i) {
      const uint32_t k = key(i);
      if (k < nkeys) (*order)[c[k]++] = static_cast<uint32_t>(i);
    }
  });
}

}  // namespace dimkit
