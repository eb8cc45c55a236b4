// Multi-view matching at scale: a W x H reference (default 4000 x 3000) and 5 queries over an
// exact textured plane with distorted pinhole cameras, ~128 hypotheses at full resolution.
// Prints per level: hypotheses, envelope, cost cells/s of the sweep, path-cells/s of SGM; the
// whole time, the peak RSS, and the error against the known depth. The peer, in the same run:
// a naive sweep (NCC summed window by window, no box filters, no tiles) over a 256 x 256 crop
// with the same queries and hypotheses, as cells/s.
//
//   build/bench/match_bench [width height]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <tbb/parallel_for.h>

#include "matching/pyramid.h"
#include "sim/plane_scene.h"

using namespace dimkit;

namespace {

double Seconds(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Naive NCC over (2r+1)^2 of the reference against the query sampled bilinearly at the exact
// projections, mean over queries: what PlaneSweep computes, written without any of its tricks.
int64_t NaiveSweep(const RasterF& ref, const Camera& rc, const std::vector<matching::View>& qs,
                   const matching::Hypotheses& hyp, int x0, int y0, int size, int r) {
  int64_t cells = 0;
  std::vector<float> best(size_t(size) * size, 2.f);
  tbb::parallel_for(0, size, [&](int j) {
    std::vector<float> win((2 * r + 1) * (2 * r + 1));
    for (int i = 0; i < size; ++i)
      for (int d = 0; d < hyp.count; ++d) {
        double acc = 0;
        int n = 0;
        for (const matching::View& q : qs) {
          double sr = 0, sq = 0, srr = 0, sqq = 0, srq = 0;
          int m = 0;
          for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) {
              const int x = x0 + i + dx, y = y0 + j + dy;
              Eigen::Vector3d p;
              if (!q.camera->Project(rc.Unproject(x, y, hyp.Value(d)), &p)) continue;
              const int ix = int(p[0]), iy = int(p[1]);
              if (ix < 0 || iy < 0 || ix + 1 >= q.image->Width() || iy + 1 >= q.image->Height()) continue;
              const double fx = p[0] - ix, fy = p[1] - iy;
              const double v = (1 - fy) * ((1 - fx) * q.image->At(ix, iy) + fx * q.image->At(ix + 1, iy)) +
                               fy * ((1 - fx) * q.image->At(ix, iy + 1) + fx * q.image->At(ix + 1, iy + 1));
              const double a = ref.At(x, y);
              sr += a; sq += v; srr += a * a; sqq += v * v; srq += a * v; ++m;
            }
          if (m < 2) continue;
          const double den = std::sqrt((srr - sr * sr / m) * (sqq - sq * sq / m));
          if (den > 0) { acc += (srq - sr * sq / m) / den; ++n; }
        }
        const float c = n ? float((1 - acc / n) / 2) : 0.5f;
        best[size_t(j) * size + i] = std::min(best[size_t(j) * size + i], c);
      }
  });
  cells = int64_t(size) * size * hyp.count * int64_t(qs.size());
  return cells;
}

}  // namespace

int main(int argc, char** argv) {
  const int W = argc > 2 ? std::atoi(argv[1]) : 4000, H = argc > 2 ? std::atoi(argv[2]) : 3000;
  // 1000 m above the plane, f = 1.25 W: an 800 m wide footprint whatever W (GSD 0.2 m at
  // W = 4000); queries 60-120 m along and 50 m across (B/H 0.05-0.12).
  const double height = 1000, f = W * 1.25;
  const PinholeCamera ref = sim::NadirPinhole(W, H, f, 0, height, -0.05);
  std::vector<PinholeCamera> qc;
  for (double x : {-120.0, -60.0, 60.0, 120.0, 40.0}) qc.push_back(sim::NadirPinhole(W, H, f, x, height, -0.05));
  qc[4] = PinholeCamera(W, H, f, f, (W - 1) / 2.0, (H - 1) / 2.0, ref.distortion(), ref.rotation(),
                        Eigen::Vector3d(0, 50, height));  // one across the strip
  const double cell = 1.5 * height / f;  // texture lattice of 1.5 GSD
  auto t0 = std::chrono::steady_clock::now();
  const RasterF ir = sim::RenderPinholePlane(ref, cell, 1);
  std::vector<RasterF> qi;
  for (const auto& c : qc) qi.push_back(sim::RenderPinholePlane(c, cell, 1));
  std::printf("scene: %dx%d reference, %zu queries, rendered in %.1f s\n", W, H, qc.size(), Seconds(t0));
  std::vector<matching::View> qs;
  for (size_t k = 0; k < qc.size(); ++k) qs.push_back({&qi[k], &qc[k]});
  std::vector<const Camera*> qp;
  for (const auto& c : qc) qp.push_back(&c);
  matching::MatchOptions o;
  // A depth range of -10 / +11 % around the plane: ~128 hypotheses at full resolution for W = 4000.
  const double zmin = 895, zmax = 1110;
  const matching::Hypotheses finest = matching::MakeHypotheses(ref, qp, zmin, zmax, o.hypotheses);
  std::printf("hypotheses at full resolution: %d; memory estimate %.2f GB\n", finest.count,
              matching::EstimateMatchBytes(W, H, int(qs.size()), finest.count, o) / 1e9);
  t0 = std::chrono::steady_clock::now();
  const matching::MatchResult r = matching::MatchMultiView({&ir, &ref}, qs, zmin, zmax, o);
  const double total = Seconds(t0);
  std::printf("%5s %10s %6s %8s %14s %12s %16s %8s\n", "scale", "size", "hyps", "env/px", "cost cells",
              "sweep Mc/s", "SGM Mpath-c/s", "level s");
  for (const auto& l : r.levels)
    std::printf("%5d %5dx%-5d %5d %8.1f %14lld %12.1f %16.1f %8.2f\n", l.scale, l.width, l.height,
                l.hypotheses, l.mean_envelope, (long long)l.cost_cells, l.cost_cells / l.sweep_seconds / 1e6,
                l.volume_cells * double(o.sgm.paths) / l.sgm_seconds / 1e6, l.seconds);
  std::vector<double> e;
  for (float v : r.value.Vector()) if (IsValid(v)) e.push_back(std::fabs(v - height));
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("total %.2f s, valid %.1f %%, median |depth error| %.3f m (GSD %.3f m), peak RSS %.2f GB\n",
              total, 100.0 * e.size() / (double(W) * H), e[e.size() / 2], height / f, ru.ru_maxrss / 1e6);
  // The peer on a crop, with the finest level's hypotheses.
  const int crop = std::min({128, W / 2, H / 2});
  t0 = std::chrono::steady_clock::now();
  const int64_t naive_cells = NaiveSweep(ir, ref, qs, finest, W / 2 - crop / 2, H / 2 - crop / 2, crop, o.ncc.radius);
  const double naive_s = Seconds(t0);
  const auto& fl = r.levels.back();
  const double ours = fl.cost_cells / fl.sweep_seconds;
  std::printf("peer: naive sweep %dx%d crop, %lld cells in %.2f s = %.1f M cells/s; dimkit's finest level "
              "%.1f M cells/s: %.0fx\n", crop, crop, (long long)naive_cells, naive_s, naive_cells / naive_s / 1e6,
              ours / 1e6, ours / (naive_cells / naive_s));
  return 0;
}
