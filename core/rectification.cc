#include "core/rectification.h"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/lens_fit.h"

namespace dimkit {
namespace {

cv::Mat CvK(const PinholeCamera& c) {
  return cv::Mat((cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1));
}
cv::Mat CvD(const PinholeCamera& c) {
  OpenCvDistortion t = c.distortion();
  if (!c.lens().IsOpenCv()) {
    // stereoRectify uses the distortion only to size the rectified cameras (alpha); OpenCV's
    // model fitted to the lens over the image is enough for that. The maps use the lens itself.
    OpenCvIntrinsics start;
    start.fx = c.fx(), start.fy = c.fy(), start.cx = c.cx(), start.cy = c.cy();
    const LensFit fit = FitLensModel(
        [&](double a, double b) {
          const Eigen::Vector2d d = c.Distort({a, b});
          return Eigen::Vector2d(c.fx() * d.x() + c.cx(), c.fy() * d.y() + c.cy());
        },
        c.Width(), c.Height(), start);
    t = fit.model.distortion;
  }
  return cv::Mat((cv::Mat_<double>(1, 5) << t.k1, t.k2, t.p1, t.p2, t.k3));
}

}  // namespace

AlignMaps BuildAlignMaps(int w, int h, int aw, int ah, const PointMap& forward, const PointMap& inverse) {
  AlignMaps m{RasterF(aw, ah), RasterF(aw, ah), RasterF(w, h), RasterF(w, h)};
  for (int y = 0; y < ah; ++y)
    for (int x = 0; x < aw; ++x) {
      double u, v;
      inverse(x, y, &u, &v);
      m.to_x.At(x, y) = float(u);
      m.to_y.At(x, y) = float(v);
    }
  const float none = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double u, v;
      forward(x, y, &u, &v);
      const bool in = u >= 0 && v >= 0 && u <= aw - 1 && v <= ah - 1;
      m.from_x.At(x, y) = in ? float(u) : none;
      m.from_y.At(x, y) = in ? float(v) : none;
    }
  return m;
}

RectifiedPair::RectifiedPair(const PinholeCamera& a, const PinholeCamera& b, double alpha, bool turn)
    : first_(a), second_(b), width_(a.Width()), height_(a.Height()) {
  DIMKIT_CHECK(a.Width() == b.Width() && a.Height() == b.Height());
  // Camera b's frame from camera a's: x_b = R x_a + T, with x = R_c (X - C).
  const Eigen::Matrix3d R = b.rotation() * a.rotation().transpose();
  const Eigen::Vector3d T = b.rotation() * (a.center() - b.center());
  cv::Mat Rc, Tc, R1, R2, P1, P2, Q;
  cv::eigen2cv(R, Rc);
  cv::eigen2cv(T, Tc);
  cv::stereoRectify(CvK(a), CvD(a), CvK(b), CvD(b), cv::Size(width_, height_), Rc, Tc, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, alpha);
  cv::cv2eigen(R1, rect_rotation_[0]);
  cv::cv2eigen(R2, rect_rotation_[1]);
  cv::cv2eigen(P1, projection_[0]);
  cv::cv2eigen(P2, projection_[1]);
  vertical_ = std::fabs(P2.at<double>(1, 3)) > std::fabs(P2.at<double>(0, 3));
  turned_ = turn || vertical_;
  k_ = projection_[0].leftCols<3>();
  focal_ = k_(0, 0);
  baseline_ = (a.center() - b.center()).norm();
  rotation_ = rect_rotation_[0] * a.rotation();
  // P2's last column is f (Tx, Ty, 0) in the first rectified frame: the first image's row (or
  // column) coordinate minus the second's is -f Tx / z (-f Ty / z), and the quarter turn maps a
  // row coordinate y to h - 1 - y.
  sign_ = vertical_ ? (P2.at<double>(1, 3) > 0 ? 1 : -1) : (P2.at<double>(0, 3) < 0 ? 1 : -1);
  const PinholeCamera* cams[2] = {&first_, &second_};
  for (int i = 0; i < 2; ++i) {
    const PinholeCamera& c = *cams[i];
    Eigen::Matrix3d ki;
    ki << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1;
    homography_[i] = k_ * rect_rotation_[i] * ki.inverse();
  }
}

bool RectifiedPair::ProjectAligned(int i, const Eigen::Vector3d& X, Eigen::Vector3d* out) const {
  const Eigen::Vector3d x1 = rotation_ * (X - first_.center());
  const Eigen::Vector3d p = projection_[i] * x1.homogeneous();
  if (!(p[2] > 0)) return false;
  double u = p[0] / p[2], v = p[1] / p[2];
  if (turned_) QuarterTurn(u, v, height_, &u, &v);
  *out = {u, v, x1[2]};
  return true;
}

Eigen::Vector3d RectifiedPair::UnprojectAligned(int i, double x, double y, double z) const {
  double u = x, v = y;
  if (turned_) QuarterUnturn(x, y, height_, &u, &v);
  // P_i = K [I | t_i] in the first rectified frame: x1 = z K^-1 (u, v, 1) - t_i.
  const Eigen::Vector3d t = k_.inverse() * projection_[i].col(3);
  const Eigen::Vector3d x1 = z * (k_.inverse() * Eigen::Vector3d(u, v, 1.0)) - t;
  return first_.center() + rotation_.transpose() * x1;
}

AlignMaps RectifiedPair::Maps(int i) const {
  DIMKIT_CHECK(i == 0 || i == 1);
  const PinholeCamera& cam = i == 0 ? first_ : second_;
  const int w = width_, h = height_;
  cv::Mat Ri, Pi;
  cv::eigen2cv(rect_rotation_[i], Ri);
  cv::eigen2cv(Eigen::Matrix<double, 3, 4>(projection_[i]), Pi);
  // Rectified -> native with the distortion (initUndistortRectifyMap), native -> rectified by
  // undistorting every pixel (undistortPoints).
  cv::Mat mx, my;
  std::vector<cv::Point2f> native, rect;
  if (cam.lens().IsOpenCv()) {
    cv::initUndistortRectifyMap(CvK(cam), CvD(cam), Ri, Pi, cv::Size(w, h), CV_32FC1, mx, my);
    if (std::isfinite(cam.valid_radius())) {
      // OpenCV's polynomial folds rays beyond the lens's one-to-one radius back into the image:
      // those rectified pixels have no native pixel.
      const Eigen::Matrix3d kpi = projection_[i].leftCols<3>().inverse();
      const double r2max = cam.valid_radius() * cam.valid_radius();
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const Eigen::Vector3d ray = rect_rotation_[i].transpose() * (kpi * Eigen::Vector3d(x, y, 1));
          const double a = ray.x() / ray.z(), b = ray.y() / ray.z();
          if (!(ray.z() > 0 && a * a + b * b <= r2max)) mx.at<float>(y, x) = my.at<float>(y, x) = NAN;
        }
    }
    native.reserve(size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) native.emplace_back(float(x), float(y));
    cv::undistortPoints(native, rect, CvK(cam), CvD(cam), Ri, Pi);
  } else {
    // The same two maps through the camera's own lens: a rectified pixel's ray
    // R_i^T K'^-1 (x, y, 1) projected by the camera, and a native pixel undistorted to its ray
    // then sent through K' R_i.
    const Eigen::Matrix3d kp = projection_[i].leftCols<3>(), kpi = kp.inverse();
    const Eigen::Matrix3d& ri = rect_rotation_[i];
    mx.create(h, w, CV_32FC1);
    my.create(h, w, CV_32FC1);
    rect.resize(size_t(w) * h);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector3d ray = ri.transpose() * (kpi * Eigen::Vector3d(x, y, 1));
        Eigen::Vector3d uvd;
        const bool ok = ray.z() > 0 && cam.Project(cam.center() + cam.rotation().transpose() * ray, &uvd);
        mx.at<float>(y, x) = ok ? float(uvd.x()) : nan;
        my.at<float>(y, x) = ok ? float(uvd.y()) : nan;
        const Eigen::Vector2d ab = cam.Undistort({(x - cam.cx()) / cam.fx(), (y - cam.cy()) / cam.fy()});
        const Eigen::Vector3d q = kp * (ri * Eigen::Vector3d(ab.x(), ab.y(), 1));
        rect[size_t(y) * w + size_t(x)] = ab.allFinite() && q.z() > 0 ? cv::Point2f(float(q.x() / q.z()), float(q.y() / q.z()))
                                                                      : cv::Point2f(nan, nan);
      }
  }
  const bool turn = turned_;
  return BuildAlignMaps(
      w, h, Width(), Height(),
      [&](double x, double y, double* u, double* v) {
        const cv::Point2f p = rect[size_t(y) * w + size_t(x)];
        if (turn) QuarterTurn(p.x, p.y, h, u, v); else { *u = p.x; *v = p.y; }
      },
      [&](double x, double y, double* u, double* v) {
        double rx = x, ry = y;
        if (turn) QuarterUnturn(x, y, h, &rx, &ry);
        const int ix = int(std::lround(rx)), iy = int(std::lround(ry));
        if (ix < 0 || iy < 0 || ix >= w || iy >= h) { *u = *v = NAN; return; }
        *u = mx.at<float>(iy, ix);
        *v = my.at<float>(iy, ix);
      });
}

}  // namespace dimkit
