#include "matching/priors.h"

#include <cmath>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "matching/geometry.h"
#include "matching/sift.h"
#include "matching/sweep.h"

namespace dimkit::matching {
namespace {

class HomographyPrior : public PairPrior {
 public:
  HomographyPrior(const Eigen::Matrix3d& h, bool turn, int inliers, int matches, int ref_w, int ref_h)
      : h_(h), turn_(turn), inliers_(inliers), matches_(matches), ref_w_(ref_w), ref_h_(ref_h) {}
  AlignMaps Maps(int s, bool reference, int w, int h) const override {
    // The aligned geometry is the reference's at this level, turned or not.
    const int rw = LevelSize(ref_w_, s), hgt = LevelSize(ref_h_, s);
    const int aw = turn_ ? hgt : rw, ah = turn_ ? rw : hgt;
    if (reference) {
      DIMKIT_CHECK(w == rw && h == hgt);
      return BuildAlignMaps(w, hgt, aw, ah,
                       [&](double x, double y, double* u, double* v) { turn_ ? QuarterTurn(x, y, hgt, u, v) : (*u = x, *v = y, void()); },
                       [&](double x, double y, double* u, double* v) { turn_ ? QuarterUnturn(x, y, hgt, u, v) : (*u = x, *v = y, void()); });
    }
    // The full-resolution homography at level s: p_s = (p + 0.5) / s - 0.5.
    Eigen::Matrix3d S;
    S << 1.0 / s, 0, 0.5 / s - 0.5, 0, 1.0 / s, 0.5 / s - 0.5, 0, 0, 1;
    const Eigen::Matrix3d H = S * h_ * S.inverse(), Hi = H.inverse();
    auto apply = [](const Eigen::Matrix3d& m, double x, double y, double* u, double* v) {
      const Eigen::Vector3d p = m * Eigen::Vector3d(x, y, 1);
      *u = p[2] > 0 ? p[0] / p[2] : NAN;
      *v = p[2] > 0 ? p[1] / p[2] : NAN;
    };
    return BuildAlignMaps(w, h, aw, ah,
                     [&](double x, double y, double* u, double* v) {
                       double rx, ry;
                       apply(H, x, y, &rx, &ry);
                       if (turn_) QuarterTurn(rx, ry, hgt, u, v); else { *u = rx; *v = ry; }
                     },
                     [&](double x, double y, double* u, double* v) {
                       double rx = x, ry = y;
                       if (turn_) QuarterUnturn(x, y, hgt, &rx, &ry);
                       apply(Hi, rx, ry, u, v);
                     });
  }
  nlohmann::json ToJson() const override {
    return {{"prior", "homography"}, {"rotated_90", turn_}, {"matches", matches_}, {"inliers", inliers_},
            {"h", {h_(0, 0), h_(0, 1), h_(0, 2), h_(1, 0), h_(1, 1), h_(1, 2), h_(2, 0), h_(2, 1), h_(2, 2)}}};
  }

 private:
  Eigen::Matrix3d h_;  // query -> reference, full resolution
  bool turn_;
  int inliers_, matches_, ref_w_, ref_h_;
};

class EpipolarPrior : public PairPrior {
 public:
  EpipolarPrior(const PinholeCamera& ref, const PinholeCamera& query, bool turn)
      : ref_(ref), query_(query), turn_(turn) {}
  AlignMaps Maps(int s, bool reference, int w, int h) const override {
    auto rs = ScaleCamera(ref_, s), qs = ScaleCamera(query_, s);
    const auto& a = static_cast<const PinholeCamera&>(*rs);
    DIMKIT_CHECK(a.Width() == w && a.Height() == h);
    // alpha 1: every native pixel stays in the rectified image.
    return RectifiedPair(a, static_cast<const PinholeCamera&>(*qs), 1.0, turn_).Maps(reference ? 0 : 1);
  }
  nlohmann::json ToJson() const override { return {{"prior", "epipolar"}, {"rotated_90", turn_}}; }

 private:
  PinholeCamera ref_, query_;
  bool turn_;
};

}  // namespace

bool ParallaxAlongColumns(const Camera& ref, const Camera& query, double value) {
  const double u = (ref.Width() - 1) / 2.0, v = (ref.Height() - 1) / 2.0;
  Eigen::Vector3d q, a, b;
  const Eigen::Vector3d X = ref.Unproject(u, v, value);
  if (!query.Project(X, &q)) return false;
  const double step = query.ValueIsHeight() ? 10.0 : 0.1 * q[2];
  if (!ref.Project(query.Unproject(q[0], q[1], q[2] + step), &a) ||
      !ref.Project(query.Unproject(q[0], q[1], q[2] - step), &b))
    return false;
  return std::fabs(a[1] - b[1]) > std::fabs(a[0] - b[0]);
}

std::unique_ptr<PairPrior> MakeEpipolarPrior(const Camera& ref, const Camera& query, Rotate rotate,
                                             double value, const std::string& pair) {
  const auto* a = dynamic_cast<const PinholeCamera*>(&ref);
  const auto* b = dynamic_cast<const PinholeCamera*>(&query);
  DIMKIT_REQUIRE(a && b, "--prior epipolar: pair ", pair, " is not two pinhole cameras (RPC epipolar "
                 "grids are not built): use --prior homography");
  DIMKIT_REQUIRE(a->Width() == b->Width() && a->Height() == b->Height(), "--prior epipolar: pair ", pair,
                 ": the images differ in size (", a->Width(), "x", a->Height(), " and ", b->Width(), "x",
                 b->Height(), "): use --prior homography");
  (void)value;
  return std::make_unique<EpipolarPrior>(*a, *b, rotate == Rotate::kQuarter);
}

std::unique_ptr<PairPrior> MakeHomographyPrior(const Image8& ref_image, const Camera& ref,
                                               const Image8& query_image, const Camera& query,
                                               Rotate rotate, double value, const std::string& pair,
                                               int min_inliers) {
  std::vector<cv::Point2f> pr, pq;
  RatioMatches(DetectSift(ref_image), DetectSift(query_image), &pr, &pq);
  DIMKIT_REQUIRE(int(pq.size()) >= min_inliers, "--prior homography: pair ", pair, ": only ", pq.size(),
                 " SIFT matches pass the ratio test (need ", min_inliers, ")");
  cv::Mat inl;
  const cv::Mat H = cv::findHomography(pq, pr, cv::RANSAC, 3.0, inl, 2000, 0.999);
  const int inliers = H.empty() ? 0 : cv::countNonZero(inl);
  DIMKIT_REQUIRE(inliers >= min_inliers, "--prior homography: pair ", pair, ": RANSAC finds no homography with ",
                 min_inliers, " inliers (", inliers, " of ", pq.size(), " matches)");
  Eigen::Matrix3d h;
  cv::cv2eigen(H, h);
  const bool turn = rotate == Rotate::kQuarter || (rotate == Rotate::kAuto && ParallaxAlongColumns(ref, query, value));
  return std::make_unique<HomographyPrior>(h, turn, inliers, int(pq.size()), ref.Width(), ref.Height());
}

RasterF ToAligned(const RasterF& native, const AlignMaps& m) {
  cv::Mat src(native.Height(), native.Width(), CV_32F, const_cast<float*>(native.Data()));
  cv::Mat mx(m.to_x.Height(), m.to_x.Width(), CV_32F, const_cast<float*>(m.to_x.Data()));
  cv::Mat my(m.to_y.Height(), m.to_y.Width(), CV_32F, const_cast<float*>(m.to_y.Data()));
  RasterF out(m.to_x.Width(), m.to_x.Height());
  cv::Mat dst(out.Height(), out.Width(), CV_32F, out.Data());
  cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

PlanarImage FromAligned(const PlanarImage& aligned, const AlignMaps& m) {
  const int W = m.from_x.Width(), H = m.from_x.Height();
  PlanarImage out{W, H, aligned.channels, std::vector<float>(size_t(W) * H * aligned.channels)};
  std::vector<uint8_t> valid(size_t(W) * H);
  // The sweep's own sampler: the same bilinear rule, NaN positions invalid.
  SampleBilinear(aligned, m.from_x.Data(), m.from_y.Data(), size_t(W) * H, out.data.data(), valid.data());
  for (int c = 0; c < aligned.channels; ++c)
    for (size_t i = 0; i < valid.size(); ++i)
      if (!valid[i]) out.data[c * valid.size() + i] = std::numeric_limits<float>::quiet_NaN();
  return out;
}

}  // namespace dimkit::matching
