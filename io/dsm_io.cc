#include "io/dsm_io.h"

#include <cmath>
#include <filesystem>
#include <mutex>
#include <vector>

#include <cpl_error.h>
#include <gdal_priv.h>
#include <gdalwarper.h>
#include <ogr_spatialref.h>

#include "core/error.h"
#include "core/crs_transform.h"
#include "io/gdal_dataset.h"
#include "io/grid_sample.h"
#include "io/raster_io.h"

namespace dimkit::io {
namespace {

using CtPtr = OgrTransform;

OGRSpatialReference FromWkt(const std::string& wkt, const std::string& what) {
  OGRSpatialReference s;
  DIMKIT_REQUIRE(ReadCrsWkt(wkt, &s), what, ": PROJ cannot read the CRS");
  return s;
}

CtPtr ExactTransform(const std::string& from, const std::string& to, const std::string& what) {
  OGRSpatialReference a = FromWkt(from, what), b = FromWkt(to, what);
  CtPtr ct = dimkit::ExactTransform(a, b);
  DIMKIT_REQUIRE(ct != nullptr, what, ": PROJ has no transformation from ", CrsName(from), " to ", CrsName(to),
                 " without a ballpark step (a missing datum or geoid grid would shift the data silently)");
  return ct;
}

class OgrPointTransform : public PointTransform {
 public:
  OgrPointTransform(CtPtr ct, std::string describe) : ct_(std::move(ct)), describe_(std::move(describe)) {}
  void Transform(size_t n, double* xyz) const override {
    // OGR wants separate arrays; transformations are not thread-safe: one call at a time.
    std::vector<double> x(n), y(n), z(n);
    std::vector<int> ok(n);
    for (size_t i = 0; i < n; ++i) x[i] = xyz[3 * i], y[i] = xyz[3 * i + 1], z[i] = xyz[3 * i + 2];
    std::lock_guard<std::mutex> lock(mutex_);
    ct_->Transform(static_cast<int>(n), x.data(), y.data(), z.data(), ok.data());
    for (size_t i = 0; i < n; ++i) {
      if (!ok[i]) x[i] = y[i] = z[i] = NAN;
      xyz[3 * i] = x[i], xyz[3 * i + 1] = y[i], xyz[3 * i + 2] = z[i];
    }
  }
  std::string Describe() const override { return describe_; }

 private:
  CtPtr ct_;
  std::string describe_;
  mutable std::mutex mutex_;
};

}  // namespace

std::string CrsWkt(const std::string& user, const std::string& what) {
  if (user.empty()) return "";
  EnsureGdal();
  if (std::filesystem::is_regular_file(user) && user.find("EPSG") == std::string::npos) {
    const RasterInfo info = ReadRasterInfo(user);
    DIMKIT_REQUIRE(info.geo && !info.geo->crs_wkt.empty(), what, ": ", user, " has no CRS");
    return info.geo->crs_wkt;
  }
  OGRSpatialReference s;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const OGRErr e = s.SetFromUserInput(user.c_str());
  CPLPopErrorHandler();
  DIMKIT_REQUIRE(e == OGRERR_NONE, what, ": PROJ cannot resolve the CRS '", user,
                 "' (expected EPSG:code, a PROJ string or WKT)");
  char* wkt = nullptr;
  s.exportToWkt(&wkt);
  std::string out = wkt ? wkt : "";
  CPLFree(wkt);
  return out;
}

std::string CrsName(const std::string& wkt) {
  if (wkt.empty()) return "local frame";
  OGRSpatialReference s;
  if (s.importFromWkt(wkt.c_str()) != OGRERR_NONE) return "unreadable CRS";
  s.AutoIdentifyEPSG();
  const char* auth = s.GetAuthorityName(nullptr);
  const char* code = s.GetAuthorityCode(nullptr);
  if (auth && code) return std::string(auth) + ":" + code;
  const char* name = s.GetName();
  return name ? name : "unnamed CRS";
}

bool CrsIsGeographic(const std::string& wkt) {
  if (wkt.empty()) return false;
  OGRSpatialReference s;
  return s.importFromWkt(wkt.c_str()) == OGRERR_NONE && s.IsGeographic();
}

bool CrsIsGeocentric(const std::string& wkt) {
  if (wkt.empty()) return false;
  OGRSpatialReference s;
  return s.importFromWkt(wkt.c_str()) == OGRERR_NONE && s.IsGeocentric();
}

std::unique_ptr<PointTransform> MakePointTransform(const std::string& from, const std::string& to,
                                                   const std::string& what) {
  if (from.empty() && to.empty()) return nullptr;
  DIMKIT_REQUIRE(!from.empty() && !to.empty(), what, ": one side is in a local frame (", CrsName(from), " vs ",
                 CrsName(to), "): give both a CRS, or neither");
  EnsureGdal();
  if (SameCrs(from, to)) return nullptr;
  return std::make_unique<OgrPointTransform>(ExactTransform(from, to, what),
                                             CrsName(from) + " -> " + CrsName(to) + " (PROJ, no ballpark)");
}

RasterF WarpToGrid(const std::string& path, const MapGrid& grid) {
  EnsureGdal();
  DatasetPtr src = OpenRaster(path);
  const char* src_wkt = src->GetProjectionRef();
  DIMKIT_REQUIRE(src_wkt && *src_wkt, path, ": no CRS: a DSM needs georeferencing (a geotransform and a CRS)");
  ExactTransform(src_wkt, grid.crs_wkt, path);  // refuses ballpark transformations
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  DatasetPtr dst(mem->Create("", grid.width, grid.height, 1, GDT_Float32, nullptr));
  const GeoReference g = grid.Geo();
  double t[6];
  std::copy(g.transform.begin(), g.transform.end(), t);
  dst->SetGeoTransform(t);
  dst->SetProjection(grid.crs_wkt.c_str());
  dst->GetRasterBand(1)->SetNoDataValue(NAN);
  GDALWarpOptions* wo = GDALCreateWarpOptions();
  wo->hSrcDS = src.get();
  wo->hDstDS = dst.get();
  wo->nBandCount = 1;
  wo->panSrcBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  wo->panDstBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  wo->panSrcBands[0] = wo->panDstBands[0] = 1;
  wo->eResampleAlg = GRA_Bilinear;
  int has_nodata = 0;
  const double nodata = src->GetRasterBand(1)->GetNoDataValue(&has_nodata);
  wo->padfSrcNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  wo->padfSrcNoDataReal[0] = has_nodata ? nodata : NAN;
  wo->padfDstNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  wo->padfDstNoDataReal[0] = NAN;
  wo->papszWarpOptions = CSLSetNameValue(wo->papszWarpOptions, "INIT_DEST", "NO_DATA");
  char** topt = nullptr;
  topt = CSLSetNameValue(topt, "ALLOW_BALLPARK", "NO");
  wo->pTransformerArg = GDALCreateGenImgProjTransformer2(src.get(), dst.get(), topt);
  CSLDestroy(topt);
  wo->pfnTransformer = GDALGenImgProjTransform;
  DIMKIT_REQUIRE(wo->pTransformerArg != nullptr, path, ": GDAL cannot build the transformation to ",
                 CrsName(grid.crs_wkt), ": ", CPLGetLastErrorMsg());
  CPLErr err;
  {
    GDALWarpOperation op;
    err = op.Initialize(wo);
    if (err == CE_None) err = op.ChunkAndWarpImage(0, 0, grid.width, grid.height);
  }
  GDALDestroyGenImgProjTransformer(wo->pTransformerArg);
  GDALDestroyWarpOptions(wo);
  DIMKIT_REQUIRE(err == CE_None, path, ": GDAL could not warp it to ", CrsName(grid.crs_wkt), ": ",
                 CPLGetLastErrorMsg());
  RasterF out(grid.width, grid.height);
  DIMKIT_REQUIRE(dst->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, grid.width, grid.height, out.Data(), grid.width,
                                                 grid.height, GDT_Float32, 0, 0) == CE_None,
                 path, ": reading the warped raster failed");
  for (float& v : out.Vector())
    if (!std::isfinite(v) || (has_nodata && v == static_cast<float>(nodata))) v = kInvalidDepth;
  out.SetGeo(g);
  return out;
}

struct GeoidGrid::Impl {
  std::string path;
  RasterF values;
  std::array<double, 6> t{};
  std::string crs_wkt, own_wkt;
};

GeoidGrid::GeoidGrid(const std::string& path, const std::string& crs_wkt) : impl_(std::make_unique<Impl>()) {
  DIMKIT_REQUIRE(std::filesystem::exists(path), path, ": no such file (--geoid)");
  const RasterInfo info = ReadRasterInfo(path);
  DIMKIT_REQUIRE(info.geo && !info.geo->crs_wkt.empty(), path,
                 ": the geoid grid has no georeferencing (a geotransform and a CRS are needed)");
  const auto& t = info.geo->transform;
  DIMKIT_REQUIRE(t[2] == 0 && t[4] == 0, path, ": rotated geotransforms are not supported for a geoid grid");
  DIMKIT_REQUIRE(!crs_wkt.empty(), path, ": a geoid needs the DSM in a CRS (this one is in a local frame)");
  impl_->path = path;
  impl_->values = ReadFloatRaster(path);
  impl_->t = t;
  impl_->crs_wkt = crs_wkt;
  impl_->own_wkt = info.geo->crs_wkt;
  ExactTransform(crs_wkt, impl_->own_wkt, path);  // fail now, not per cell
}

GeoidGrid::~GeoidGrid() = default;

const std::string& GeoidGrid::Path() const { return impl_->path; }

RasterF GeoidGrid::UndulationOn(const MapGrid& grid) const {
  CtPtr ct = ExactTransform(impl_->crs_wkt, impl_->own_wkt, impl_->path);
  const OGRSpatialReference own = FromWkt(impl_->own_wkt, impl_->path);
  const bool geographic = own.IsGeographic();
  RasterF out(grid.width, grid.height, kInvalidDepth);
  const RasterF& v = impl_->values;
  const auto& t = impl_->t;
  std::vector<double> x(grid.width), y(grid.width);
  std::vector<int> ok(grid.width);
  for (int j = 0; j < grid.height; ++j) {
    for (int i = 0; i < grid.width; ++i) x[i] = grid.CentreX(i), y[i] = grid.CentreY(j);
    ct->Transform(grid.width, x.data(), y.data(), nullptr, ok.data());
    for (int i = 0; i < grid.width; ++i) {
      if (!ok[i]) continue;
      out.At(i, j) = static_cast<float>(SampleAtCentresWrapped(v, t, x[i], y[i], geographic));
    }
  }
  out.SetGeo(grid.Geo());
  return out;
}

}  // namespace dimkit::io
