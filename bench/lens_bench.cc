// Projection and unprojection through each lens model (core/lens.h): millions of points per
// second, single thread, medians of runs; the peer is OpenCV's projectPoints / undistortPoints
// on the same points with the same five coefficients, timed in the same run.
// Usage: lens_bench [runs=5] [points=1000000]
#include <chrono>
#include <functional>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>

#include "bench/bench_util.h"
#include "core/camera.h"

namespace {
using dimkit::Lens;
using dimkit::LensModel;
using dimkit::PinholeCamera;

double Seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  const auto flags = dimkit::bench::ParseFlags(argc, argv, 1);
  const int runs = flags.count("runs") ? std::stoi(flags.at("runs")) : 5;
  const size_t n = flags.count("points") ? std::stoul(flags.at("points")) : 1000000;
  const int w = 4000, h = 3000;
  const double f = 3500;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  std::vector<std::pair<std::string, Lens>> lenses;
  auto add = [&](const std::string& name, LensModel m, std::initializer_list<double> c) {
    Lens l;
    l.model = m;
    std::copy(c.begin(), c.end(), l.c.begin());
    lenses.emplace_back(name, l);
  };
  add("none", LensModel::kNone, {});
  add("opencv (5, fast path)", LensModel::kOpenCv, {-0.08, 0.03, 0.0005, -0.0003, -0.004});
  add("opencv rational", LensModel::kOpenCv, {-0.08, 0.03, 0.0005, -0.0003, -0.004, 0.01, 0.002, 0.0005});
  add("opencv_fisheye", LensModel::kOpenCvFisheye, {0.05, -0.01, 0.002, -0.0005});
  add("metashape", LensModel::kMetashape, {-0.08, 0.03, -0.004, 0.0008, 0.0005, -0.0003, 0.01, 0.0, 1e-4, -5e-5});
  Lens mm;
  mm.model = LensModel::kMicmac;
  dimkit::MicmacTerm t;
  t.kind = dimkit::MicmacTerm::Kind::kFraser;
  t.cx = 2011, t.cy = 1489, t.k = {-6.5e-9, 2.4e-16, -1e-23}, t.rmax = 2520, t.p1 = 1e-7, t.p2 = -5e-8, t.b1 = 2e-5;
  mm.terms.push_back(t);
  lenses.emplace_back("micmac fraser", mm);
  Lens c2m = mm;
  c2m.inverse = true;
  c2m.terms[0].k = {6.5e-9, -2.4e-16, 1e-23};
  lenses.emplace_back("micmac fraser C2M", c2m);

  // Points over the image at 50-150 m.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uu(0, w - 1), vv(0, h - 1), zz(50, 150);
  const PinholeCamera plain(w, h, f, f, 1999.5, 1499.5, dimkit::OpenCvDistortion{}, R, Eigen::Vector3d::Zero());
  std::vector<double> xyz(3 * n), pix(3 * n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d X = plain.Unproject(uu(rng), vv(rng), zz(rng));
    xyz[3 * i] = X.x(), xyz[3 * i + 1] = X.y(), xyz[3 * i + 2] = X.z();
    pix[3 * i] = uu(rng), pix[3 * i + 1] = vv(rng), pix[3 * i + 2] = 100;
  }
  std::printf("lens_bench: %zu points, %d runs, 1 thread, Mpts/s (median)\n", n, runs);
  std::printf("  %-24s %12s %12s\n", "model", "project", "unproject");
  std::vector<double> out(3 * n);
  for (const auto& [name, lens] : lenses) {
    const PinholeCamera cam = PinholeCamera::WithLens(w, h, f, f, 1999.5, 1499.5, lens, R, Eigen::Vector3d::Zero());
    std::vector<double> tp, tu;
    for (int r = 0; r < runs; ++r) {
      tp.push_back(Seconds([&] {
        for (size_t i = 0; i < n; ++i) {
          Eigen::Vector3d o;
          cam.Project({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}, &o);
          out[3 * i] = o.x();
        }
      }));
      tu.push_back(Seconds([&] {
        for (size_t i = 0; i < n; ++i) out[3 * i] = cam.Unproject(pix[3 * i], pix[3 * i + 1], 100).x();
      }));
    }
    std::printf("  %-24s %12.2f %12.2f\n", name.c_str(), n / dimkit::bench::Median(tp) / 1e6,
                n / dimkit::bench::Median(tu) / 1e6);
  }
  // Peer: OpenCV with the five coefficients.
  std::vector<cv::Point3d> obj(n);
  std::vector<cv::Point2d> img(n), und;
  for (size_t i = 0; i < n; ++i) obj[i] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}, img[i] = {pix[3 * i], pix[3 * i + 1]};
  const cv::Mat K = (cv::Mat_<double>(3, 3) << f, 0, 1999.5, 0, f, 1499.5, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.08, 0.03, 0.0005, -0.0003, -0.004);
  std::vector<double> tp, tu;
  for (int r = 0; r < runs; ++r) {
    std::vector<cv::Point2d> p;
    tp.push_back(Seconds([&] { cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, p); }));
    tu.push_back(Seconds([&] { cv::undistortPoints(img, und, K, D); }));
  }
  std::printf("  %-24s %12.2f %12.2f   (OpenCV projectPoints / undistortPoints, 5 coefficients)\n", "peer opencv",
              n / dimkit::bench::Median(tp) / 1e6, n / dimkit::bench::Median(tu) / 1e6);
  return 0;
}
