// dimkit's own PCD reader (ascii, binary, binary_compressed): x, y, z and, when present,
// intensity. PCL's reader misparsed hostile headers and data into crashes and allocations of
// garbage sizes (fuzzing, issue #25), so PCD files never reach it; PCL still writes them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/point_cloud.h"

namespace dimkit::io {

// InputError naming the file and what was wrong (header line, point, compressed stream).
// Points whose x, y or z is not finite (PCL's "no point") are skipped.
PointCloud ReadPcd(const std::string& path);

// LZF decompression (the format of PCD's binary_compressed): exactly `out_size` bytes from `in`;
// false when the stream is corrupt (a reference before the start, a run past either end) or
// does not yield exactly `out_size` bytes.
bool LzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size);

}  // namespace dimkit::io
