// libFuzzer target for the PLY, PCD and XYZ readers (one executable per format: the extension
// is DIMKIT_FUZZ_EXT, set by scripts/fuzz): a header's counts are checked against the file before
// anything is allocated, so no input may reach the allocator with a count it does not hold.
#include "io/cloud_io.h"
#include "tests/fuzz/fuzz_util.h"

#ifndef DIMKIT_FUZZ_EXT
#error "DIMKIT_FUZZ_EXT (\".ply\", \".pcd\" or \".xyz\") must be defined"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dimkit::fuzz::ResetScratch();
  const std::string path = dimkit::fuzz::WriteFile(std::string("cloud") + DIMKIT_FUZZ_EXT, data, size);
  dimkit::fuzz::ExpectResultOrInputError([&] {
    (void)dimkit::io::ReadCloudHeader(path);
    const dimkit::PointCloud c = dimkit::io::ReadPointCloud(path);
    (void)c;
  });
  return 0;
}
