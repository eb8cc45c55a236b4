// A north-up map grid: the raster a DSM lives on.
//
// Convention (GDAL's, and every GeoTIFF's with PixelIsArea): (x0, y0) is the outer corner of the
// top-left cell, columns go east and rows south, cell (i, j) covers
//   x in [x0 + i r, x0 + (i + 1) r),  y in (y0 - (j + 1) r, y0 - j r]
// and its value stands for its centre (x0 + (i + 0.5) r, y0 - (j + 0.5) r). A point belongs to the
// cell that contains it (floor), so a grid's cells partition its bounds without overlap.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "core/raster.h"

namespace dimkit {

struct MapGrid {
  double x0 = 0, y0 = 0;    // outer corner of the top-left cell (west, north)
  double resolution = 1;    // cell side, CRS units (metres, or degrees for geographic CRSs)
  int width = 0, height = 0;
  std::string crs_wkt;      // empty = the scene's local frame

  double MinX() const { return x0; }
  double MaxX() const { return x0 + width * resolution; }
  double MinY() const { return y0 - height * resolution; }
  double MaxY() const { return y0; }
  double CentreX(int i) const { return x0 + (i + 0.5) * resolution; }
  double CentreY(int j) const { return y0 - (j + 0.5) * resolution; }
  // Fractional cell coordinates of a point, in the raster convention of core/camera.h (the
  // centre of the top-left cell at (0, 0)).
  double ColumnOf(double x) const { return (x - x0) / resolution - 0.5; }
  double RowOf(double y) const { return (y0 - y) / resolution - 0.5; }
  // Linear index of the cell holding (x, y), or -1 outside the grid.
  int64_t CellOf(double x, double y) const {
    const double fi = std::floor((x - x0) / resolution), fj = std::floor((y0 - y) / resolution);
    if (!(fi >= 0 && fi < width && fj >= 0 && fj < height)) return -1;  // also NaN
    return static_cast<int64_t>(fj) * width + static_cast<int64_t>(fi);
  }
  int64_t Cells() const { return static_cast<int64_t>(width) * height; }
  GeoReference Geo() const { return {{x0, resolution, 0, y0, 0, -resolution}, crs_wkt}; }

  // The grid covering [min_x, max_x] x [min_y, max_y] with cells aligned on multiples of the
  // resolution (so grids made from different bounds at one resolution share their cell edges).
  // Throws InputError when the bounds are empty or the grid would exceed max_cells.
  static MapGrid FromBounds(double min_x, double min_y, double max_x, double max_y, double resolution,
                            const std::string& crs_wkt, int64_t max_cells = int64_t{1} << 32);
  // The smallest grid aligned on multiples of the resolution whose cells hold every point of the
  // closed box [min_x, max_x] x [min_y, max_y] by CellOf's rule: what a grid made from the data's
  // own extent needs (FromBounds is a half-open box: a point on its east or south edge is
  // outside, as a LAS tile's last column of points is when its bounds fall on a multiple).
  // Throws InputError as FromBounds does; min may equal max (one cell).
  static MapGrid Containing(double min_x, double min_y, double max_x, double max_y, double resolution,
                            const std::string& crs_wkt, int64_t max_cells = int64_t{1} << 32);
  // The grid of a georeferenced raster; InputError unless it is north-up with square cells.
  static MapGrid FromGeo(const GeoReference& geo, int width, int height, const std::string& what);
};

// True when two grids share at least one cell's area (same CRS assumed).
bool GridsOverlap(const MapGrid& a, const MapGrid& b);

// Converts points between two CRSs (x, y, z in place); io/ implements it on PROJ. Algorithm
// modules take it so they never depend on io/.
class PointTransform {
 public:
  virtual ~PointTransform() = default;
  // n points, interleaved xyz, transformed in place; a point that fails becomes NaN.
  virtual void Transform(size_t n, double* xyz) const = 0;
  virtual std::string Describe() const = 0;
};

}  // namespace dimkit
