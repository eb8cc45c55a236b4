// Feature-network speed (issue #26): seconds per megapixel of features for each model given,
// through FeatureNetwork::Compute as the matcher runs it, on a real image when ../shared is
// there (Middlebury venus, else a synthetic texture), at the default scene's size and larger.
// Several tile budgets show what the recomputed overlap costs. Median of `runs`; peak RSS.
//
//   build/bench/feature_bench MODEL.json [MODEL.json...] [--runs 3] [--size 768x576]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/grey_io.h"
#include "io/scene_io.h"
#include "io/raster_io.h"
#include "bench/bench_util.h"
#include "matching/learned.h"

using namespace dimkit;
using dimkit::bench::Median;
namespace fs = std::filesystem;

namespace {

RasterF Image(int W, int H, std::string* what) {
  const fs::path teddy = fs::path(DIMKIT_SOURCE_DIR) / ".." / "shared" / "data" / "middlebury" / "venus" / "im2.ppm";
  RasterF out(W, H);
  if (fs::exists(teddy)) {
    const RasterF src = io::ReadGrey(teddy.string(), io::ReadGreyRange(teddy.string(), RadiometryOptions()));
    for (int y = 0; y < H; ++y)  // tiled by mirroring to the size asked for
      for (int x = 0; x < W; ++x) {
        int sx = x % (2 * src.Width()), sy = y % (2 * src.Height());
        if (sx >= src.Width()) sx = 2 * src.Width() - 1 - sx;
        if (sy >= src.Height()) sy = 2 * src.Height() - 1 - sy;
        out.At(x, y) = src.At(sx, sy);
      }
    *what = "real: Middlebury venus im2.ppm (mirrored to size)";
  } else {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) out.At(x, y) = float((x * 37 + y * 91 + (x * y) % 53) % 255);
    *what = "synthetic texture (no ../shared)";
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> models;
  int runs = 3, W = 768, H = 576;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--size") && i + 1 < argc) std::sscanf(argv[++i], "%dx%d", &W, &H);
    else models.push_back(argv[i]);
  }
  if (models.empty()) {
    std::fprintf(stderr, "usage: feature_bench MODEL.json [MODEL.json...] [--runs N] [--size WxH]\n");
    return 2;
  }
  std::string what;
  const RasterF image = Image(W, H, &what);
  std::printf("image %dx%d, %s; median of %d\n", W, H, what.c_str(), runs);
  std::printf("%-40s %12s %14s %10s %8s\n", "model", "tile budget", "tiles", "s/Mpx", "x pixels");
  for (const std::string& m : models) {
    const nlohmann::json j = io::ReadJsonFile(m);
    const matching::ModelSpec spec = matching::ModelSpec::FromJson(j, m);
    matching::FeatureNetwork net(spec, io::ReadTextFile((fs::path(m).parent_path() / j["features"].get<std::string>()).string()), m);
    for (int64_t budget : {int64_t(spec.tile) * spec.tile, int64_t(1) << 20, int64_t(3) << 19}) {
      net.SetMaxTilePixels(budget);
      const auto t = net.Tiles(W, H);
      std::vector<double> s;
      net.Compute(image, false);  // warm-up (OpenCV DNN allocates per input size)
      for (int r = 0; r < runs; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        net.Compute(image, false);
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      const std::string name = fs::path(m).parent_path().filename().string();
      std::printf("%-40s %12lld %6dx%d@%dx%d %10.2f %8.2f\n", name.c_str(), (long long)budget, t.nx, t.ny, t.width, t.height,
                  Median(s) / (W * H / 1e6), double(t.nx) * t.ny * t.width * t.height / (double(W) * H));
    }
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak RSS %.2f GB\n", ru.ru_maxrss / 1e6);
  return 0;
}
