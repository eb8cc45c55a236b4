// libFuzzer target for the COLMAP model reader, text (DIMKIT_FUZZ_COLMAP_TEXT) or binary. The
// input is the three files cameras, images and points3D: text parts separated by a line "%%";
// binary parts by the first two 32-bit little-endian lengths.
#include <cstring>

#include "io/colmap.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dimkit;
  fuzz::ResetScratch();
  std::vector<std::string> parts;
#ifdef DIMKIT_FUZZ_COLMAP_TEXT
  const char* ext = ".txt";
  parts = fuzz::SplitParts(data, size, 3);
#else
  const char* ext = ".bin";
  uint32_t len[2] = {0, 0};
  if (size >= 8) std::memcpy(len, data, 8);
  const std::string rest = size >= 8 ? std::string(reinterpret_cast<const char*>(data) + 8, size - 8) : std::string();
  const size_t a = std::min<size_t>(len[0], rest.size()), b = std::min<size_t>(len[1], rest.size() - a);
  parts = {rest.substr(0, a), rest.substr(a, b), rest.substr(a + b)};
#endif
  const char* names[3] = {"cameras", "images", "points3D"};
  for (int i = 0; i < 3; ++i)
    fuzz::WriteFile(std::string("model/") + names[i] + ext, reinterpret_cast<const uint8_t*>(parts[i].data()),
                    parts[i].size());
  fuzz::ExpectResultOrInputError([&] {
    const io::ColmapModel m = io::ReadColmapModel(fuzz::Scratch() + "/model");
    // What an import does next with every camera and image.
    for (const io::ColmapImage& im : m.images) {
      const auto c = m.cameras.find(im.camera_id);
      if (c != m.cameras.end()) (void)io::ColmapToPinhole(c->second, im, Similarity(), "fuzzed model");
    }
    (void)io::CheckColmapPointErrors(m, "fuzzed model");
  });
  return 0;
}
