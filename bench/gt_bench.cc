// GT speed and memory (issue: 10 M Lidar points into one 6000 x 4000 pinhole image, reprojection
// + all visibility passes + densification < 10 s on 2 cores, peak < 2 GB; scaling 1 M -> 10 M).
// "visibility" includes the wall test, also shown alone.
//
// Points are drawn on a procedural city heightfield (20 m blocks, buildings 0-30 m) under a
// nadir camera at 600 m (f = 6000 px, 10 cm GSD), so perspective produces real occlusions. Each
// size runs in a forked child (its own peak RSS). The peer, timed in the same child, is a naive
// per-pixel z-buffer (nearest point per pixel, no visibility filter). "cpu" is the CPU time of
// the whole GT run over both cores: total x cores / cpu is the parallel efficiency.
//
// Points come in acquisition order (scan lines, as in a LAS file) or, with "random", shuffled:
// every per-point raster access is then a cache miss, the worst case.
//
// Usage: gt_bench [sizes_in_millions=1,3,10] [runs=3] [scan|random]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "gt/pipeline.h"
#include "sim/random.h"

namespace {

double Height(double x, double y) {
  const int bx = static_cast<int>(std::floor(x / 20)), by = static_cast<int>(std::floor(y / 20));
  const double fx = x / 20 - bx, fy = y / 20 - by;
  if (fx < 0.25 || fy < 0.25) return 0;  // streets
  return 30 * dimkit::sim::ToUnit(dimkit::sim::Hash(7, bx, by));
}

// CPU seconds of this process, all threads (user + system): the work done, which a shared
// machine's stolen time does not inflate as it does wall time.
double CpuSeconds() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
}

struct Figures {
  double reproject, visibility, walls, select, densify, total, cpu, zbuffer;
  int passes;
  long peak_mb;
};

bool g_random_order = false;

Figures RunOnce(size_t n) {
  dimkit::PointCloud cloud;
  cloud.Reserve(n);
  if (g_random_order) {
    for (size_t i = 0; i < n; ++i) {
      const double x = -300 + 600 * dimkit::sim::ToUnit(dimkit::sim::Hash(1, i));
      const double y = -200 + 400 * dimkit::sim::ToUnit(dimkit::sim::Hash(2, i));
      cloud.PushBack(6e5 + x, 6.8e6 + y, 100 + Height(x, y), 2);
    }
  } else {
    // Acquisition order, as LAS files hold it: scan lines across the flight direction (y),
    // swept back and forth, points jittered by a third of the spacing.
    const double spacing = std::sqrt(600.0 * 400.0 / n);
    const size_t per_line = static_cast<size_t>(600 / spacing);
    for (size_t i = 0; i < n; ++i) {
      const size_t line = i / per_line, k = i % per_line, along = line % 2 ? per_line - 1 - k : k;
      const double jx = dimkit::sim::ToUnit(dimkit::sim::Hash(1, i)) - 0.5, jy = dimkit::sim::ToUnit(dimkit::sim::Hash(2, i)) - 0.5;
      const double x = -300 + (along + 0.5 + 0.66 * jx) * spacing, y = -200 + (line + 0.5 + 0.66 * jy) * spacing;
      cloud.PushBack(6e5 + x, 6.8e6 + y, 100 + Height(x, y), 2);
    }
  }
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const dimkit::PinholeCamera cam(6000, 4000, 6000, 6000, 2999.5, 1999.5, {}, R, {6e5, 6.8e6, 700});
  dimkit::MemoryPointStream stream(&cloud);
  const double cpu0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  const dimkit::gt::ImageGt g = dimkit::gt::ComputeImageGt(&stream, cam, dimkit::gt::GtOptions());
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = CpuSeconds() - cpu0;
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<uint8_t> all(g.points.Size(), 1);
  dimkit::gt::SelectionOptions zo;
  zo.window_radius_px = 0;
  const auto zb = dimkit::gt::SelectClosest(g.points, all, 6000, 4000, 1.0 / 6000, zo);
  const double zbuffer = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  (void)zb;
  if (getenv("GT_BENCH_PASSES")) std::fprintf(stderr, "walls: edge points %lu removed %lu\n", (unsigned long)g.walls.edge_points, (unsigned long)g.walls.removed);
  if (getenv("GT_BENCH_PASSES")) for (const auto& p : g.visibility.passes) std::fprintf(stderr, "pass: evaluated %lu searched %lu removed %lu %.2fs\n", (unsigned long)p.evaluated, (unsigned long)p.searched, (unsigned long)p.removed, p.seconds);
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return {g.stats["reproject"]["seconds"], g.stats["visibility"]["seconds"], g.walls.seconds,
          g.stats["selection"]["seconds"], g.stats["densify"]["seconds"], total, cpu, zbuffer,
          static_cast<int>(g.visibility.passes.size()), ru.ru_maxrss / 1024};
}

Figures InChild(size_t n) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const Figures f = RunOnce(n);
    if (write(fds[1], &f, sizeof(f)) != sizeof(f)) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  Figures f{};
  if (read(fds[0], &f, sizeof(f)) != sizeof(f)) std::abort();
  waitpid(pid, nullptr, 0);
  close(fds[0]);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<size_t> sizes = {1, 3, 10};
  if (argc > 1) {
    sizes.clear();
    std::stringstream s(argv[1]);
    for (std::string t; std::getline(s, t, ',');) sizes.push_back(std::stoul(t));
  }
  const int runs = argc > 2 ? std::stoi(argv[2]) : 3;
  g_random_order = argc > 3 && std::string(argv[3]) == "random";
  std::printf("gt_bench: one 6000x4000 nadir image, points in %s order, medians of %d runs (seconds)\n",
              g_random_order ? "random" : "acquisition", runs);
  std::printf("%9s %9s %10s %8s %8s %8s %8s %8s | %9s %6s %8s\n", "points", "reproject", "visibility",
              "(walls)", "select", "densify", "total", "cpu", "z-buffer", "passes", "peak MB");
  for (size_t m : sizes) {
    std::vector<Figures> all;
    for (int r = 0; r < runs; ++r) all.push_back(InChild(m * 1000000));
    std::sort(all.begin(), all.end(), [](const Figures& a, const Figures& b) { return a.total < b.total; });
    const Figures& f = all[all.size() / 2];
    std::printf("%8zuM %9.2f %10.2f %8.2f %8.2f %8.2f %8.2f %8.2f | %9.2f %6d %8ld\n", m, f.reproject,
                f.visibility, f.walls, f.select, f.densify, f.total, f.cpu, f.zbuffer, f.passes, f.peak_mb);
  }
  return 0;
}
