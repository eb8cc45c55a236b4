// A DEM raster as core's Terrain: heights bilinear on the DEM's grid, nodata and outside ->
// nullopt; `geoid` (optional) is a geoid undulation grid (EGM96 .gtx, any raster GDAL reads)
// added to the DEM's heights when they are above the geoid (SRTM, most national DEMs):
// h_ellipsoid = H + N. World points of the scene CRS reach the DEM's and the geoid's CRS
// through PROJ (no ballpark transformations).
#pragma once

#include <memory>
#include <string>

#include "core/terrain.h"

namespace dimkit::io {

// InputError naming the file for rasters GDAL cannot read, without a CRS, or larger than
// max_pixels (a DEM for a crop is small; cut larger ones first).
std::unique_ptr<Terrain> OpenDem(const std::string& dem_path, const std::string& geoid_path,
                                 const std::string& world_crs, long long max_pixels = 400'000'000);

}  // namespace dimkit::io
