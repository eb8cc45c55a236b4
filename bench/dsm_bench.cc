// DSM benchmarks (issue #27), each against a peer timed in the same run:
//   raster  : rasterisation throughput (points/s) of eval::DsmRasterizer, max and median, on
//             random points over a 4000 x 4000 grid; peer: the reference RasterizeNaive (a map of
//             sorted lists) on a tenth of the points.
//   lidar   : `dimkit dsm --lidar` on LAS tiles of P points in all (default 10^8, written once
//             into DIR, ~30 bytes a point), time and the child's peak RSS; peer: decoding the same
//             tiles with io::LasReader alone (the floor a streaming DSM can reach).
//   nk      : Nuth & Kaab on a 4000 x 4000 synthetic relief shifted by a known amount: iterations,
//             seconds, the error of the recovered shift; peer: one bilinear resampling of the grid
//             (what each iteration pays at least).
// Usage: dsm_bench [raster|lidar|nk|all] [points=100000000] [runs=3] [dir=/tmp/dimkit_dsm_bench]
#include <sys/resource.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "core/map_grid.h"
#include "eval/dsm.h"
#include "eval/dsm_coregistration.h"
#include "eval/resample.h"
#include "io/las.h"

namespace {
namespace fs = std::filesystem;
using dimkit::bench::Median;
using namespace dimkit;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double Relief(double x, double y) {
  return 300 + 40 * std::sin(x / 170.0) * std::cos(y / 230.0) + 25 * std::exp(-((x - 900) * (x - 900) + (y - 1300) * (y - 1300)) / 9e4) +
         6 * std::sin((x + 2 * y) / 37.0) + 0.02 * x;
}

void BenchRaster(int runs) {
  const size_t n = 20'000'000;
  MapGrid g;
  g.x0 = 600000, g.y0 = 6802000, g.resolution = 0.5, g.width = 4000, g.height = 4000;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 2000);
  std::vector<double> x(n), y(n), z(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = g.x0 + u(rng), y[i] = g.y0 - u(rng);
    z[i] = Relief(x[i] - g.x0, g.y0 - y[i]);
  }
  // Also in scan order (as a Lidar file delivers its points: along lines, line after line), the
  // usual case; random order is the worst for the caches.
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const int la = static_cast<int>((g.y0 - y[a]) / 2), lb = static_cast<int>((g.y0 - y[b]) / 2);
    return la != lb ? la < lb : x[a] < x[b];
  });
  std::vector<double> xo(n), yo(n), zo(n);
  for (size_t i = 0; i < n; ++i) xo[i] = x[order[i]], yo[i] = y[order[i]], zo[i] = z[order[i]];
  std::vector<size_t>().swap(order);
  for (int scan = 0; scan < 2; ++scan)
  for (auto s : {eval::CellStatistic::kMax, eval::CellStatistic::kMedian}) {
    const std::vector<double>& X = scan ? xo : x;
    const std::vector<double>& Y = scan ? yo : y;
    const std::vector<double>& Z = scan ? zo : z;
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      eval::DsmRasterizer raster(g, s);
      for (size_t b = 0; b < n; b += 1 << 20) {
        const size_t m = std::min<size_t>(1 << 20, n - b);
        raster.Add(X.data() + b, Y.data() + b, Z.data() + b, m);
      }
      const auto d = raster.Finish();
      t.push_back(Seconds(t0));
      if (!IsValid(d.height.At(2000, 2000))) std::printf("  (centre cell empty)\n");
    }
    std::printf("  rasterise %-6s, %-11s: %zu points on 4000 x 4000 cells: median %.2f s = %.1f M points/s\n",
                eval::CellStatisticName(s), scan ? "scan order" : "random", n, Median(t), n / 1e6 / Median(t));
  }
  const size_t m = n / 10;
  std::vector<double> xs(x.begin(), x.begin() + m), ys(y.begin(), y.begin() + m), zs(z.begin(), z.begin() + m);
  const auto t0 = std::chrono::steady_clock::now();
  const auto d = eval::RasterizeNaive(g, eval::CellStatistic::kMedian, xs, ys, zs);
  const double tn = Seconds(t0);
  std::printf("  peer RasterizeNaive median: %zu points: %.2f s = %.2f M points/s\n", m, tn, m / 1e6 / tn);
}

void BenchLidar(size_t points, int runs, const fs::path& dir, const std::string& dimkit) {
  const int tiles = 10;
  const double side = 2000;  // metres; 0.5 m cells -> 4000 x 4000
  fs::create_directories(dir / "tiles");
  const fs::path stamp = dir / ("tiles/points_" + std::to_string(points));
  if (!fs::exists(stamp)) {
    for (auto& e : fs::directory_iterator(dir / "tiles")) fs::remove(e.path());
    const auto t0 = std::chrono::steady_clock::now();
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> noise(0, 0.05);
    for (int k = 0; k < tiles; ++k) {
      // Tiles are strips of side / tiles metres in y.
      io::LasWriter w((dir / ("tiles/t" + std::to_string(k) + ".las")).string(), {});
      PointChunk c;
      const size_t per = points / tiles;
      for (size_t done = 0; done < per; done += 1 << 20) {
        const size_t m = std::min<size_t>(1 << 20, per - done);
        c.Resize(m);
        for (size_t i = 0; i < m; ++i) {
          const double lx = side * u(rng), ly = side / tiles * (k + u(rng));
          c.x[i] = 600000 + lx, c.y[i] = 6800000 + ly;
          const bool tree = std::sin(lx / 13) * std::cos(ly / 11) > 0.8;
          c.z[i] = Relief(lx, ly) + (tree ? 8 * u(rng) : 0) + noise(rng);
          c.return_number[i] = 1, c.number_of_returns[i] = 1, c.classification[i] = tree ? 5 : 2;
          c.intensity[i] = 100;
        }
        w.Write(c);
      }
      w.Close();
    }
    std::ofstream(stamp.string()) << points;
    std::printf("  wrote %d LAS tiles, %zu points, in %.0f s\n", tiles, points, Seconds(t0));
  }
  std::vector<double> peer, dsm;
  long rss = 0;
  for (int r = 0; r < runs; ++r) {
    {
      const auto t0 = std::chrono::steady_clock::now();
      double check = 0;
      for (int k = 0; k < tiles; ++k) {
        io::LasReader reader((dir / ("tiles/t" + std::to_string(k) + ".las")).string());
        PointChunk c;
        while (reader.Next(1 << 20, &c)) check += c.z.back();
      }
      peer.push_back(Seconds(t0));
      if (check == 0) std::printf("  (no points)\n");
    }
    const std::string cmd = dimkit + " dsm --lidar " + (dir / "tiles").string() + " --out " +
                            (dir / "lidar_dsm.tif").string() + " --resolution 0.5 --crs EPSG:2154 --fill 2 --quiet";
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = std::system(cmd.c_str());
    dsm.push_back(Seconds(t0));
    if (rc != 0) {
      std::printf("  dimkit dsm failed (%d): %s\n", rc, cmd.c_str());
      return;
    }
    struct rusage u {};
    getrusage(RUSAGE_CHILDREN, &u);
    rss = std::max(rss, u.ru_maxrss);
  }
  std::printf("  peer LasReader only: %zu points: median %.2f s = %.1f M points/s\n", points, Median(peer),
              points / 1e6 / Median(peer));
  std::printf("  dimkit dsm --lidar : median %.2f s = %.1f M points/s (%.2fx the peer), peak RSS %.0f MB "
              "(4000 x 4000 cells, max per cell)\n",
              Median(dsm), points / 1e6 / Median(dsm), Median(dsm) / Median(peer), rss / 1024.0);
}

void BenchNk(int runs) {
  MapGrid g;
  g.x0 = 0, g.y0 = 4000, g.resolution = 1, g.width = 4000, g.height = 4000;
  RasterF ref(g.width, g.height), dsm(g.width, g.height);
  const double sx = 1.7, sy = -2.3, sz = 0.8;
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i) {
      ref.At(i, j) = static_cast<float>(Relief(g.CentreX(i), g.CentreY(j)));
      dsm.At(i, j) = static_cast<float>(Relief(g.CentreX(i) - sx, g.CentreY(j) - sy) + sz);
    }
  const auto t = g.Geo().transform;
  auto sample = [&](double dx, double dy) {
    return eval::ResampleBilinear(dsm, t, {t[0] + dx, t[1], 0, t[3] + dy, 0, t[5]}, g.width, g.height);
  };
  std::vector<double> tn, tp;
  eval::NuthKaabResult r;
  for (int k = 0; k < runs; ++k) {
    auto t0 = std::chrono::steady_clock::now();
    const RasterF once = sample(0.3, 0.2);
    tp.push_back(Seconds(t0));
    t0 = std::chrono::steady_clock::now();
    r = eval::NuthKaab(sample, ref, 1, eval::NuthKaabOptions{});
    tn.push_back(Seconds(t0));
  }
  std::printf("  peer one bilinear resampling of 4000 x 4000: median %.2f s\n", Median(tp));
  std::printf("  Nuth & Kaab 4000 x 4000: median %.2f s (%.1fx the peer), %zu iterations, converged %d, "
              "error (%.3f, %.3f, %.3f) m of (%.1f, %.1f, %.1f)\n",
              Median(tn), Median(tn) / Median(tp), r.iterations.size(), r.converged, r.dx - sx, r.dy - sy,
              r.dz - sz, sx, sy, sz);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  const size_t points = argc > 2 ? std::stoull(argv[2]) : 100'000'000;
  const int runs = argc > 3 ? std::stoi(argv[3]) : 3;
  const fs::path dir = argc > 4 ? argv[4] : fs::temp_directory_path() / "dimkit_dsm_bench";
  const std::string dimkit = (fs::path(argv[0]).parent_path() / "../apps/dimkit").string();
  std::printf("dsm_bench %s (%d runs)\n", what.c_str(), runs);
  // The Lidar first: the child's peak RSS (getrusage of children) would otherwise count the
  // pages a fork shares with this process once it holds the other benches' data.
  if (what == "lidar" || what == "all") BenchLidar(points, runs, dir, dimkit);
  if (what == "raster" || what == "all") BenchRaster(runs);
  if (what == "nk" || what == "all") BenchNk(runs);
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  std::printf("  bench's own peak RSS %.0f MB\n", u.ru_maxrss / 1024.0);
  return 0;
}
