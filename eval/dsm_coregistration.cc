#include "eval/dsm_coregistration.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "core/error.h"
#include "core/statistics.h"
#include "eval/dsm.h"
#include "eval/resample.h"

namespace dimkit::eval {

void NuthKaabOptions::Check() const {
  DIMKIT_REQUIRE(max_iterations >= 1 && max_iterations <= kMaxNuthKaabIterations, "--nk-iterations: expected 1 to ",
                 kMaxNuthKaabIterations, ", got ", max_iterations);
  DIMKIT_REQUIRE(tolerance_cells > 0, "--nk-tolerance: expected a positive number of cells, got ", tolerance_cells);
  DIMKIT_REQUIRE(min_slope_deg >= 0 && max_slope_deg > min_slope_deg && max_slope_deg < 90,
                 "--nk-slopes: expected 0 <= min < max < 90 degrees, got ", min_slope_deg, ", ", max_slope_deg);
  DIMKIT_REQUIRE(min_cells >= 3, "--nk-min-cells: expected 3 or more, got ", min_cells);
  DIMKIT_REQUIRE(outlier_nmad > 0, "outlier_nmad: expected a positive number, got ", outlier_nmad);
}

namespace {

// Median and NMAD of the valid dh, by core/statistics' rule (the mean of the two middle values
// for an even count): the same figures plain eval reports for the same cells.
std::pair<double, double> MedianNmad(std::vector<float> v) {
  if (v.empty()) return {0, 0};
  const double nmad = Nmad(v);
  return {MedianInPlace(&v), nmad};
}

struct Normal {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  int64_t n = 0;
  void Add(const Normal& o) { ata += o.ata; atb += o.atb; n += o.n; }
};

}  // namespace

NuthKaabResult NuthKaab(const std::function<RasterF(double, double)>& sample, const RasterF& reference,
                        double resolution, const NuthKaabOptions& o) {
  o.Check();
  RasterF slope, aspect;
  SlopeAspect(reference, resolution, &slope, &aspect);
  const size_t n = reference.Size();
  // Per cell: the two regressors of the shift, or NaN off the slope range.
  std::vector<float> gx(n, kInvalidDepth), gy(n, kInvalidDepth);
  int64_t sloped = 0;
  for (size_t i = 0; i < n; ++i) {
    const float s = slope.Data()[i];
    if (!IsValid(s) || s < o.min_slope_deg || s > o.max_slope_deg) continue;
    const double t = std::tan(s * M_PI / 180), a = aspect.Data()[i];
    gx[i] = static_cast<float>(t * std::sin(a));
    gy[i] = static_cast<float>(t * std::cos(a));
    ++sloped;
  }
  NuthKaabResult r;
  std::vector<float> dh(n), valid;
  auto differences = [&](double dx, double dy) {
    const RasterF d = sample(dx, dy);
    DIMKIT_REQUIRE(d.Width() == reference.Width() && d.Height() == reference.Height(),
                   "Nuth & Kaab: the sampled DSM is ", d.Width(), " x ", d.Height(), ", the reference ",
                   reference.Width(), " x ", reference.Height());
    valid.clear();
    for (size_t i = 0; i < n; ++i) {
      dh[i] = d.Data()[i] - reference.Data()[i];
      if (IsValid(dh[i])) valid.push_back(dh[i]);
    }
    return MedianNmad(valid);
  };
  double dx = 0, dy = 0;
  // Converging steps shrink geometrically. On DSMs whose misfit is not a shift (a DSM from
  // matching against a Lidar's, with their different edges) the linearised steps can circle
  // between a few shifts for ever: once kNuthKaabPatience steps in a row are no smaller than the
  // smallest so far, the iterations stop and keep the shift that smallest step led to (where the
  // fit found the least shift left). The NMAD of dh is no guide here: on urban DSMs most cells
  // agree exactly whatever the shift.
  double min_step = INFINITY, best_dx = 0, best_dy = 0;
  int since_min = 0;
  r.stop = "max_iterations";
  for (int it = 0; it < o.max_iterations; ++it) {
    const auto [med, nmad] = differences(dx, dy);
    if (it == 0) r.nmad_before = nmad;
    // Gross blunders (clouds, water, failed matches) first, by a wide band: 10 NMAD of dh, but
    // never less than the dh a shift of 3 cells makes on the steepest slope kept. (Most cells of
    // an urban DSM agree exactly while the shift shows on a few: dh's NMAD alone would drop them.)
    const double wide = std::max(10 * nmad, 3 * resolution * std::tan(o.max_slope_deg * M_PI / 180));
    auto fit = [&](const std::function<bool(size_t)>& keep) {
      return tbb::parallel_reduce(
          tbb::blocked_range<size_t>(0, n, 1 << 16), Normal{},
          [&](const tbb::blocked_range<size_t>& b, Normal acc) {
            for (size_t i = b.begin(); i < b.end(); ++i) {
              if (!IsValid(gx[i]) || !IsValid(dh[i]) || std::abs(dh[i] - med) > wide || !keep(i)) continue;
              const Eigen::Vector3d a(gx[i], gy[i], 1.0);
              acc.ata += a * a.transpose();
              acc.atb += a * static_cast<double>(dh[i]);
              ++acc.n;
            }
            return acc;
          },
          [](Normal a, const Normal& b) { a.Add(b); return a; });
    };
    Normal eq = fit([](size_t) { return true; });
    if (eq.n >= 3) {
      // Then the cells the model does not explain: beyond outlier_nmad NMAD of the fit's residuals.
      const Eigen::Vector3d x0 = eq.ata.ldlt().solve(eq.atb);
      std::vector<float> res;
      for (size_t i = 0; i < n; ++i)
        if (IsValid(gx[i]) && IsValid(dh[i]) && std::abs(dh[i] - med) <= wide)
          res.push_back(static_cast<float>(dh[i] - (x0[0] * gx[i] + x0[1] * gy[i] + x0[2])));
      // The floor keeps cells a tenth of a cell high off the model: exact DSMs fit to ~0 NMAD.
      const double band = std::max(o.outlier_nmad * MedianNmad(res).second, 0.1 * resolution);
      eq = fit([&](size_t i) { return std::abs(dh[i] - (x0[0] * gx[i] + x0[1] * gy[i] + x0[2])) <= band; });
    }
    if (eq.n < o.min_cells) {
      std::ostringstream s;
      s << "Nuth & Kaab needs at least " << o.min_cells << " cells with a slope of " << o.min_slope_deg << "-"
        << o.max_slope_deg << " degrees where both DSMs are valid (outliers beyond " << o.outlier_nmad
        << " NMAD of the fit left out), found " << eq.n << " (" << sloped << " sloped cells in the reference, "
        << valid.size() << " cells valid in both): the DSMs overlap too little or the terrain is flat; "
        << "pass --no-coregister to compare without it";
      throw InputError(s.str());
    }
    const Eigen::Vector3d x = eq.ata.ldlt().solve(eq.atb);
    // The fitted residual shift in the sampler's sense: D' moved by (rx, ry) still.
    dx += x[0];
    dy += x[1];
    NuthKaabIteration step{dx, dy, eq.n, nmad};
    r.iterations.push_back(step);
    const double length = std::hypot(x[0], x[1]);
    if (length < o.tolerance_cells * resolution) {
      r.converged = true;
      r.stop = "converged";
      break;
    }
    if (length < min_step * (1 - 1e-3)) {
      min_step = length, best_dx = dx, best_dy = dy, since_min = 0;
    } else if (++since_min >= kNuthKaabPatience) {
      r.stop = "steps_not_shrinking";
      break;
    }
    bool back = false;  // the new shift is one visited before (the start or an earlier step's)
    for (size_t k = 0; k + 1 < r.iterations.size() && !back; ++k)
      back = std::hypot(dx - r.iterations[k].dx, dy - r.iterations[k].dy) < o.tolerance_cells * resolution;
    if (back || std::hypot(dx, dy) < o.tolerance_cells * resolution) {
      r.stop = "cycle";
      break;
    }
  }
  if (!r.converged && r.stop != "max_iterations") dx = best_dx, dy = best_dy;
  const auto [med, nmad] = differences(dx, dy);
  r.dx = dx;
  r.dy = dy;
  r.dz = med;
  r.nmad_after = nmad;
  return r;
}

std::string NuthKaabResult::StopText() const {
  if (stop == "converged") return "converged";
  if (stop == "steps_not_shrinking")
    return StrCat("stopped: ", kNuthKaabPatience, " steps in a row no smaller than the smallest (the steps circle); "
                  "the shift after the smallest step is kept");
  if (stop == "cycle") return "stopped: a step came back to a shift already visited; the shift after the smallest step is kept";
  return "not converged within the iterations allowed; the last shift is kept";
}

std::vector<std::pair<std::string, RasterF>> SlopeClassMasks(const RasterF& slope_deg,
                                                             const std::vector<double>& ranges) {
  DIMKIT_REQUIRE(!ranges.empty(), "--slope-classes: expected at least one bound");
  for (size_t k = 1; k < ranges.size(); ++k)
    DIMKIT_REQUIRE(ranges[k] > ranges[k - 1], "--slope-classes: expected increasing bounds, got ", ranges[k - 1],
                   " then ", ranges[k]);
  auto fmt = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  std::vector<std::pair<std::string, RasterF>> out;
  for (size_t k = 0; k < ranges.size(); ++k) {
    const bool last = k + 1 == ranges.size();
    const std::string name = "slope [" + fmt(ranges[k]) + "%;" + (last ? "inf" : fmt(ranges[k + 1]) + "%") + "[";
    RasterF m(slope_deg.Width(), slope_deg.Height(), 0.f);
    for (size_t i = 0; i < m.Size(); ++i) {
      const float s = slope_deg.Data()[i];
      if (!IsValid(s)) continue;
      const double pct = 100 * std::tan(s * M_PI / 180);
      if (pct >= ranges[k] && (last || pct < ranges[k + 1])) m.Data()[i] = 255;
    }
    out.emplace_back(name, std::move(m));
  }
  return out;
}

std::function<RasterF(double dx, double dy)> ShiftedSampler(const RasterF& source,
                                                            const std::array<double, 6>& source_transform,
                                                            const MapGrid& grid, const RasterF* offset) {
  DIMKIT_CHECK_MSG(!offset || (offset->Width() == grid.width && offset->Height() == grid.height),
                   "offset raster of ", offset->Width(), "x", offset->Height(), " for a grid of ", grid.width, "x",
                   grid.height);
  const std::array<double, 6> t = grid.Geo().transform;
  return [&source, source_transform, t, w = grid.width, h = grid.height, offset](double dx, double dy) {
    RasterF r = ResampleBilinear(source, source_transform, {t[0] + dx, t[1], 0, t[3] + dy, 0, t[5]}, w, h);
    if (offset)
      for (size_t i = 0; i < r.Size(); ++i) r.Data()[i] += offset->Data()[i];
    return r;
  };
}

}  // namespace dimkit::eval
