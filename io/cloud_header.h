// PLY and PCD headers checked against the file before PCL reads it: PCL trusts a header's counts
// and allocates (or loops) for them, so `element vertex 1000000000` over 100 bytes ran to 3 GB
// and a negative count threw std::bad_alloc. InputError naming the file and the header line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dimkit::io {

void CheckPlyHeader(const std::string& path);
void CheckPcdHeader(const std::string& path);

// A PCD header, checked as CheckPcdHeader does.
struct PcdHeader {
  struct Field {
    std::string name;
    int size = 0;        // bytes of one value: 1, 2, 4, 8
    char type = 'F';     // I (signed), U (unsigned), F (float)
    int count = 1;       // values per point
    uint64_t offset = 0; // bytes from the start of a point (binary layout)
  };
  std::vector<Field> fields;
  uint64_t points = 0, point_bytes = 0, values = 0;  // values: per point, all fields' counts
  std::string data;          // ascii | binary | binary_compressed
  uint64_t data_offset = 0;  // where the data starts, bytes from the start of the file
};
PcdHeader ReadPcdHeader(const std::string& path);

}  // namespace dimkit::io
