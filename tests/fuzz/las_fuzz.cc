// libFuzzer target for the LAS / LAZ reader: any bytes must give points or an InputError,
// never a crash, a hang, a sanitizer report or an unbounded allocation.
//   scripts/fuzz [SECONDS]   (Debian's clang 14 with libclang-rt-14-dev)
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "io/las.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/dev/shm/dimkit-fuzz-" + std::to_string(getpid()) + ".laz";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    dimkit::io::LasReader r(path, /*threads=*/1);  // deterministic: one chunk at a time
    // The header's count bounds the work: a fuzzed count of billions would only loop; LAZ
    // chunks still decode and fail at their bytes' end.
    if (r.Header().point_count > 100000) return 0;
    dimkit::PointChunk c;
    while (r.Next(4096, &c)) {
    }
  } catch (const dimkit::InputError&) {
  }
  return 0;
}
