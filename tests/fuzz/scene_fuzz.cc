// libFuzzer target for the scene manifest (DIMKIT_FUZZ_SCENE) or a camera JSON: JSON that cannot
// be held (overflow, NaN, duplicate keys), a wrong type or a missing field must be an InputError
// naming the file and the field, never a raw nlohmann::json exception.
#include "io/scene_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dimkit;
  fuzz::ResetScratch();
  fuzz::ExpectResultOrInputError([&] {
#ifdef DIMKIT_FUZZ_SCENE
    const std::string path = fuzz::WriteFile("scene.json", data, size);
    const Scene s = io::ReadScene(path);
    (void)s;
#else
    const std::string path = fuzz::WriteFile("camera.json", data, size);
    (void)io::ReadCamera(path, "");
#endif
  });
  return 0;
}
