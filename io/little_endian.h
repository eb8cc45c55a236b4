// Little-endian field access for the LAS and LAZ code (LAS is little-endian, and so is every
// machine dimkit targets: checked at compile time).
#pragma once

#include <bit>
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

}  // namespace dimkit::io
