#include "core/map_grid.h"

#include <algorithm>

#include "core/error.h"

namespace dimkit {

MapGrid MapGrid::FromBounds(double min_x, double min_y, double max_x, double max_y, double resolution,
                            const std::string& crs_wkt, int64_t max_cells) {
  DIMKIT_REQUIRE(resolution > 0 && std::isfinite(resolution), "resolution: expected a positive number, got ",
                 resolution);
  DIMKIT_REQUIRE(std::isfinite(min_x) && std::isfinite(min_y) && std::isfinite(max_x) && std::isfinite(max_y) &&
                     max_x > min_x && max_y > min_y,
                 "bounds: expected min_x < max_x and min_y < max_y, got ", min_x, ",", min_y, ",", max_x, ",", max_y);
  MapGrid g;
  g.resolution = resolution;
  g.crs_wkt = crs_wkt;
  // Snap outwards to the resolution's multiples; a bound already on a multiple stays (up to
  // rounding of 1e-9 cell).
  const double eps = 1e-9;
  const double i0 = std::floor(min_x / resolution + eps), i1 = std::ceil(max_x / resolution - eps);
  const double j0 = std::floor(min_y / resolution + eps), j1 = std::ceil(max_y / resolution - eps);
  const double w = std::max(1.0, i1 - i0), h = std::max(1.0, j1 - j0);
  DIMKIT_REQUIRE(w * h <= static_cast<double>(max_cells) && w < 2e9 && h < 2e9, "the grid of ", w, " x ", h,
                 " cells at resolution ", resolution, " exceeds ", max_cells,
                 " cells: give a coarser --resolution or smaller --bounds");
  g.x0 = i0 * resolution;
  g.y0 = (j0 + h) * resolution;
  g.width = static_cast<int>(w);
  g.height = static_cast<int>(h);
  return g;
}

MapGrid MapGrid::Containing(double min_x, double min_y, double max_x, double max_y, double resolution,
                            const std::string& crs_wkt, int64_t max_cells) {
  DIMKIT_REQUIRE(resolution > 0 && std::isfinite(resolution), "resolution: expected a positive number, got ",
                 resolution);
  DIMKIT_REQUIRE(std::isfinite(min_x) && std::isfinite(min_y) && std::isfinite(max_x) && std::isfinite(max_y) &&
                     max_x >= min_x && max_y >= min_y,
                 "bounds: expected min_x <= max_x and min_y <= max_y, got ", min_x, ",", min_y, ",", max_x, ",", max_y);
  MapGrid g;
  g.resolution = resolution;
  g.crs_wkt = crs_wkt;
  // Edges on multiples, moved out by a cell wherever rounding would leave a corner outside.
  g.x0 = std::floor(min_x / resolution) * resolution;
  if ((min_x - g.x0) / resolution < 0) g.x0 -= resolution;
  g.y0 = std::ceil(max_y / resolution) * resolution;
  if ((g.y0 - max_y) / resolution < 0) g.y0 += resolution;
  const double w = std::floor((max_x - g.x0) / resolution) + 1, h = std::floor((g.y0 - min_y) / resolution) + 1;
  DIMKIT_REQUIRE(w * h <= static_cast<double>(max_cells) && w < 2e9 && h < 2e9, "the grid of ", w, " x ", h,
                 " cells at resolution ", resolution, " exceeds ", max_cells,
                 " cells: give a coarser --resolution or smaller --bounds");
  g.width = static_cast<int>(w);
  g.height = static_cast<int>(h);
  DIMKIT_CHECK(g.CellOf(min_x, min_y) >= 0 && g.CellOf(max_x, max_y) >= 0 && g.CellOf(min_x, max_y) >= 0 &&
               g.CellOf(max_x, min_y) >= 0);
  return g;
}

MapGrid MapGrid::FromGeo(const GeoReference& geo, int width, int height, const std::string& what) {
  const auto& t = geo.transform;
  DIMKIT_REQUIRE(t[2] == 0 && t[4] == 0 && t[1] > 0 && t[5] < 0, what,
                 ": expected a north-up grid (geotransform without rotation, rows going south), got [", t[0], ", ",
                 t[1], ", ", t[2], ", ", t[3], ", ", t[4], ", ", t[5], "]");
  DIMKIT_REQUIRE(std::abs(t[1] + t[5]) <= 1e-6 * t[1], what, ": expected square cells, got ", t[1], " x ", -t[5],
                 " (resample it to square cells first, e.g. gdalwarp -tr)");
  MapGrid g;
  g.x0 = t[0];
  g.y0 = t[3];
  g.resolution = t[1];
  g.width = width;
  g.height = height;
  g.crs_wkt = geo.crs_wkt;
  return g;
}

bool GridsOverlap(const MapGrid& a, const MapGrid& b) {
  return std::min(a.MaxX(), b.MaxX()) > std::max(a.MinX(), b.MinX()) &&
         std::min(a.MaxY(), b.MaxY()) > std::max(a.MinY(), b.MinY());
}

}  // namespace dimkit
