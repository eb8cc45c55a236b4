// libFuzzer target for the Metashape camera XML reader, read and converted as
// `dimkit import metashape` does (local chunk, no CRS).
#include "io/metashape.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dimkit;
  fuzz::ResetScratch();
  const std::string path = fuzz::WriteFile("cameras.xml", data, size);
  fuzz::ExpectResultOrInputError([&] {
    const io::MetashapeChunk chunk = io::ReadMetashapeCameras(path);
    for (const io::MetashapeCamera& c : chunk.cameras)
      if (c.enabled && c.transform) (void)io::MetashapeToPinhole(chunk, c, Similarity(), "");
  });
  return 0;
}
