// Lenses of core/lens.h inside PinholeCamera: every model inverts to 1e-9 over its image, crops
// and pyramid levels are the same function, a polynomial that folds stops at its fold (nothing
// beyond it projects), and the scene file holds every model exactly.
#include "core/lens.h"

#include <fstream>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/camera.h"
#include "io/scene_io.h"
#include "matching/geometry.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {

Eigen::Matrix3d Nadir() {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return r;
}

std::vector<std::pair<std::string, Lens>> Lenses() {
  std::vector<std::pair<std::string, Lens>> out;
  auto add = [&](LensModel m, std::initializer_list<double> c) {
    Lens l;
    l.model = m;
    std::copy(c.begin(), c.end(), l.c.begin());
    out.emplace_back(LensModelName(m), l);
  };
  add(LensModel::kOpenCv, {-0.21, 0.07, 0.0012, -0.0008, -0.01, 0.05, 0.01, 0.002});
  add(LensModel::kOpenCvFisheye, {0.08, -0.02, 0.004, -0.001});
  add(LensModel::kFov, {0.9});
  add(LensModel::kThinPrismFisheye, {0.05, -0.01, 0.0012, -0.0009, 0.002, -0.0005, 0.0011, -0.0007});
  add(LensModel::kMetashape, {-0.09, 0.05, -0.012, 0.002, 0.0011, -0.0007, 0.02, -0.01, 5e-4, -2e-4});
  Lens m;
  m.model = LensModel::kMicmac;
  MicmacTerm t;
  t.cx = 411, t.cy = 322, t.k = {-2.9e-7, 1.6e-13}, t.rmax = 600;
  m.terms.push_back(t);
  MicmacTerm e;
  e.kind = MicmacTerm::Kind::kEbner, e.state = 300, e.k = {1e-4, -2e-5, 3e-8, -1e-8, 2e-8, 1e-8, 1e-11, -2e-11, 1e-11, 2e-11, 1e-15, -1e-15};
  m.terms.push_back(e);
  m.has_affine = true, m.affine = {1.5, 1.0001, 0.0002, -0.5, -0.0001, 0.9998};
  out.emplace_back("micmac", m);
  Lens c2m = m;
  c2m.inverse = true;
  out.emplace_back("micmac-c2m", c2m);
  return out;
}

TEST(Lens, EveryModelInvertsOverTheImageAndCropsAndLevelsAgree) {
  for (const auto& [name, lens] : Lenses()) {
    const PinholeCamera cam = PinholeCamera::WithLens(800, 600, 520, 522, 401.5, 298.25, lens, Nadir(), {0, 0, 100});
    EXPECT_EQ(cam.LensProblem(), "") << name;
    double worst = 0;
    for (int j = 0; j <= 20; ++j)
      for (int i = 0; i <= 20; ++i) {
        const double u = 799.0 * i / 20, v = 599.0 * j / 20;
        Eigen::Vector3d back;
        ASSERT_TRUE(cam.Project(cam.Unproject(u, v, 40), &back)) << name;
        worst = std::max(worst, std::hypot(back.x() - u, back.y() - v));
      }
    EXPECT_LT(worst, 1e-9) << name;
    const PinholeCamera crop = cam.Cropped(120, 50, 300, 200), level = cam.Scaled(4, 200, 150);
    const Eigen::Vector3d X = cam.Unproject(300.3, 211.7, 35);
    Eigen::Vector3d a, b, c;
    ASSERT_TRUE(cam.Project(X, &a) && crop.Project(X, &b) && level.Project(X, &c)) << name;
    EXPECT_NEAR(b.x() + 120, a.x(), 1e-9) << name;
    EXPECT_NEAR(b.y() + 50, a.y(), 1e-9) << name;
    EXPECT_NEAR((c.x() + 0.5) * 4 - 0.5, a.x(), 1e-9) << name;
    EXPECT_NEAR((c.y() + 0.5) * 4 - 0.5, a.y(), 1e-9) << name;
  }
}

TEST(Lens, SceneFilesHoldEveryModel) {
  testing::ScratchDir dir;
  for (const auto& [name, lens] : Lenses()) {
    const PinholeCamera cam = PinholeCamera::WithLens(800, 600, 520, 522, 401.5, 298.25, lens, Nadir(), {0, 0, 100});
    io::WritePinholeCamera(dir.Path(name + ".json"), cam);
    const auto back = io::ReadCamera(dir.Path(name + ".json"), "", "");
    const Eigen::Vector3d X = cam.Unproject(700.5, 20.25, 33);
    Eigen::Vector3d a, b;
    ASSERT_TRUE(cam.Project(X, &a) && back->Project(X, &b)) << name;
    EXPECT_LT((a - b).norm(), 1e-9) << name;
  }
  // Bad lens blocks name the file and field.
  std::ofstream(dir.Path("bad.json")) << R"({"model": "pinhole", "width": 10, "height": 10, "fx": 10, "fy": 10,
    "cx": 5, "cy": 5, "lens": {"model": "kannala"}, "rotation": [[1,0,0],[0,1,0],[0,0,1]], "center": [0,0,0]})";
  EXPECT_INPUT_ERROR(io::ReadCamera(dir.Path("bad.json"), "", ""), "bad.json", "lens.model", "unknown lens model 'kannala'");
  std::ofstream(dir.Path("fold.json")) << R"({"model": "pinhole", "width": 800, "height": 600, "fx": 300, "fy": 300,
    "cx": 400, "cy": 300, "distortion": {"k1": -1.5}, "rotation": [[1,0,0],[0,1,0],[0,0,1]], "center": [0,0,0]})";
  EXPECT_INPUT_ERROR(io::ReadCamera(dir.Path("fold.json"), "", ""), "fold.json", "field 'distortion'", "not invertible");
}

// The issue's drone camera, forced through OpenCV's model: k1 -0.36, k2 0.19, k3 -0.08 fitted
// over the image turns over at r ~ 1.1, beyond the image's 0.73.
PinholeCamera Drone(const Eigen::Vector3d& centre) {
  OpenCvDistortion d;
  d.k1 = -0.36, d.k2 = 0.19, d.k3 = -0.08;
  return PinholeCamera(1280, 960, 1100, 1100, 639.5, 479.5, d, Nadir(), centre);
}

TEST(Lens, NothingProjectsBeyondTheFold) {
  const PinholeCamera cam = Drone({0, 0, 40});
  // r (1 + k1 r^2 + k2 r^4 + k3 r^6) has its maximum where 1 - 1.08 r^2 + 0.95 r^4 - 0.56 r^6 = 0.
  double r = 0.5;
  for (int it = 0; it < 50; ++it) {
    const double f = 1 - 1.08 * r * r + 0.95 * std::pow(r, 4) - 0.56 * std::pow(r, 6);
    const double df = -2.16 * r + 3.8 * std::pow(r, 3) - 3.36 * std::pow(r, 5);
    r -= f / df;
  }
  EXPECT_NEAR(cam.valid_radius(), r, 0.01);
  EXPECT_LE(cam.valid_radius(), r);
  // A ray at 1.3 r: OpenCV's polynomial folds it back into the image; dimkit refuses it.
  const double a = 1.3 * r;
  std::vector<cv::Point3d> obj{{a, 0, 1}};
  std::vector<cv::Point2d> img;
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 1100, 0, 639.5, 0, 1100, 479.5, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.36, 0.19, 0, 0, -0.08);
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
  EXPECT_GT(img[0].x, 0);
  EXPECT_LT(img[0].x, 1280);  // folded back inside the image by OpenCV
  Eigen::Vector3d uvd;
  EXPECT_FALSE(cam.Project(Nadir().transpose() * Eigen::Vector3d(a * 30, 0, 30) + cam.center(), &uvd));
  // A pixel beyond the largest radius the lens reaches has no ray (rather than one past the fold).
  EXPECT_FALSE(cam.Unproject(639.5 + 1100 * 0.8, 479.5, 10).allFinite());
  EXPECT_TRUE(cam.Unproject(1279, 959, 10).allFinite());
}

TEST(Lens, HypothesisStepsOfAStrongLensMatchOpenCvsOwnPerPointMotion) {
  // Frame 0018 with a neighbour 12 m away: the 9 x 9 grid moves at most a few hundred pixels
  // between 25 and 50 m, as OpenCV's undistortPoints / projectPoints say, not tens of thousands.
  const PinholeCamera ref = Drone({0, 0, 0}), query = Drone({12, 3, 0.5});
  const double dimkit = matching::MaxPixelMotion(ref, query, 25, 50);
  cv::Mat K = (cv::Mat_<double>(3, 3) << 1100, 0, 639.5, 0, 1100, 479.5, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << -0.36, 0.19, 0, 0, -0.08);
  double opencv = 0;
  for (int j = 0; j < 9; ++j)
    for (int i = 0; i < 9; ++i) {
      std::vector<cv::Point2d> px{{1279.0 * i / 8, 959.0 * j / 8}}, n;
      cv::undistortPoints(px, n, K, D);
      cv::Point2d p[2];
      for (int k = 0; k < 2; ++k) {
        const double z = k ? 50 : 25;
        const Eigen::Vector3d X = ref.center() + Nadir().transpose() * Eigen::Vector3d(n[0].x * z, n[0].y * z, z);
        const Eigen::Vector3d xq = Nadir() * (X - query.center());
        std::vector<cv::Point3d> obj{{xq.x(), xq.y(), xq.z()}};
        std::vector<cv::Point2d> img;
        cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
        p[k] = img[0];
      }
      opencv = std::max(opencv, std::hypot(p[0].x - p[1].x, p[0].y - p[1].y));
    }
  EXPECT_GT(opencv, 100);
  EXPECT_LT(opencv, 1000);
  EXPECT_NEAR(dimkit, opencv, 0.01 * opencv);
}

}  // namespace
}  // namespace dimkit
