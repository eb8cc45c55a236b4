// LAS read throughput (issue: >= 20 M points/s for format 6).
//
// Writes a 10 M point LAS 1.4 / format 6 file once, then times, in the same run:
//  - the peer: reading the same bytes with fread into a buffer (what the disk / page cache
//    allows at best),
//  - dimkit's LasReader decoding every point (x, y, z doubles, intensity, returns, class).
// Prints medians of several runs and the ratio to the peer, plus peak RSS.
//
// Usage: las_read_bench [points=10000000] [runs=5] [dir=/tmp]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "io/las.h"
#include "bench/bench_util.h"

namespace {

using dimkit::bench::Median;

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  const size_t points = argc > 1 ? std::stoull(argv[1]) : 10'000'000;
  const int runs = argc > 2 ? std::stoi(argv[2]) : 5;
  const std::string dir = argc > 3 ? argv[3] : std::filesystem::temp_directory_path().string();
  const std::string path = dir + "/dimkit_las_bench.las";

  {
    dimkit::io::LasWriter writer(path, {});
    dimkit::PointChunk chunk;
    const size_t block = 1 << 20;
    for (size_t done = 0; done < points; done += block) {
      const size_t n = std::min(block, points - done);
      chunk.Resize(n);
      for (size_t i = 0; i < n; ++i) {
        const size_t k = done + i;
        chunk.x[i] = 600000 + (k % 4000) * 0.25;
        chunk.y[i] = 6800000 + (k / 4000) * 0.25;
        chunk.z[i] = 150 + (k % 97) * 0.1;
        chunk.intensity[i] = static_cast<uint16_t>(k);
        chunk.return_number[i] = 1;
        chunk.number_of_returns[i] = 1;
        chunk.classification[i] = 2;
      }
      writer.Write(chunk);
    }
    writer.Close();
  }
  const auto bytes = std::filesystem::file_size(path);

  std::vector<double> raw, decode;
  double checksum = 0;
  for (int r = 0; r < runs; ++r) {
    {
      std::vector<char> buf(30 << 20);
      auto t0 = std::chrono::steady_clock::now();
      std::FILE* f = std::fopen(path.c_str(), "rb");
      while (std::fread(buf.data(), 1, buf.size(), f) > 0) {}
      std::fclose(f);
      raw.push_back(Seconds(t0));
    }
    {
      auto t0 = std::chrono::steady_clock::now();
      dimkit::io::LasReader reader(path);
      dimkit::PointChunk chunk;
      while (reader.Next(1 << 20, &chunk)) checksum += chunk.x.back();
      decode.push_back(Seconds(t0));
    }
  }
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  const double mraw = Median(raw), mdec = Median(decode);
  std::printf("las_read_bench: %zu points, %.0f MB, %d runs (checksum %.1f)\n", points,
              bytes / 1e6, runs, checksum);
  std::printf("  peer fread only : median %.3f s  %.0f MB/s\n", mraw, bytes / 1e6 / mraw);
  std::printf("  dimkit LasReader: median %.3f s  %.1f M points/s  (%.2fx the fread time)\n", mdec,
              points / 1e6 / mdec, mdec / mraw);
  std::printf("  peak RSS        : %.0f MB\n", usage.ru_maxrss / 1024.0);
  std::filesystem::remove(path);
  return 0;
}
