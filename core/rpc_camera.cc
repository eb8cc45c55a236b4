// RpcCamera: GDAL's RPC transformer for the polynomial, PROJ (through OGR) for world <-> WGS84.
#include <cmath>
#include <limits>
#include <vector>

#include <gdal.h>
#include <gdal_alg.h>
#include <cpl_error.h>
#include <ogr_spatialref.h>

#include "core/camera.h"
#include "core/crs_transform.h"
#include "core/rpc_gdal.h"
#include "core/error.h"

namespace dimkit {

namespace {
// Field pairs of the two layouts: one table serves both directions.
struct ScalarField { double RpcCoefficients::*ours; double GDALRPCInfoV2::*gdal; };
constexpr ScalarField kScalars[] = {
    {&RpcCoefficients::line_off, &GDALRPCInfoV2::dfLINE_OFF},
    {&RpcCoefficients::samp_off, &GDALRPCInfoV2::dfSAMP_OFF},
    {&RpcCoefficients::lat_off, &GDALRPCInfoV2::dfLAT_OFF},
    {&RpcCoefficients::long_off, &GDALRPCInfoV2::dfLONG_OFF},
    {&RpcCoefficients::height_off, &GDALRPCInfoV2::dfHEIGHT_OFF},
    {&RpcCoefficients::line_scale, &GDALRPCInfoV2::dfLINE_SCALE},
    {&RpcCoefficients::samp_scale, &GDALRPCInfoV2::dfSAMP_SCALE},
    {&RpcCoefficients::lat_scale, &GDALRPCInfoV2::dfLAT_SCALE},
    {&RpcCoefficients::long_scale, &GDALRPCInfoV2::dfLONG_SCALE},
    {&RpcCoefficients::height_scale, &GDALRPCInfoV2::dfHEIGHT_SCALE}};
struct ListField { std::array<double, 20> RpcCoefficients::*ours; double (GDALRPCInfoV2::*gdal)[20]; };
constexpr ListField kLists[] = {
    {&RpcCoefficients::line_num, &GDALRPCInfoV2::adfLINE_NUM_COEFF},
    {&RpcCoefficients::line_den, &GDALRPCInfoV2::adfLINE_DEN_COEFF},
    {&RpcCoefficients::samp_num, &GDALRPCInfoV2::adfSAMP_NUM_COEFF},
    {&RpcCoefficients::samp_den, &GDALRPCInfoV2::adfSAMP_DEN_COEFF}};
}  // namespace

GDALRPCInfoV2 RpcToGdal(const RpcCoefficients& c) {
  GDALRPCInfoV2 info{};
  for (const auto& f : kScalars) info.*f.gdal = c.*f.ours;
  for (const auto& f : kLists)
    for (int i = 0; i < 20; ++i) (info.*f.gdal)[i] = (c.*f.ours)[i];
  // The validity box is only consulted with a DEM; keep it to the RPC's own normalised domain.
  info.dfMIN_LONG = c.long_off - std::abs(c.long_scale);
  info.dfMAX_LONG = c.long_off + std::abs(c.long_scale);
  info.dfMIN_LAT = c.lat_off - std::abs(c.lat_scale);
  info.dfMAX_LAT = c.lat_off + std::abs(c.lat_scale);
  info.dfERR_BIAS = -1; info.dfERR_RAND = -1;
  return info;
}

RpcCoefficients RpcFromGdal(const GDALRPCInfoV2& info) {
  RpcCoefficients c;
  for (const auto& f : kScalars) c.*f.ours = info.*f.gdal;
  for (const auto& f : kLists)
    for (int i = 0; i < 20; ++i) (c.*f.ours)[i] = (info.*f.gdal)[i];
  return c;
}

std::string RpcProblem(const RpcCoefficients& c) {
  const std::pair<const char*, double> scalars[] = {
      {"LINE_OFF", c.line_off},       {"SAMP_OFF", c.samp_off},       {"LAT_OFF", c.lat_off},
      {"LONG_OFF", c.long_off},       {"HEIGHT_OFF", c.height_off},   {"LINE_SCALE", c.line_scale},
      {"SAMP_SCALE", c.samp_scale},   {"LAT_SCALE", c.lat_scale},     {"LONG_SCALE", c.long_scale},
      {"HEIGHT_SCALE", c.height_scale}};
  for (const auto& [name, v] : scalars)
    if (!std::isfinite(v)) return StrCat("coefficient ", name, " is not a finite number (", v, ")");
  for (size_t k = 5; k < 10; ++k)
    if (scalars[k].second == 0) return StrCat("coefficient ", scalars[k].first, " is 0 (a scale divides)");
  const std::pair<const char*, const std::array<double, 20>*> lists[] = {
      {"LINE_NUM_COEFF", &c.line_num}, {"LINE_DEN_COEFF", &c.line_den},
      {"SAMP_NUM_COEFF", &c.samp_num}, {"SAMP_DEN_COEFF", &c.samp_den}};
  for (const auto& [name, list] : lists)
    for (size_t i = 0; i < 20; ++i)
      if (!std::isfinite((*list)[i])) return StrCat("coefficient ", name, "_", i + 1, " is not a finite number");
  for (const auto& [name, list] : {lists[1], lists[3]}) {
    bool all_zero = true;
    for (double v : *list) all_zero = all_zero && v == 0;
    if (all_zero) return StrCat("coefficients ", name, "_1..20 are all 0 (a denominator of 0 everywhere)");
  }
  return "";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// GDAL puts pixel 0 at the corner of the top-left pixel; dimkit at its centre.
constexpr double kGdalToDimkit = -0.5;

// No ballpark (core/crs_transform.h): if PROJ lacks the grid for a vertical datum or a datum
// shift, fail loudly instead of returning coordinates tens of metres off.
OGRCoordinateTransformation* MakeTransform(const OGRSpatialReference& from,
                                           const OGRSpatialReference& to,
                                           const std::string& crs) {
  OgrTransform t = ExactTransform(from, to);
  DIMKIT_REQUIRE(t != nullptr, "rpc camera: no exact transformation between CRS '", crs,
                 "' and WGS84 (EPSG:4979); a geoid grid or datum shift is probably missing");
  return t.release();
}

}  // namespace

RpcCamera::RpcCamera(int width, int height, const RpcCoefficients& rpc,
                     const std::string& world_crs, const std::array<double, 6>& correction)
    : width_(width), height_(height), rpc_(rpc), world_crs_(world_crs), correction_(correction) {
  DIMKIT_REQUIRE(width > 0 && height > 0, "rpc camera: size must be positive, got ", width, "x",
                 height);
  DIMKIT_REQUIRE(!world_crs.empty(),
                 "rpc camera: the scene has no 'crs'; RPC images need one to reach WGS84");
  const double det = (1 + correction[1]) * (1 + correction[5]) - correction[2] * correction[4];
  DIMKIT_REQUIRE(std::abs(det) > 1e-9, "rpc camera: field 'correction' is not invertible");

  OGRSpatialReference world, wgs84;
  DIMKIT_REQUIRE(ReadCrs(world_crs, &world), "rpc camera: crs '", world_crs, "' is not a CRS that PROJ knows");
  DIMKIT_CHECK(ReadCrs("EPSG:4979", &wgs84));
  world_to_wgs84_ = MakeTransform(world, wgs84, world_crs);
  wgs84_to_world_ = MakeTransform(wgs84, world, world_crs);

  const GDALRPCInfoV2 info = RpcToGdal(rpc);
  // 1e-6 px: the inverse (image -> ground) iterates until this close, far below any GT need.
  const char* options[] = {"RPC_MAX_ITERATIONS=100", nullptr};
  transformer_ = GDALCreateRPCTransformerV2(&info, FALSE, 1e-6, const_cast<char**>(options));
  DIMKIT_REQUIRE(transformer_ != nullptr, "rpc camera: GDAL refused the RPC coefficients");
}

RpcCamera::~RpcCamera() {
  if (transformer_) GDALDestroyRPCTransformer(transformer_);
  OgrTransformDeleter()(static_cast<OGRCoordinateTransformation*>(world_to_wgs84_));
  OgrTransformDeleter()(static_cast<OGRCoordinateTransformation*>(wgs84_to_world_));
}

void RpcCamera::ApplyCorrection(double* u, double* v) const {
  const double u0 = *u, v0 = *v;
  ApplyRpcBias(correction_, u0, v0, u, v);
}

void RpcCamera::RemoveCorrection(double* u, double* v) const {
  const auto& c = correction_;
  // Solve [1+c1 c2; c4 1+c5] (u0, v0) = (u - c0, v - c3).
  const double a = 1 + c[1], b = c[2], d = c[4], e = 1 + c[5];
  const double ru = *u - c[0], rv = *v - c[3];
  const double det = a * e - b * d;
  *u = (e * ru - b * rv) / det;
  *v = (a * rv - d * ru) / det;
}

void RpcCamera::ProjectBatch(const double* xyz, size_t n, double* uvh) const {
  std::vector<double> x(n), y(n), z(n);
  std::vector<int> ok(n, 0);
  for (size_t i = 0; i < n; ++i) { x[i] = xyz[3 * i]; y[i] = xyz[3 * i + 1]; z[i] = xyz[3 * i + 2]; }
  std::lock_guard<std::mutex> lock(mutex_);
  auto* to_wgs = static_cast<OGRCoordinateTransformation*>(world_to_wgs84_);
  to_wgs->Transform(static_cast<int>(n), x.data(), y.data(), z.data(), ok.data());
  std::vector<double> height = z;
  std::vector<int> ok2(n, 0);
  GDALRPCTransform(transformer_, TRUE, static_cast<int>(n), x.data(), y.data(), z.data(),
                   ok2.data());
  for (size_t i = 0; i < n; ++i) {
    if (!ok[i] || !ok2[i] || !std::isfinite(x[i]) || !std::isfinite(y[i])) {
      uvh[3 * i] = uvh[3 * i + 1] = uvh[3 * i + 2] = kNaN;
      continue;
    }
    double u = x[i] + kGdalToDimkit, v = y[i] + kGdalToDimkit;
    ApplyCorrection(&u, &v);
    uvh[3 * i] = u; uvh[3 * i + 1] = v; uvh[3 * i + 2] = height[i];
  }
}

void RpcCamera::UnprojectBatch(const double* uvh, size_t n, double* xyz) const {
  std::vector<double> x(n), y(n), z(n);
  std::vector<int> ok(n, 0), ok2(n, 0);
  for (size_t i = 0; i < n; ++i) {
    double u = uvh[3 * i], v = uvh[3 * i + 1];
    RemoveCorrection(&u, &v);
    x[i] = u - kGdalToDimkit; y[i] = v - kGdalToDimkit; z[i] = uvh[3 * i + 2];
  }
  std::lock_guard<std::mutex> lock(mutex_);
  GDALRPCTransform(transformer_, FALSE, static_cast<int>(n), x.data(), y.data(), z.data(),
                   ok.data());
  auto* to_world = static_cast<OGRCoordinateTransformation*>(wgs84_to_world_);
  to_world->Transform(static_cast<int>(n), x.data(), y.data(), z.data(), ok2.data());
  for (size_t i = 0; i < n; ++i) {
    const bool good = ok[i] && ok2[i];
    xyz[3 * i] = good ? x[i] : kNaN;
    xyz[3 * i + 1] = good ? y[i] : kNaN;
    xyz[3 * i + 2] = good ? z[i] : kNaN;
  }
}

bool RpcCamera::Project(const Eigen::Vector3d& X, Eigen::Vector3d* uvh) const {
  double out[3];
  ProjectBatch(X.data(), 1, out);
  if (!std::isfinite(out[0])) return false;
  *uvh = {out[0], out[1], out[2]};
  return true;
}

Eigen::Vector3d RpcCamera::Unproject(double u, double v, double height) const {
  const double in[3] = {u, v, height};
  double out[3];
  UnprojectBatch(in, 1, out);
  return {out[0], out[1], out[2]};
}

}  // namespace dimkit
