// The record readers of a chunk, one per compressor: point-wise (compressors 1 and 2, items
// one after another per point) and layered (compressor 3, every field group a layer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "io/laz.h"

namespace dimkit::io::laz {

void DecodePointwiseChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                          const std::string& name);
void DecodeLayeredChunk(const LazInfo& info, const uint8_t* data, size_t size, size_t count, uint8_t* records,
                        const std::string& name);

}  // namespace dimkit::io::laz
