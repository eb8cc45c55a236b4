// Evaluation speed and memory (issue: 10000 x 10000 float pair with a mask, < 3 s, < 2.5 GB).
//
// Writes a prediction, a GT and a mask as GeoTIFFs once (uncompressed and tiled, as large
// rasters usually are; written in row blocks), then, each in a forked child so that peak RSS is
// the run's own:
//  - dimkit: eval::Evaluate streaming the files by row blocks (what `dimkit eval` does),
//  - peer: the naive reference (whole rasters in memory, full sorts for the medians).
// Prints medians over runs, the speed ratio and each run's peak RSS.
//
// Usage: eval_bench [size=10000] [runs=3] [dir=/tmp]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gdal_priv.h>

#include "eval/metrics.h"
#include "io/raster_io.h"
#include "bench/bench_util.h"

namespace {

void WriteBig(const std::string& path, int n, int kind) {
  if (std::filesystem::exists(path)) return;
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  const char* opts[] = {"TILED=YES", "BIGTIFF=YES", nullptr};
  GDALDataset* d = drv->Create(path.c_str(), n, n, 1, kind == 2 ? GDT_Byte : GDT_Float32,
                               const_cast<char**>(opts));
  std::vector<float> row(static_cast<size_t>(n) * 256);
  for (int y = 0; y < n; y += 256) {
    const int rows = std::min(256, n - y);
    for (int r = 0; r < rows; ++r)
      for (int x = 0; x < n; ++x) {
        const uint64_t h = (static_cast<uint64_t>(y + r) * 2654435761u) ^ (x * 40503u);
        float& v = row[static_cast<size_t>(r) * n + x];
        const float gt = 100 + 0.001f * x + 0.002f * (y + r);
        if (kind == 0) v = gt;                                          // GT
        else if (kind == 1) v = (h % 50 == 0) ? NAN : gt + ((h % 1000) / 1000.0f - 0.5f) * 0.4f;
        else v = (h % 7 == 0) ? 0 : 255;                                // mask
      }
    if (d->GetRasterBand(1)->RasterIO(GF_Write, 0, y, n, rows, row.data(), n, rows, GDT_Float32, 0, 0) != CE_None)
      std::abort();
  }
  GDALClose(d);
}

struct Outcome {
  double seconds;
  long peak_mb;
  double mae;
};

template <typename F>
Outcome InChild(F&& work) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const double mae = work();
    if (write(fds[1], &mae, sizeof(mae)) != sizeof(mae)) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double mae = NAN;
  if (read(fds[0], &mae, sizeof(mae)) != sizeof(mae)) mae = NAN;
  close(fds[0]);
  return {s, ru.ru_maxrss / 1024, mae};
}

using dimkit::bench::Median;

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::stoi(argv[1]) : 10000;
  const int runs = argc > 2 ? std::stoi(argv[2]) : 3;
  const std::string dir = argc > 3 ? argv[3] : "/tmp";
  dimkit::io::EnsureGdal();
  const std::string gt = dir + "/dimkit_eval_bench_gt_" + std::to_string(n) + ".tif";
  const std::string pred = dir + "/dimkit_eval_bench_pred_" + std::to_string(n) + ".tif";
  const std::string mask = dir + "/dimkit_eval_bench_mask_" + std::to_string(n) + ".tif";
  WriteBig(gt, n, 0);
  WriteBig(pred, n, 1);
  WriteBig(mask, n, 2);
  dimkit::eval::EvalOptions o;
  o.gsd = 0.08;

  std::vector<double> times;
  Outcome last{};
  for (int r = 0; r < runs; ++r) {
    last = InChild([&] {
      auto p = dimkit::io::OpenRasterSource(pred), g = dimkit::io::OpenRasterSource(gt),
           m = dimkit::io::OpenRasterSource(mask);
      const auto res = dimkit::eval::Evaluate(*p, *g, {{"mask", m.get()}}, o);
      return *res.Headline().mae;
    });
    times.push_back(last.seconds);
  }
  const Outcome peer = InChild([&] {
    const dimkit::RasterF p = dimkit::io::ReadFloatRaster(pred), g = dimkit::io::ReadFloatRaster(gt),
                          m = dimkit::io::ReadFloatRaster(mask);
    return *dimkit::eval::EvaluateNaive(p.Vector(), g.Vector(), &m.Vector(), o).mae;
  });
  const double med = Median(times);
  std::printf("eval_bench: %dx%d float pair + mask, %d runs\n", n, n, runs);
  std::printf("  dimkit Evaluate (streaming files): median %.2f s, peak RSS %ld MB, mae %.6f\n", med,
              last.peak_mb, last.mae);
  std::printf("  peer naive (whole rasters, sorts): %.2f s, peak RSS %ld MB, mae %.6f\n", peer.seconds,
              peer.peak_mb, peer.mae);
  std::printf("  speed ratio peer / dimkit: %.2fx; memory ratio %.2fx\n", peer.seconds / med,
              static_cast<double>(peer.peak_mb) / last.peak_mb);
  return 0;
}
