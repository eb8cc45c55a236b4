// Little-endian field access for the LAS and LAZ code (LAS is little-endian, and so is every
// machine dimkit targets: checked at compile time).
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace dimkit::io {

static_assert(std::endian::native == std::endian::little, "LAS I/O assumes little-endian");

template <typename T>
T GetLe(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename T>
void PutLe(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

// n consecutive 16-bit values (colours): from the bytes at p into v, and back.
inline void GetLe16(const uint8_t* p, uint16_t* v, size_t n) {
  for (size_t i = 0; i < n; ++i) v[i] = GetLe<uint16_t>(p + 2 * i);
}
inline void PutLe16(uint8_t* p, const uint16_t* v, size_t n) {
  for (size_t i = 0; i < n; ++i) PutLe<uint16_t>(p + 2 * i, v[i]);
}

}  // namespace dimkit::io
