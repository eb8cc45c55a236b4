// What DSMs need from GDAL and PROJ: CRSs from what users type, point transformations without
// ballpark steps, a raster warped onto another CRS's grid, and geoid undulations.
#pragma once

#include <memory>
#include <string>

#include "core/map_grid.h"
#include "core/raster.h"

namespace dimkit::io {

// The WKT of a CRS given as "EPSG:2154", a PROJ string, WKT, or a raster whose CRS to take;
// InputError naming `what` when PROJ cannot resolve it. Empty stays empty (local frame).
std::string CrsWkt(const std::string& user, const std::string& what);

// Short name for messages and JSON ("EPSG:32631", else the CRS's name).
std::string CrsName(const std::string& wkt);

// True for a geographic CRS (cells in degrees).
bool CrsIsGeographic(const std::string& wkt);
// True for a geocentric CRS (x, y, z from the Earth's centre: no heights, no map grid).
bool CrsIsGeocentric(const std::string& wkt);

// nullptr when both CRSs are the same (or both empty). InputError when one is empty and the
// other is not, or when PROJ has only a ballpark transformation between them (a silent offset
// of metres, e.g. a missing datum grid): dimkit refuses rather than guess.
std::unique_ptr<PointTransform> MakePointTransform(const std::string& from_wkt, const std::string& to_wkt,
                                                   const std::string& what);

// Band 1 of `path` warped onto `grid` (its CRS) by GDAL's warper, bilinear, nodata (declared, or
// NaN) kept as NaN. For rasters in another CRS than the grid's; the transformation is checked
// first as MakePointTransform does.
RasterF WarpToGrid(const std::string& path, const MapGrid& grid);

// A geoid undulation grid (EGM96 .gtx, any raster GDAL reads): N at points of `crs_wkt`,
// h_ellipsoid = H_geoid + N, bilinear.
class GeoidGrid {
 public:
  GeoidGrid(const std::string& path, const std::string& crs_wkt);
  ~GeoidGrid();
  // N at each cell centre of the grid (NaN outside the geoid grid).
  RasterF UndulationOn(const MapGrid& grid) const;
  const std::string& Path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dimkit::io
