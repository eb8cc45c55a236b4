// libFuzzer target for the MicMac reader: an Ori- folder holding one Orientation XML and one
// calibration XML (the two parts of the input, separated by a line "%%"), read and converted
// as `dimkit import micmac` does.
#include "io/micmac.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dimkit;
  fuzz::ResetScratch();
  const std::vector<std::string> parts = fuzz::SplitParts(data, size, 2);
  fuzz::WriteFile("Ori-F/Orientation-a.tif.xml", reinterpret_cast<const uint8_t*>(parts[0].data()), parts[0].size());
  fuzz::WriteFile("Ori-F/AutoCal_Foc-1_Cam-fuzz.xml", reinterpret_cast<const uint8_t*>(parts[1].data()),
                  parts[1].size());
  fuzz::ExpectResultOrInputError([&] {
    for (const io::MicmacOrientation& o : io::ReadMicmacOrientations(fuzz::Scratch() + "/Ori-F")) {
      (void)io::MicmacToPinhole(o, Similarity());
      (void)io::CheckMicmacVerif(o);
    }
  });
  return 0;
}
