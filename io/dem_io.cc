#include "io/dem_io.h"

#include <cmath>
#include <filesystem>
#include <mutex>

#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "core/crs_transform.h"
#include "core/error.h"
#include "io/grid_sample.h"
#include "io/raster_io.h"

namespace dimkit::io {
namespace {

// One raster held in memory with its geotransform and a transformation from the world CRS.
class Grid {
 public:
  Grid(const std::string& path, const std::string& world_crs, long long max_pixels, const char* what) : path_(path) {
    DIMKIT_REQUIRE(std::filesystem::exists(path), path, ": no such file (", what, ")");
    const RasterInfo info = ReadRasterInfo(path);
    DIMKIT_REQUIRE(info.geo && !info.geo->crs_wkt.empty(), path, ": the ", what,
                   " has no georeferencing (a geotransform and a CRS are needed)");
    DIMKIT_REQUIRE((long long)info.width * info.height <= max_pixels, path, ": the ", what, " has ",
                   (long long)info.width * info.height, " pixels; cut it to the area first (at most ", max_pixels, ")");
    values_ = ReadFloatRaster(path);  // nodata -> NaN
    const auto& t = info.geo->transform;
    DIMKIT_REQUIRE(t[2] == 0 && t[4] == 0, path, ": rotated geotransforms are not supported for a ", what);
    t_ = t;
    OGRSpatialReference world, own;
    const bool ok = ReadCrs(world_crs, &world) && ReadCrsWkt(info.geo->crs_wkt, &own);
    DIMKIT_REQUIRE(ok, path, ": cannot read its CRS or the scene's '", world_crs, "'");
    geographic_ = own.IsGeographic();
    to_own_ = ExactTransform(world, own);
    DIMKIT_REQUIRE(to_own_ != nullptr, path, ": no exact transformation from the scene CRS '", world_crs, "' to its CRS");
  }

  // Bilinear value at world (x, y); NaN outside or next to nodata.
  double At(double x, double y) const {
    double X = x, Y = y;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!to_own_->Transform(1, &X, &Y)) return NAN;
    }
    return SampleAtCentresWrapped(values_, t_, X, Y, geographic_);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  RasterF values_;
  std::array<double, 6> t_{};
  bool geographic_ = false;
  OgrTransform to_own_;
  mutable std::mutex mutex_;
};

class DemTerrain : public Terrain {
 public:
  DemTerrain(const std::string& dem, const std::string& geoid, const std::string& crs, long long max_pixels)
      : dem_(dem, crs, max_pixels, "DEM") {
    if (!geoid.empty()) geoid_ = std::make_unique<Grid>(geoid, crs, max_pixels, "geoid grid");
  }
  std::optional<double> HeightAt(double x, double y) const override {
    const double h = dem_.At(x, y);
    if (std::isnan(h)) return std::nullopt;
    if (!geoid_) return h;
    const double n = geoid_->At(x, y);
    if (std::isnan(n)) return std::nullopt;
    return h + n;
  }
  std::string Describe() const override {
    return geoid_ ? StrCat("dem ", dem_.path(), " + geoid ", geoid_->path()) : StrCat("dem ", dem_.path(), " (ellipsoidal)");
  }
  std::string Path() const override { return dem_.path(); }

 private:
  Grid dem_;
  std::unique_ptr<Grid> geoid_;
};

}  // namespace

std::unique_ptr<Terrain> OpenDem(const std::string& dem_path, const std::string& geoid_path,
                                 const std::string& world_crs, long long max_pixels) {
  DIMKIT_REQUIRE(!world_crs.empty(), "--dem ", dem_path, ": the scene has no 'crs' to place the DEM in");
  return std::make_unique<DemTerrain>(dem_path, geoid_path, world_crs, max_pixels);
}

}  // namespace dimkit::io
