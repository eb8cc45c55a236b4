#include "sim/pushbroom.h"

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Dense>
#include <ogr_spatialref.h>

#include "core/crs_transform.h"
#include "core/error.h"

namespace dimkit::sim {

void PushbroomSensor::Ray(double u, double v, Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  *origin = c0 + v * step * along;
  *dir = (R * Eigen::Vector3d((u - cx) / f, 0, 1)).normalized();
}

bool PushbroomSensor::Project(const Eigen::Vector3d& X, double* u, double* v) const {
  // The scan plane of every line has normal n = R's 2nd column; line v's plane passes C(v).
  const Eigen::Vector3d n = R.col(1);
  const double denom = n.dot(along) * step;
  if (std::abs(denom) < 1e-12) return false;
  *v = n.dot(X - c0) / denom;
  const Eigen::Vector3d s = R.transpose() * (X - (c0 + *v * step * along));
  if (s.z() <= 0) return false;
  *u = f * s.x() / s.z() + cx;
  return true;
}

PushbroomSensor MakePushbroom(int width, int height, double gsd, double altitude, double ground_z,
                              const Eigen::Vector2d& centre, double pitch) {
  PushbroomSensor s;
  s.width = width;
  s.height = height;
  const double slant = altitude / std::cos(pitch);
  s.f = slant / gsd;
  s.cx = (width - 1) / 2.0;
  s.along = Eigen::Vector3d(0, -1, 0);  // fly south so image rows go down the map, north up
  s.step = gsd;                          // one ground sample per line
  // Look direction: down, tilted along track by the pitch (positive = looking ahead).
  const Eigen::Vector3d look = Eigen::Vector3d(0, -std::sin(pitch), -std::cos(pitch)).normalized();
  const Eigen::Vector3d across(1, 0, 0);  // image columns go east
  const Eigen::Vector3d normal = look.cross(across).normalized();
  s.R.col(0) = across;
  s.R.col(1) = normal;
  s.R.col(2) = look;
  // Line (height - 1) / 2 looks at the centre: its origin is where the look ray leaves that point.
  const Eigen::Vector3d target(centre.x(), centre.y(), ground_z);
  const Eigen::Vector3d c_mid = target - look * slant;
  s.c0 = c_mid - ((height - 1) / 2.0) * s.step * s.along;
  return s;
}

namespace {

// The 20 RPC00B terms of normalised (P = lat, L = lon, H).
void Terms(double P, double L, double H, double* t) {
  const double v[20] = {1, L, P, H, L * P, L * H, P * H, L * L, P * P, H * H, P * L * H, L * L * L,
                        L * P * P, L * H * H, L * L * P, P * P * P, P * H * H, L * L * H, P * P * H, H * H * H};
  for (int i = 0; i < 20; ++i) t[i] = v[i];
}

// Fits value = Num(t) / Den(t) with den[0] = 1, by iteratively reweighted linear least squares.
void FitRatio(const std::vector<std::array<double, 20>>& T, const std::vector<double>& value,
              std::array<double, 20>* num, std::array<double, 20>* den) {
  const size_t n = T.size();
  std::vector<double> weight(n, 1.0);
  Eigen::VectorXd x(39);
  for (int it = 0; it < 5; ++it) {
    Eigen::MatrixXd A(n, 39);
    Eigen::VectorXd b(n);
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 20; ++k) A(i, k) = T[i][k] * weight[i];
      for (int k = 1; k < 20; ++k) A(i, 19 + k) = -value[i] * T[i][k] * weight[i];
      b[i] = value[i] * weight[i];
    }
    // A tiny ridge keeps the cubic terms bounded where the grid does not constrain them.
    Eigen::MatrixXd N = A.transpose() * A;
    N.diagonal().array() += 1e-12 * N.diagonal().maxCoeff();
    x = N.ldlt().solve(A.transpose() * b);
    for (size_t i = 0; i < n; ++i) {
      double d = 1;
      for (int k = 1; k < 20; ++k) d += x[19 + k] * T[i][k];
      weight[i] = 1.0 / d;
    }
  }
  for (int k = 0; k < 20; ++k) (*num)[k] = x[k];
  (*den)[0] = 1;
  for (int k = 1; k < 20; ++k) (*den)[k] = x[19 + k];
}

}  // namespace

RpcCoefficients FitRpc(const PushbroomSensor& s, const Eigen::Vector3d& origin, const std::string& crs,
                       double h_min, double h_max, double* residual_px) {
  OGRSpatialReference world, wgs84;
  DIMKIT_REQUIRE(ReadCrs(crs, &world), "crs: '", crs, "' is not a CRS PROJ knows");
  DIMKIT_CHECK(ReadCrs("EPSG:4979", &wgs84));
  // Exact only, as the RPC camera that will read these RPCs transforms (core/crs_transform.h):
  // with a ballpark step here, the fitted RPCs and the camera would disagree by that step.
  const OgrTransform to_wgs = ExactTransform(world, wgs84);
  DIMKIT_REQUIRE(to_wgs != nullptr, "crs: no exact transformation from '", crs, "' to WGS84 (EPSG:4979)");
  // Ground samples: rays of a grid of pixels intersected with planes of constant height.
  auto sample = [&](int nu, int nv, int nh, std::vector<Eigen::Vector3d>* geo, std::vector<Eigen::Vector2d>* px) {
    for (int k = 0; k < nh; ++k)
      for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
          const double u = (s.width - 1) * i / double(nu - 1), v = (s.height - 1) * j / double(nv - 1);
          const double h = h_min + (h_max - h_min) * k / double(nh - 1);
          Eigen::Vector3d o, d;
          s.Ray(u, v, &o, &d);
          const Eigen::Vector3d X = o + d * ((h - o.z()) / d.z()) + origin;
          double x = X.x(), y = X.y(), z = X.z();
          DIMKIT_CHECK(to_wgs->Transform(1, &x, &y, &z));
          geo->emplace_back(x, y, z);  // lon, lat, ellipsoidal height
          px->emplace_back(u, v);
        }
  };
  std::vector<Eigen::Vector3d> geo;
  std::vector<Eigen::Vector2d> px;
  sample(21, 21, 9, &geo, &px);
  RpcCoefficients c;
  Eigen::Vector3d lo = geo[0], hi = geo[0];
  Eigen::Vector2d plo = px[0], phi = px[0];
  for (size_t i = 0; i < geo.size(); ++i) {
    lo = lo.cwiseMin(geo[i]); hi = hi.cwiseMax(geo[i]);
    plo = plo.cwiseMin(px[i]); phi = phi.cwiseMax(px[i]);
  }
  c.long_off = (lo.x() + hi.x()) / 2; c.long_scale = (hi.x() - lo.x()) / 2;
  c.lat_off = (lo.y() + hi.y()) / 2; c.lat_scale = (hi.y() - lo.y()) / 2;
  c.height_off = (lo.z() + hi.z()) / 2; c.height_scale = std::max(1.0, (hi.z() - lo.z()) / 2);
  c.samp_off = (plo.x() + phi.x()) / 2; c.samp_scale = (phi.x() - plo.x()) / 2;
  c.line_off = (plo.y() + phi.y()) / 2; c.line_scale = (phi.y() - plo.y()) / 2;
  std::vector<std::array<double, 20>> T(geo.size());
  std::vector<double> sn(geo.size()), ln(geo.size());
  for (size_t i = 0; i < geo.size(); ++i) {
    Terms((geo[i].y() - c.lat_off) / c.lat_scale, (geo[i].x() - c.long_off) / c.long_scale,
          (geo[i].z() - c.height_off) / c.height_scale, T[i].data());
    sn[i] = (px[i].x() - c.samp_off) / c.samp_scale;
    ln[i] = (px[i].y() - c.line_off) / c.line_scale;
  }
  FitRatio(T, sn, &c.samp_num, &c.samp_den);
  FitRatio(T, ln, &c.line_num, &c.line_den);
  // Check on a denser, offset grid.
  std::vector<Eigen::Vector3d> cg;
  std::vector<Eigen::Vector2d> cp;
  sample(33, 33, 7, &cg, &cp);
  double worst = 0;
  for (size_t i = 0; i < cg.size(); ++i) {
    double t[20];
    Terms((cg[i].y() - c.lat_off) / c.lat_scale, (cg[i].x() - c.long_off) / c.long_scale,
          (cg[i].z() - c.height_off) / c.height_scale, t);
    double sn_num = 0, sn_den = 0, ln_num = 0, ln_den = 0;
    for (int k = 0; k < 20; ++k) {
      sn_num += c.samp_num[k] * t[k]; sn_den += c.samp_den[k] * t[k];
      ln_num += c.line_num[k] * t[k]; ln_den += c.line_den[k] * t[k];
    }
    const double u = sn_num / sn_den * c.samp_scale + c.samp_off, v = ln_num / ln_den * c.line_scale + c.line_off;
    worst = std::max(worst, std::hypot(u - cp[i].x(), v - cp[i].y()));
  }
  if (residual_px) *residual_px = worst;
  return c;
}

}  // namespace dimkit::sim
