// COLMAP import against models written by tests/io/orientation_writers.h from known cameras:
// every supported model, text and binary, in a transformed frame; projections equal to 1e-6 px,
// and a model written in the wrong pixel convention is caught (0.5 px).
#include "io/colmap.h"

#include <fstream>
#include <iomanip>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/io/orientation_writers.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {
using testing::MaxProjectionGap;
using testing::NamedCameras;

NamedCameras Cameras(const OpenCvDistortion& d, bool square) {
  NamedCameras cams;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(M_PI + 0.05 * i, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix()
                                  .transpose();
    cams.emplace_back("im" + std::to_string(i),
                      PinholeCamera(640, 480, 900 + 10 * i, square ? 900 + 10 * i : 905 + 10 * i, 321.25 - i, 238.75 + i,
                                    d, r, Eigen::Vector3d(600000 + 30 * i, 6800000 - 20 * i, 300)));
  }
  return cams;
}

OpenCvDistortion For(const std::string& model) {
  OpenCvDistortion d;
  if (model == "SIMPLE_RADIAL" || model == "RADIAL" || model == "OPENCV") d.k1 = -0.09;
  if (model == "RADIAL" || model == "OPENCV") d.k2 = 0.03;
  if (model == "OPENCV") d.p1 = 0.0012, d.p2 = -0.0008;
  return d;
}

double Gap(const NamedCameras& original, const ColmapModel& m, const Similarity& t) {
  double worst = 0;
  for (size_t i = 0; i < original.size(); ++i) {
    const ColmapImage& im = m.images[i];
    EXPECT_EQ(im.name, original[i].first + ".tif");
    worst = std::max(worst, MaxProjectionGap(original[i].second, ColmapToPinhole(m.cameras.at(im.camera_id), im, t, "m")));
  }
  return worst;
}

TEST(Colmap, EveryModelTextAndBinaryProjectsLikeTheOriginal) {
  testing::ScratchDir dir;
  for (const std::string model : {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV"}) {
    const bool square = model.rfind("SIMPLE", 0) == 0 || model == "RADIAL";
    const NamedCameras cams = Cameras(For(model), square);
    for (bool binary : {false, true}) {
      const std::string d = dir.Path(model + (binary ? "_bin" : "_txt"));
      testing::WriteColmapModel(d, cams, model, binary);
      const ColmapModel m = ReadColmapModel(d);
      EXPECT_EQ(m.encoding, binary ? "binary" : "text");
      ASSERT_EQ(m.images.size(), 3u);
      EXPECT_EQ(m.cameras.at(1).model, model);
      EXPECT_LT(Gap(cams, m, {}), 1e-6) << model << (binary ? " binary" : " text");
    }
  }
}

TEST(Colmap, TransformToTheLidarFrame) {
  testing::ScratchDir dir;
  const NamedCameras cams = Cameras(For("OPENCV"), false);
  const double s = 0.25;
  const Eigen::Matrix3d a = Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.2, -0.1, 1).normalized()).toRotationMatrix();
  const Eigen::Vector3d b(600100, 6799900, 40);
  testing::WriteColmapModel(dir.Path("m"), cams, "OPENCV", true, s, a, b);
  const ColmapModel m = ReadColmapModel(dir.Path("m"));
  std::vector<double> matrix;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) matrix.push_back(s * a(r, c));
    matrix.push_back(b[r]);
  }
  for (double v : {0.0, 0.0, 0.0, 1.0}) matrix.push_back(v);
  const Similarity t = SimilarityFromMatrix(matrix, "test");
  EXPECT_NEAR(t.scale, s, 1e-12);
  EXPECT_LT(Gap(cams, m, t), 1e-6);
  const PinholeCamera c = ColmapToPinhole(m.cameras.at(1), m.images[0], t, "m");
  EXPECT_LT((c.center() - cams[0].second.center()).norm(), 1e-6);
  // Without the transform the cameras sit in COLMAP's frame: nothing projects alike.
  EXPECT_GT(Gap(cams, m, {}), 10);
  EXPECT_INPUT_ERROR(SimilarityFromMatrix({2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, "--transform x"),
                     "--transform x", "not a similarity");
  EXPECT_INPUT_ERROR(SimilarityFromMatrix({1, 0, 0}, "--transform y"), "expected 16 numbers");
}

// The check above would catch a wrong pixel convention: a model written with dimkit's
// convention instead of COLMAP's imports half a pixel off.
// COLMAP's WorldToImage for the models beyond OpenCV's five coefficients, transcribed from
// camera_models.h (3.8) plainly: normalised (u, v) -> COLMAP pixel.
Eigen::Vector2d NaiveColmap(const std::string& model, const std::vector<double>& p, double u, double v) {
  const bool one_f = model == "SIMPLE_RADIAL_FISHEYE" || model == "RADIAL_FISHEYE";
  const double f1 = p[0], f2 = one_f ? p[0] : p[1], c1 = one_f ? p[1] : p[2], c2 = one_f ? p[2] : p[3];
  const double* e = p.data() + (one_f ? 3 : 4);
  double x = u, y = v;
  if (model == "FULL_OPENCV") {
    const double r2 = u * u + v * v, r4 = r2 * r2, r6 = r4 * r2;
    const double radial = (1 + e[0] * r2 + e[1] * r4 + e[4] * r6) / (1 + e[5] * r2 + e[6] * r4 + e[7] * r6);
    x = u * radial + 2 * e[2] * u * v + e[3] * (r2 + 2 * u * u);
    y = v * radial + 2 * e[3] * u * v + e[2] * (r2 + 2 * v * v);
  } else if (model == "OPENCV_FISHEYE" || model == "SIMPLE_RADIAL_FISHEYE" || model == "RADIAL_FISHEYE") {
    const double r = std::sqrt(u * u + v * v), th = std::atan(r), t2 = th * th;
    double k[4] = {0, 0, 0, 0};
    const int nk = model == "OPENCV_FISHEYE" ? 4 : model == "RADIAL_FISHEYE" ? 2 : 1;
    for (int i = 0; i < nk; ++i) k[i] = e[i];
    const double thd = th * (1 + k[0] * t2 + k[1] * t2 * t2 + k[2] * t2 * t2 * t2 + k[3] * t2 * t2 * t2 * t2);
    x = u * thd / r, y = v * thd / r;
  } else if (model == "FOV") {
    const double w = e[0], r = std::sqrt(u * u + v * v);
    const double factor = std::atan(r * 2 * std::tan(w / 2)) / (r * w);
    x = u * factor, y = v * factor;
  } else if (model == "THIN_PRISM_FISHEYE") {
    const double r = std::sqrt(u * u + v * v), th = std::atan(r);
    const double uu = th * u / r, vv = th * v / r, r2 = uu * uu + vv * vv;
    const double radial = e[0] * r2 + e[1] * r2 * r2 + e[4] * r2 * r2 * r2 + e[5] * r2 * r2 * r2 * r2;
    x = uu + uu * radial + 2 * e[2] * uu * vv + e[3] * (r2 + 2 * uu * uu) + e[6] * r2;
    y = vv + vv * radial + 2 * e[3] * uu * vv + e[2] * (r2 + 2 * vv * vv) + e[7] * r2;
  }
  return {f1 * x + c1, f2 * y + c2};
}

TEST(Colmap, FisheyeFovThinPrismAndRationalModelsAreExact) {
  const std::vector<std::pair<std::string, std::vector<double>>> models = {
      {"FULL_OPENCV", {900, 905, 321.25, 238.75, -0.21, 0.07, 0.0012, -0.0008, -0.01, 0.05, 0.01, 0.002}},
      {"OPENCV_FISHEYE", {420, 421, 322.5, 241.5, 0.08, -0.02, 0.004, -0.001}},
      {"SIMPLE_RADIAL_FISHEYE", {420, 322.5, 241.5, 0.06}},
      {"RADIAL_FISHEYE", {420, 322.5, 241.5, 0.06, -0.01}},
      {"FOV", {700, 702, 318.5, 243.5, 0.95}},
      {"THIN_PRISM_FISHEYE", {420, 421, 322.5, 241.5, 0.05, -0.01, 0.0012, -0.0009, 0.002, -0.0005, 0.0011, -0.0007}},
  };
  for (const auto& [model, params] : models) {
    testing::ScratchDir dir;
    const NamedCameras cams = Cameras(OpenCvDistortion(), false);
    testing::WriteColmapModel(dir.Path("m"), cams, "PINHOLE", false);
    std::ostringstream line;
    line << std::setprecision(17) << "1 " << model << " 640 480";
    for (double v : params) line << " " << v;
    std::ofstream(dir.Path("m/cameras.txt")) << line.str() << "\n2 PINHOLE 640 480 900 900 320 240\n"
                                             << "3 PINHOLE 640 480 900 900 320 240\n";
    const ColmapModel m = ReadColmapModel(dir.Path("m"));
    const PinholeCamera cam = ColmapToPinhole(m.cameras.at(1), m.images[0], {}, "m");
    const Eigen::Matrix3d rc = m.images[0].q.normalized().toRotationMatrix();
    double worst = 0, round_trip = 0;
    for (int j = 0; j <= 12; ++j)
      for (int i = 0; i <= 16; ++i) {
        const double u = 639.0 * i / 16, v = 479.0 * j / 12;
        const Eigen::Vector3d X = cam.Unproject(u, v, 55);
        Eigen::Vector3d uvd;
        ASSERT_TRUE(cam.Project(X, &uvd)) << model;
        round_trip = std::max(round_trip, std::hypot(uvd.x() - u, uvd.y() - v));
        const Eigen::Vector3d xc = rc * X + m.images[0].t;
        const Eigen::Vector2d want = NaiveColmap(model, params, xc.x() / xc.z(), xc.y() / xc.z()) - Eigen::Vector2d(0.5, 0.5);
        worst = std::max(worst, (uvd.head<2>() - want).norm());
      }
    EXPECT_LT(worst, 1e-6) << model;
    EXPECT_LT(round_trip, 1e-6) << model;
  }
}

TEST(Colmap, StoredPointErrorsAreRecomputed) {
  testing::ScratchDir dir;
  const NamedCameras cams = Cameras(For("OPENCV"), false);
  std::vector<testing::ColmapTiePoint> ties;
  for (int k = 0; k < 5; ++k) {
    testing::ColmapTiePoint t;
    t.xyz = Eigen::Vector3d(600030 + 7 * k, 6799985 + 4 * k, 110 + k);
    for (size_t i = 0; i < cams.size(); ++i) {
      Eigen::Vector3d uvd;
      ASSERT_TRUE(cams[i].second.Project(t.xyz, &uvd));
      t.seen.emplace_back(int(i), Eigen::Vector2d(uvd.x() + 0.5, uvd.y() + 0.5));
    }
    ties.push_back(t);
  }
  testing::WriteColmapModel(dir.Path("m"), cams, "OPENCV", false, 1, Eigen::Matrix3d::Identity(),
                            Eigen::Vector3d::Zero(), 0.5, ties);
  ColmapModel m = ReadColmapModel(dir.Path("m"));
  ASSERT_EQ(m.points.size(), 5u);
  const ColmapErrorCheck good = CheckColmapPointErrors(m, "m");
  EXPECT_EQ(good.points, 5u);
  // The observations are exact projections: error 0 recomputed; the writer stores 0.5.
  EXPECT_LT(good.max_error_px, 1e-6);
  EXPECT_NEAR(good.max_difference_px, 0.5, 1e-6);
  for (ColmapPoint& p : m.points) p.error = 0;
  // One observation moved by 0.3 px: that point's mean error over its 3 views is 0.1 px.
  const auto [image, key] = m.points[2].track[0];
  for (ColmapImage& im : m.images)
    if (im.id == image) im.xy[key].x() += 0.3;
  const ColmapErrorCheck moved = CheckColmapPointErrors(m, "m");
  EXPECT_NEAR(moved.max_difference_px, 0.1, 1e-6);
  EXPECT_EQ(moved.worst_point, m.points[2].id);
}

TEST(Colmap, WrongPixelConventionIsCaught) {
  testing::ScratchDir dir;
  const NamedCameras cams = Cameras(For("PINHOLE"), false);
  testing::WriteColmapModel(dir.Path("m"), cams, "PINHOLE", false, 1, Eigen::Matrix3d::Identity(),
                            Eigen::Vector3d::Zero(), /*shift=*/0.0);
  const double gap = Gap(cams, ReadColmapModel(dir.Path("m")), {});
  EXPECT_GT(gap, 0.49);
  EXPECT_LT(gap, 0.75);
}

TEST(Colmap, BadModelsAreInputErrors) {
  testing::ScratchDir dir;
  const NamedCameras cams = Cameras(For("OPENCV"), false);
  testing::WriteColmapModel(dir.Path("t"), cams, "OPENCV", false);
  {  // a lens that folds inside the image (r (1 - 1.5 r^2) peaks at 94 px from the centre)
    std::ofstream(dir.Path("t/cameras.txt")) << "1 OPENCV 640 480 300 300 320 240 -1.5 0 0 0\n"
                                             << "2 OPENCV 640 480 900 900 320 240 0 0 0 0\n"
                                             << "3 OPENCV 640 480 900 900 320 240 0 0 0 0\n";
    const ColmapModel m = ReadColmapModel(dir.Path("t"));
    EXPECT_INPUT_ERROR(ColmapToPinhole(m.cameras.at(1), m.images[0], {}, "t"), "camera 1 (OPENCV)",
                       "not invertible over the 640 x 480 image");
  }
  std::ofstream(dir.Path("t/cameras.txt")) << "1 OPENCV 640 480 900 900 320 240 nan 0 0 0\n";
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("t")), "cameras.txt:1", "not a number");
  std::ofstream(dir.Path("t/cameras.txt")) << "1 OPENCV 640 480 900 900 320\n";
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("t")), "cameras.txt:1", "8 parameters");
  std::ofstream(dir.Path("t/cameras.txt")) << "7 PINHOLE 640 480 900 900 320 240\n";
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("t")), "images.txt", "uses camera 1");
  testing::WriteColmapModel(dir.Path("b"), cams, "OPENCV", true);
  std::filesystem::resize_file(dir.Path("b/images.bin"), 210);  // inside the third image
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("b")), "images.bin", "truncated");
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("none")), "not a folder");
  std::filesystem::create_directories(dir.Path("empty"));
  EXPECT_INPUT_ERROR(ReadColmapModel(dir.Path("empty")), "no cameras.txt or cameras.bin");
}

}  // namespace
}  // namespace dimkit::io
