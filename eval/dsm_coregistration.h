// Co-registration of a DSM onto a reference DSM (Nuth & Kaab 2011), and the slope classes the
// comparison reports by (demcompare's defaults).
//
// Sign convention: the result (dx, dy, dz) says that the evaluated DSM D shows at (x + dx, y + dy)
// what the reference R shows at (x, y), dz higher:
//   D(x + dx, y + dy) = R(x, y) + dz.
// So a DSM made from R moved east by 2 m and raised by 0.5 m, D(x, y) = R(x - 2, y) + 0.5, gives
// (2, 0, 0.5); the corrected DSM is D(x + dx, y + dy) - dz. dx, dy are in the grid's CRS units
// (x east, y north), and in cells divided by the resolution.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/map_grid.h"
#include "core/raster.h"

namespace dimkit::eval {

struct NuthKaabOptions {
  int max_iterations = 15;         // at most kMaxNuthKaabIterations
  double tolerance_cells = 0.005;  // stop when an iteration moves less than this (cells)
  double min_slope_deg = 1;        // flatter cells tell nothing of a horizontal shift
  double max_slope_deg = 70;       // steeper ones are walls and edges
  int64_t min_cells = 500;         // sloped cells needed, where both DSMs are valid
  double outlier_nmad = 3;         // cells with |dh - median| > k NMAD leave the fit
  void Check() const;
};

struct NuthKaabIteration {
  double dx = 0, dy = 0;          // the horizontal shift after this iteration (dz comes once, at the end)
  int64_t cells = 0;              // cells in the fit
  double nmad = 0;                // NMAD of dh over all valid cells before the iteration's step
};

// The bound on --nk-iterations: a shift that has not settled in 100 linearised steps will not.
constexpr int kMaxNuthKaabIterations = 100;
// Steps in a row that may fail to be the smallest yet before the iterations stop.
constexpr int kNuthKaabPatience = 3;

struct NuthKaabResult {
  double dx = 0, dy = 0, dz = 0;
  bool converged = false;
  // Why the iterations ended: "converged" (a step below the tolerance), "steps_not_shrinking"
  // (kNuthKaabPatience steps in a row no smaller than the smallest), "cycle" (a step came back to
  // a shift already visited) or "max_iterations". When they circle, the shift kept is the one
  // the smallest step led to, not the last.
  std::string stop;
  std::string StopText() const;  // one phrase for reports
  std::vector<NuthKaabIteration> iterations;
  double nmad_before = 0, nmad_after = 0;  // of dh over the valid cells
};

// `sample(dx, dy)` returns the evaluated DSM on the reference's grid, read at (x + dx, y + dy)
// for each reference cell (x, y) (NaN where it has no value). `reference` gives the slopes
// (Horn) and aspects. Each iteration fits, on the cells of slope in [min, max] (blunders beyond
// a wide band around the median dh left out, then the cells beyond outlier_nmad NMAD of a first
// fit's residuals),
//   dh = D' - R = rx tan(a) sin(asp) + ry tan(a) cos(asp) + c
// (Nuth & Kaab's equation 3, dh / tan(a) = A cos(B - asp) + C, multiplied by tan(a) so that flat
// cells do not blow up; A sin B = rx, A cos B = ry) by linear least squares, and adds (rx, ry)
// to the shift, until a step is below the tolerance, the NMAD stops falling, a shift comes
// back, or max_iterations. dz is the median of dh at the shift kept. InputError when fewer than
// min_cells cells qualify (the message says how many were needed and found).
NuthKaabResult NuthKaab(const std::function<RasterF(double dx, double dy)>& sample, const RasterF& reference,
                        double resolution, const NuthKaabOptions& options);

// The `sample` of eval --dsm: the evaluated DSM `source` (on its own north-up geotransform,
// GDAL's corner convention) read on `grid` shifted by (dx, dy) in the grid's units, bilinearly
// and nodata-aware (eval/resample.h), with `offset` (optional, grid-sized, e.g. +-N of a geoid)
// added to every cell. Each call resamples from the source once: shifts never compound.
// `source` and `offset` must outlive the function.
std::function<RasterF(double dx, double dy)> ShiftedSampler(const RasterF& source,
                                                            const std::array<double, 6>& source_transform,
                                                            const MapGrid& grid, const RasterF* offset = nullptr);

// Masks of slope classes on the reference's slope, demcompare's convention: slope in percent
// (100 tan a), classes [r_k, r_k+1) and the last [r_n, inf); names "slope [0%;5%[".
// Defaults (demcompare's): 0, 5, 10, 25, 45.
std::vector<std::pair<std::string, RasterF>> SlopeClassMasks(const RasterF& slope_deg,
                                                             const std::vector<double>& ranges_percent);

}  // namespace dimkit::eval
