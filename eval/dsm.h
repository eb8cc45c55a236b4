// DSMs: points (lifted depth / height maps, Lidar returns) rasterised onto a map grid, holes
// filled, slope and aspect. The grid convention is core/map_grid.h's (cell corners at the
// geotransform's origin; a point belongs to the cell containing it; a value stands for its
// cell's centre).
//
// Memory: kMax / kMin / kMean keep 16 bytes a cell whatever the number of points (a 10^8-point
// Lidar streams through); kMedian keeps every contribution (12 bytes a point inside the grid),
// as a median needs them all: it is meant for depth maps, whose points are few per cell.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/map_grid.h"
#include "core/point_cloud.h"
#include "core/raster.h"

namespace dimkit::eval {

enum class CellStatistic { kMedian, kMax, kMin, kMean };
// "median", "max", "min", "mean"; InputError naming `flag` otherwise.
CellStatistic ParseCellStatistic(const std::string& name, const std::string& flag);
const char* CellStatisticName(CellStatistic s);

struct DsmRasters {
  MapGrid grid;
  RasterF height;  // the statistic; NaN where no point fell
  RasterF count;   // contributions per cell (exact below 2^24)
  RasterF spread;  // population standard deviation of the contributions; NaN where none
};

class DsmRasterizer {
 public:
  DsmRasterizer(const MapGrid& grid, CellStatistic statistic);
  // Points in the grid's CRS (separate arrays, as PointChunk holds them); NaN points and points
  // outside the grid are skipped. Returns how many fell inside.
  size_t Add(const double* x, const double* y, const double* z, size_t n);
  size_t Add(const PointChunk& c) { return Add(c.x.data(), c.y.data(), c.z.data(), c.Size()); }
  // Interleaved xyz (what Camera::UnprojectBatch writes).
  size_t AddInterleaved(const double* xyz, size_t n);
  uint64_t PointsInside() const { return inside_; }
  uint64_t PointsSeen() const { return seen_; }
  // The rasters; the rasterizer is empty afterwards.
  DsmRasters Finish();

 private:
  void AddOne(int64_t cell, double z);
  template <class Get>
  size_t AddPoints(size_t n, Get get);
  MapGrid grid_;
  CellStatistic statistic_;
  uint64_t inside_ = 0, seen_ = 0;
  // kMedian: every contribution.
  std::vector<uint32_t> cells_;
  std::vector<float> values_;
  // Others: running statistic, Welford mean and M2, count; one 16-byte record a cell, so a
  // point costs one cache line (points arrive in no cell order).
  struct Cell {
    float best, mean, m2;
    uint32_t n;
  };
  std::vector<Cell> acc_;
};

// Reference implementation from the definitions (a sorted list per cell), for the tests.
DsmRasters RasterizeNaive(const MapGrid& grid, CellStatistic statistic, const std::vector<double>& x,
                          const std::vector<double>& y, const std::vector<double>& z);

// Which Lidar returns make the DSM.
struct PointFilter {
  std::vector<int> classes;   // ASPRS classes kept; empty = all (but see drop_noise)
  enum class Return { kAny, kFirst, kLast } returns = Return::kAny;
  bool drop_noise = true;     // classes 7 (low noise) and 18 (high noise) out unless asked for
  bool Keep(uint8_t cls, uint8_t ret, uint8_t nret) const;
  // Parses "any", "first", "last"; InputError naming `flag` otherwise.
  static Return ParseReturn(const std::string& s, const std::string& flag);
};

// Filters a chunk in place; returns the number of points kept.
size_t FilterChunk(const PointFilter& f, PointChunk* c);

// Fills the holes (4-connected NaN regions) that touch no grid border and fit in max_gap x
// max_gap cells. Each cell of such a hole takes, along its row, its column and both diagonals,
// the linear interpolation between the first valid cells on either side (exact on a plane);
// the lines that have both sides are averaged with weights 1 / span^2 (span: the distance
// between those two cells). Larger holes and those open to the border stay NaN (no
// extrapolation). Returns the number of cells filled.
int64_t FillSmallHoles(RasterF* height, int max_gap);

// The mean spacing of `points` Lidar returns spread over `area` square metres (sqrt(area /
// points)); 0 when either is not positive.
double PointSpacing(double points, double area);

// A DSM cell for maps of `gsd` against a Lidar of `spacing`: twice the GSD (a cell gathers a
// few matched pixels), but at least 1.5 point spacings (so that most Lidar cells hold a return).
double DsmCellSize(double gsd, double spacing);

// World points of every valid pixel of a depth (pinhole) or height (RPC) map, seen through its
// camera at the pixel centres; appended to *xyz (interleaved). Returns the number of points.
size_t LiftDepthMap(const Camera& camera, const RasterF& values, std::vector<double>* xyz);

// Slope (degrees) and aspect (radians clockwise from north, the direction the slope faces, i.e.
// downhill) by Horn's 3 x 3 method on a north-up grid with square cells of `resolution`; NaN
// where any of the 9 cells is NaN and on the border.
void SlopeAspect(const RasterF& dsm, double resolution, RasterF* slope_deg, RasterF* aspect_rad);

}  // namespace dimkit::eval
