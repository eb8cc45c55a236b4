// Writes the training scenes of bench/stereo_train.h (never the held-out ones) as training
// tiles in `dimkit export-pairs`' layout, for tools/train/train.py: OUT/<dataset>/index.csv and
// OUT/<dataset>/<scene>/full/{left,right}.tif (8-bit grey), disparity.tif (float32, NaN
// unknown), occlusion.tif (1 where the left-right check of the two truth maps fails, where the
// dataset has both). One folder per dataset, so train.py --balance-folders weighs datasets alike.
//
//   build/bench/stereo_train_export OUT
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "bench/stereo_train.h"
#include "io/raster_io.h"

using namespace dimkit;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: stereo_train_export OUT\n");
    return 2;
  }
  const std::string data = bench::SharedData(DIMKIT_SOURCE_DIR);
  if (data.empty()) {
    std::fprintf(stderr, "stereo_train_export: no ../shared/data/stereo-train (set DIMKIT_SHARED)\n");
    return 2;
  }
  const fs::path out = argv[1];
  std::map<std::string, std::vector<std::string>> index;
  for (const bench::RealScene& s : bench::RealScenes()) {
    if (s.held_out) continue;
    const bench::RealPair p = bench::LoadRealPair(data, s);
    const int W = p.left.Width(), H = p.left.Height();
    const fs::path dir = out / s.dataset / s.scene / "full";
    fs::create_directories(dir);
    Image8 l(W, H), r(W, H), occ(W, H, 0);
    for (size_t i = 0; i < l.Size(); ++i) {
      l.Data()[i] = uint8_t(std::clamp(std::lround(p.left.Data()[i]), 0L, 255L));
      r.Data()[i] = uint8_t(std::clamp(std::lround(p.right.Data()[i]), 0L, 255L));
    }
    int64_t known = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float d = p.disparity.At(x, y);
        if (!std::isfinite(d)) continue;
        ++known;
        if (p.disparity_right.Empty()) continue;
        const int xr = int(std::lround(x - d));
        const float dr = xr >= 0 && xr < W ? p.disparity_right.At(xr, y) : NAN;
        occ.At(x, y) = !(std::isfinite(dr) && std::abs(dr - d) <= 1);
      }
    io::WriteImage8((dir / "left.tif").string(), l);
    io::WriteImage8((dir / "right.tif").string(), r);
    io::WriteFloatGeoTiff((dir / "disparity.tif").string(), p.disparity);
    io::WriteImage8((dir / "occlusion.tif").string(), occ);
    char row[256];
    std::snprintf(row, sizeof row, "%s,full,%d,%d,%.4f", s.scene.c_str(), W, H, double(known) / (double(W) * H));
    index[s.dataset].push_back(row);
    std::printf("%s/%s: %dx%d, %.1f %% known\n", s.dataset.c_str(), s.scene.c_str(), W, H, 100.0 * known / (double(W) * H));
  }
  for (const auto& [dataset, rows] : index) {
    std::ofstream f(out / dataset / "index.csv");
    f << "pair,tile,width,height,valid_share\n";
    for (const std::string& r : rows) f << r << "\n";
  }
  return 0;
}
