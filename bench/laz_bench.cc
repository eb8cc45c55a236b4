// LAZ decoding speed against the LAS reader on the same points: ../shared/data/lidar's
// simple.laz (1065 points, LASzip v2 items) and its LAS twin, each read whole many times in one
// thread; medians of 5 runs. The files are small, so this measures the decoder, not the disk.
//   build/bench/laz_bench [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io/las.h"

namespace {
double PointsPerSecond(const std::string& path, int repeats) {
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t points = 0;
  double sink = 0;
  dimkit::PointChunk c;
  for (int i = 0; i < repeats; ++i) {
    dimkit::io::LasReader r(path);
    while (r.Next(50000, &c)) {
      points += c.Size();
      sink += c.z[0];
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (sink == 12345.678) std::printf(" ");
  return points / s;
}
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 3000;
  const std::string root = std::string(DIMKIT_SOURCE_DIR) + "/../shared/data/lidar";
  if (!std::filesystem::exists(root + "/laz/simple.laz")) {
    std::printf("laz_bench: %s/laz/simple.laz is absent: nothing to measure\n", root.c_str());
    return 0;
  }
  std::vector<double> laz, las;
  for (int run = 0; run < 5; ++run) {
    laz.push_back(PointsPerSecond(root + "/laz/simple.laz", repeats));
    las.push_back(PointsPerSecond(root + "/simple.las", repeats));
  }
  std::printf("laz_bench: simple.laz %.2f M points/s, simple.las %.2f M points/s (LAS reader), ratio %.2f; "
              "1 thread, medians of 5 runs of %d reads\n",
              Median(laz) / 1e6, Median(las) / 1e6, Median(las) / Median(laz), repeats);
}
