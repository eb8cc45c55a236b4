// LAZ decoding speed against the LAS reader on the same points, medians of 5 runs:
//  - simple.laz (1065 points, point-wise v2 items, one chunk) and its LAS twin, read whole many
//    times in one thread: the decoder alone, not the disk;
//  - las_with_several_extra_byte_bloc.laz (697 721 points, format 8, layered v3, 14 chunks) with
//    1 and 2 decoding threads, against its LAS 1.4 twin written by ConvertLasTo14.
//   build/bench/laz_bench [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io/las.h"
#include "bench/bench_util.h"

namespace {
double PointsPerSecond(const std::string& path, int repeats, int threads = 1) {
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t points = 0;
  double sink = 0;
  dimkit::PointChunk c;
  for (int i = 0; i < repeats; ++i) {
    dimkit::io::LasReader r(path, threads);
    while (r.Next(50000, &c)) {
      points += c.Size();
      sink += c.z[0];
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (sink == 12345.678) std::printf(" ");
  return points / s;
}
using dimkit::bench::Median;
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
  const std::string big = root + "/laz/las_with_several_extra_byte_bloc.laz";
  if (!std::filesystem::exists(big)) return 0;
  const std::string twin = (std::filesystem::temp_directory_path() / "dimkit_laz_bench_twin.las").string();
  dimkit::io::ConvertLasTo14(big, twin);
  std::vector<double> one, two, plain;
  for (int run = 0; run < 5; ++run) {
    one.push_back(PointsPerSecond(big, 3, 1));
    two.push_back(PointsPerSecond(big, 3, 2));
    plain.push_back(PointsPerSecond(twin, 3, 1));
  }
  std::filesystem::remove(twin);
  std::printf("laz_bench: format 8 layered, 697721 points: %.2f M points/s (1 thread), %.2f M points/s "
              "(2 threads, x%.2f); its LAS twin %.2f M points/s (ratio to 2 threads %.1f); medians of 5 runs of 3 reads\n",
              Median(one) / 1e6, Median(two) / 1e6, Median(two) / Median(one), Median(plain) / 1e6,
              Median(plain) / Median(two));
}
