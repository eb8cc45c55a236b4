#include "gt/walls.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "core/memory.h"
#include "core/raster.h"

namespace dimkit::gt {
namespace {

constexpr int kSegments = 8;  // a column's image as a polyline: exact enough with distortion

bool IsVegetation(uint8_t c) { return c >= 3 && c <= 5; }

// Runs body(begin, end) over [0, n): in parallel for thread-safe cameras, else on this thread.
template <class F>
void ForRange(size_t n, bool parallel, F body) {
  if (!parallel) {
    body(size_t{0}, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); });
}

// Lowers (Min) or raises (Max) *cell to value when value is beyond it; safe under concurrency.
template <bool kMax>
void AtomicExtreme(float* cell, float value) {
  std::atomic_ref<float> a(*cell);
  float old = a.load(std::memory_order_relaxed);
  while ((kMax ? value > old : value < old) && !a.compare_exchange_weak(old, value, std::memory_order_relaxed)) {
  }
}
void AtomicMin(float* cell, float value) { AtomicExtreme<false>(cell, value); }
void AtomicMax(float* cell, float value) { AtomicExtreme<true>(cell, value); }

}  // namespace

WallStats RemoveBehindWalls(const ProjectedPoints& p, const Camera& cam, int width, int height, int margin,
                            const VisibilityOptions& o, std::vector<uint8_t>* keep) {
  const auto t0 = std::chrono::steady_clock::now();
  WallStats st;
  const size_t n = p.Size();
  const int w = width + 2 * margin, h = height + 2 * margin;
  const bool parallel = dynamic_cast<const PinholeCamera*>(&cam) != nullptr;
  auto pixel = [&](double u, double v, int* x, int* y) {
    *x = static_cast<int>(std::lround(u)) + margin;
    *y = static_cast<int>(std::lround(v)) + margin;
    return *x >= 0 && *y >= 0 && *x < w && *y < h;
  };

  // World height of every point (RPC values are heights already).
  std::vector<float> z;
  ResizeHuge(&z, n);
  if (cam.ValueIsHeight()) {
    std::copy(p.value.begin(), p.value.end(), z.begin());
  } else {
    ForRange(n, parallel, [&](size_t a, size_t b) {
      for (size_t i = a; i < b; ++i) z[i] = static_cast<float>(cam.Unproject(p.u[i], p.v[i], p.value[i]).z());
    });
  }
  struct Floor { float z = std::numeric_limits<float>::infinity(); size_t kept = 0; };
  const Floor fl = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 1 << 16), Floor(),
      [&](const tbb::blocked_range<size_t>& r, Floor f) {
        for (size_t i = r.begin(); i < r.end(); ++i)
          if ((*keep)[i]) { f.z = std::min(f.z, z[i]); ++f.kept; }
        return f;
      },
      [](Floor a, const Floor& b) { return Floor{std::min(a.z, b.z), a.kept + b.kept}; });
  if (fl.kept == 0) return st;
  const size_t kept = fl.kept;
  const float floor_z = fl.z - 1;  // columns reach below the lowest point: a point in front of a wall stays above it

  // Lowest kept point per cell of about one point spacing: finds drops (edges) and supporting
  // surfaces whatever the density. Column half-width: columns stand about one spacing apart along
  // an edge, so each covers half a spacing on either side.
  const double spacing = std::sqrt(static_cast<double>(w) * h / kept);
  const double cell = std::max(1.0, spacing);
  const int half_width = std::max(1, static_cast<int>(std::lround(0.5 * spacing)));
  const int cw = static_cast<int>(std::ceil(w / cell)) + 1, ch = static_cast<int>(std::ceil(h / cell)) + 1;
  Raster<float> low(cw, ch, std::numeric_limits<float>::infinity());
  auto cell_of = [&](double u, double v, int* x, int* y) {
    *x = static_cast<int>(std::floor((u + margin + 0.5) / cell));
    *y = static_cast<int>(std::floor((v + margin + 0.5) / cell));
    return *x >= 0 && *y >= 0 && *x < cw && *y < ch;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      int x, y;
      if ((*keep)[i] && cell_of(p.u[i], p.v[i], &x, &y)) AtomicMin(&low.At(x, y), z[i]);
    }
  });

  // Lowest point within 4 cells (the probes reach 3.2): a point above that by less than the drop
  // is no edge, and is passed over before any camera call (most roof points).
  const Raster<float> near_low = MinFilter(low, 4);

  Raster<float> wall(w, h, -std::numeric_limits<float>::infinity());
  std::atomic<uint64_t> edges{0};
  const float drop = static_cast<float>(o.wall_min_height_m);
  ForRange(n, parallel, [&](size_t a, size_t b) {
    uint64_t my_edges = 0;
    for (size_t i = a; i < b; ++i) {
      if (!(*keep)[i] || IsVegetation(p.cls[i]) || z[i] - floor_z < drop) continue;
      {
        int x, y;
        if (!cell_of(p.u[i], p.v[i], &x, &y) || near_low.At(x, y) >= z[i] - drop) continue;
      }
      const Eigen::Vector3d top = cam.Unproject(p.u[i], p.v[i], p.value[i]);
      Eigen::Vector3d foot_w = top, foot;
      foot_w.z() = floor_z;
      if (!cam.Project(foot_w, &foot)) continue;
      double dx = foot.x() - p.u[i], dy = foot.y() - p.v[i];
      const double len = std::hypot(dx, dy);
      if (len < 1) continue;  // seen end-on: the column hides nothing beyond its own pixel
      dx /= len;
      dy /= len;
      // Edge: something lower by `drop` within 3 cells toward the foot; support: the same
      // surface (within 0.5 m) in two or more cells on the other side.
      bool edge = false;
      int support = 0;
      for (int s = 1; s <= 3; ++s)
        for (int l = -1; l <= 1; ++l) {
          const double au = s * dx - l * dy, av = s * dy + l * dx;
          int x, y;
          if (cell_of(p.u[i] + au * cell, p.v[i] + av * cell, &x, &y) && low.At(x, y) < z[i] - drop) edge = true;
          if (cell_of(p.u[i] - au * cell, p.v[i] - av * cell, &x, &y) && std::abs(low.At(x, y) - z[i]) < 0.5f) ++support;
        }
      if (!edge || support < 2) continue;
      ++my_edges;
      // Draw the column: a polyline through kSegments + 1 projected heights, sampled every half
      // pixel, each sample widened across the column.
      Eigen::Vector3d prev(p.u[i], p.v[i], 0);
      double prev_z = z[i];
      for (int k = 1; k <= kSegments; ++k) {
        const double zk = z[i] - (z[i] - floor_z) * k / kSegments;
        Eigen::Vector3d Xk = top, img;
        Xk.z() = zk;
        if (!cam.Project(Xk, &img)) break;
        const double seg = std::hypot(img.x() - prev.x(), img.y() - prev.y());
        const int steps = std::max(1, static_cast<int>(std::ceil(2 * seg)));
        // A pixel spans up to 0.71 px of the column's image (half diagonal), over which the
        // column's height falls by this much: each pixel keeps the lowest height the column has
        // there, so a point in the pixel is only said to be behind where it is for sure.
        const double fall = (prev_z - zk) / std::max(seg, 1e-9) * 0.71;
        for (int s = 0; s < steps; ++s) {
          const double f = static_cast<double>(s) / steps;
          const double su = prev.x() + f * (img.x() - prev.x()), sv = prev.y() + f * (img.y() - prev.y());
          const float zc = static_cast<float>(prev_z + f * (zk - prev_z) - fall);
          for (int l = -half_width; l <= half_width; ++l) {
            int x, y;
            if (pixel(su - l * dy, sv + l * dx, &x, &y)) AtomicMax(&wall.At(x, y), zc);
          }
        }
        prev = img;
        prev_z = zk;
      }
    }
    edges += my_edges;
  });
  st.edge_points = edges;

  // Behind a wall: the column at the point's pixel is higher than the point by more than gap_m.
  const float gap = static_cast<float>(o.gap_m);
  std::atomic<uint64_t> removed{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<size_t>& r) {
    uint64_t mine = 0;
    for (size_t i = r.begin(); i < r.end(); ++i) {
      int x, y;
      if (!(*keep)[i] || !pixel(p.u[i], p.v[i], &x, &y)) continue;
      if (wall.At(x, y) > z[i] + gap) { (*keep)[i] = 0; ++mine; }
    }
    removed += mine;
  });
  st.removed = removed;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace dimkit::gt
