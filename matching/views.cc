#include "matching/views.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/error.h"
#include "core/statistics.h"
#include "core/view_geometry.h"
#include "matching/sift.h"

namespace dimkit::matching {
void ViewSelectionOptions::Check() const {
  DIMKIT_REQUIRE(count >= 1, "--num-views: expected >= 1, got ", count);
  DIMKIT_REQUIRE(min_base_to_height >= 0 && min_base_to_height < max_base_to_height,
                 "--bh: expected MIN,MAX with 0 <= MIN < MAX, got ", min_base_to_height, ",",
                 max_base_to_height);
  DIMKIT_REQUIRE(min_overlap > 0 && min_overlap <= 1, "--min-overlap: expected (0, 1], got ",
                 min_overlap);
}

nlohmann::json ViewCandidate::ToJson(const std::string& id) const {
  nlohmann::json j = {{"id", id}, {"overlap", overlap}, {"base_to_height", base_to_height},
                      {"chosen", chosen}};
  if (!chosen) j["reason"] = reason;
  return j;
}

ViewCandidate Describe(const Camera& ref, const Camera& query, double value) {
  ViewCandidate c;
  int inside = 0;
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 16; ++i) {
      const double u = (ref.Width() - 1) * (i + 0.5) / 16, v = (ref.Height() - 1) * (j + 0.5) / 16;
      Eigen::Vector3d p;
      if (query.Project(ref.Unproject(u, v, value), &p) && p[0] >= 0 && p[1] >= 0 &&
          p[0] <= query.Width() - 1 && p[1] <= query.Height() - 1)
        ++inside;
    }
  c.overlap = inside / 256.0;
  c.base_to_height = BaseToHeight(ref, query, (ref.Width() - 1) / 2.0, (ref.Height() - 1) / 2.0, value).value_or(0);
  return c;
}

std::vector<ViewCandidate> ChooseViews(const Camera& ref, const std::vector<const Camera*>& others,
                                       double value, const ViewSelectionOptions& options) {
  options.Check();
  std::vector<ViewCandidate> all;
  for (size_t i = 0; i < others.size(); ++i) {
    ViewCandidate c = Describe(ref, *others[i], value);
    c.index = static_cast<int>(i);
    c.reason = ViewRejection(c.overlap, c.base_to_height, options.min_overlap, options.min_base_to_height,
                             options.max_base_to_height);
    all.push_back(c);
  }
  auto score = [](const ViewCandidate& c) { return c.reason.empty() ? ViewScore(c.overlap, c.base_to_height) : -1.0; };
  std::stable_sort(all.begin(), all.end(),
                   [&](const ViewCandidate& a, const ViewCandidate& b) { return score(a) > score(b); });
  int chosen = 0;
  for (ViewCandidate& c : all) {
    if (!c.reason.empty()) continue;
    if (chosen < options.count) {
      c.chosen = true;
      ++chosen;
    } else {
      c.reason = StrCat("not among the ", options.count, " best");
    }
  }
  return all;
}

std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> RobustCloudBox(PointStream* stream) {
  const int64_t expected = stream->ExpectedCount();
  const int64_t stride = expected > 4'000'000 ? expected / 4'000'000 : 1;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  std::vector<double> z;
  PointChunk chunk;
  int64_t seen = 0;
  while (stream->Next(1 << 20, &chunk)) {
    for (size_t i = 0; i < chunk.Size(); ++i, ++seen) {
      const uint8_t c = chunk.classification.empty() ? 0 : chunk.classification[i];
      if (c == 7 || c == 18 || seen % stride != 0) continue;
      lo.x() = std::min(lo.x(), chunk.x[i]);
      lo.y() = std::min(lo.y(), chunk.y[i]);
      hi.x() = std::max(hi.x(), chunk.x[i]);
      hi.y() = std::max(hi.y(), chunk.y[i]);
      z.push_back(chunk.z[i]);
    }
  }
  if (z.empty()) return std::nullopt;
  const size_t a = z.size() / 1000, b = z.size() - 1 - z.size() / 1000;
  std::nth_element(z.begin(), z.begin() + a, z.end());
  lo.z() = z[a];
  std::nth_element(z.begin(), z.begin() + b, z.end());
  hi.z() = z[b];
  const double pad = 0.05 * (hi.z() - lo.z());
  lo.z() -= pad;
  hi.z() += pad;
  return std::make_pair(lo, hi);
}

std::optional<std::pair<double, double>> ValueRangeFromBox(const Camera& ref,
                                                           const Eigen::Vector3d& lo,
                                                           const Eigen::Vector3d& hi) {
  double a = INFINITY, b = -INFINITY;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d X((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                            (k & 4) ? hi.z() : lo.z());
    Eigen::Vector3d p;
    if (!ref.Project(X, &p) || !std::isfinite(p[2])) continue;
    a = std::min(a, p[2]);
    b = std::max(b, p[2]);
  }
  if (!(a <= b)) return std::nullopt;
  const double pad = std::max(0.02 * (b - a), 0.5);
  a -= pad;
  b += pad;
  if (!ref.ValueIsHeight()) a = std::max(a, 0.01 * b);
  return std::make_pair(a, b);
}

std::pair<double, double> ValueRangeFromTerrain(const Camera& ref, const Terrain& dem, double margin) {
  double lo = INFINITY, hi = -INFINITY;
  int missing = 0;
  // The ground under each pixel: alternate between its line of sight and the DEM (a few steps
  // converge for any view off nadir by less than 45 degrees).
  const double start = ref.ValueIsHeight() ? 0.0 : 100.0;
  for (int iy = 0; iy <= 8; ++iy)
    for (int ix = 0; ix <= 8; ++ix) {
      const double u = (ref.Width() - 1) * ix / 8.0, v = (ref.Height() - 1) * iy / 8.0;
      Eigen::Vector3d X = ref.Unproject(u, v, start);
      std::optional<double> h;
      for (int it = 0; it < 8 && X.allFinite(); ++it) {
        h = dem.HeightAt(X.x(), X.y());
        if (!h) break;
        if (ref.ValueIsHeight()) {
          X = ref.Unproject(u, v, *h);
        } else {
          // Along the pinhole ray: the depth whose point has the DEM's height.
          const Eigen::Vector3d a = ref.Unproject(u, v, 1), b = ref.Unproject(u, v, 2);
          const double dz = b.z() - a.z();
          if (std::abs(dz) < 1e-12) { h.reset(); break; }
          X = a + (b - a) * ((*h - a.z()) / dz);
        }
      }
      Eigen::Vector3d p;
      if (!h || !X.allFinite() || !ref.Project(X, &p)) { ++missing; continue; }
      lo = std::min(lo, p[2]);
      hi = std::max(hi, p[2]);
    }
  DIMKIT_REQUIRE(missing == 0, dem.Path(), ": the DEM does not cover the reference image (", missing,
                 " of 81 sampled pixels fall outside it or on nodata)");
  lo -= margin;
  hi += margin;
  if (!ref.ValueIsHeight()) lo = std::max(lo, 0.01 * hi);
  return {lo, hi};
}

SiftFeatures DetectSift(const Image8& image) {
  const cv::Mat m(image.Height(), image.Width(), CV_8U, const_cast<uint8_t*>(image.Data()));
  SiftFeatures f;
  cv::SIFT::create(0, 3, 0.01)->detectAndCompute(m, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

void RatioMatches(const SiftFeatures& a, const SiftFeatures& b, std::vector<cv::Point2f>* pa,
                  std::vector<cv::Point2f>* pb) {
  if (a.descriptors.empty() || b.descriptors.empty()) return;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const auto& m : knn)
    if (m.size() == 2 && m[0].distance < 0.75f * m[1].distance) {
      pa->push_back(a.keypoints[m[0].queryIdx].pt);
      pb->push_back(b.keypoints[m[0].trainIdx].pt);
    }
}

std::pair<double, double> ValueRangeFromMatches(const MatchView& ref,
                                                const std::vector<MatchView>& queries,
                                                const std::string& what, int* matches) {
  const SiftFeatures fa = DetectSift(*ref.image);
  const Camera& rc = *ref.camera;
  std::vector<double> residual, value;  // per match: the larger miss of the two views, px; the value
  for (const MatchView& q : queries) {
    std::vector<cv::Point2f> pas, pbs;
    RatioMatches(fa, DetectSift(*q.image), &pas, &pbs);
    // Any value on a line of sight serves as its origin.
    const double va = rc.ValueIsHeight() ? 0.0 : 10.0, vb = q.camera->ValueIsHeight() ? 0.0 : 10.0;
    for (size_t k = 0; k < pas.size(); ++k) {
      const cv::Point2f pa = pas[k], pb = pbs[k];
      Eigen::Vector3d oa, dA, ob, dB;
      if (!LineOfSight(rc, pa.x, pa.y, va, &oa, &dA) || !LineOfSight(*q.camera, pb.x, pb.y, vb, &ob, &dB))
        continue;
      // Midpoint of the shortest segment between the two lines.
      const Eigen::Vector3d w = oa - ob;
      const double a = dA.dot(dA), b = dA.dot(dB), c = dB.dot(dB), d = dA.dot(w), e = dB.dot(w);
      const double den = a * c - b * b;
      if (std::fabs(den) < 1e-12) continue;
      const double s = (b * e - c * d) / den, t = (a * e - b * d) / den;
      const Eigen::Vector3d X = 0.5 * (oa + s * dA + ob + t * dB);
      Eigen::Vector3d pr, pq;
      if (!rc.Project(X, &pr) || !q.camera->Project(X, &pq)) continue;
      residual.push_back(std::max(std::hypot(pr[0] - pa.x, pr[1] - pa.y), std::hypot(pq[0] - pb.x, pq[1] - pb.y)));
      value.push_back(pr[2]);
    }
  }
  // Consistent = within 2 px of both lines of sight, or, for satellite pairs whose RPCs disagree
  // by a few pixels (a real Pleiades pair: every match 2.2-2.5 px off), within 3x the median
  // miss: a systematic pointing error shifts every match alike and leaves the heights usable,
  // where a wrong match misses by far more. Capped at 20 px.
  std::vector<double> misses = residual;
  const double tolerance = misses.empty() ? 2.0 : std::clamp(3 * MedianInPlace(&misses), 2.0, 20.0);
  std::vector<double> values;
  for (size_t k = 0; k < residual.size(); ++k)
    if (residual[k] <= tolerance) values.push_back(value[k]);
  if (matches) *matches = static_cast<int>(values.size());
  DIMKIT_REQUIRE(values.size() >= 20, what, ": only ", values.size(),
                 " SIFT matches triangulate consistently (need 20) to find the depth range: "
                 "give --depth-range MIN,MAX");
  std::sort(values.begin(), values.end());
  const double lo = values[values.size() / 100], hi = values[values.size() * 99 / 100];
  const double median = values[values.size() / 2];
  const double pad = std::max({0.5 * (hi - lo), 0.15 * std::fabs(median), 0.5});
  double a = lo - pad;
  if (!rc.ValueIsHeight()) a = std::max(a, 0.01 * hi);
  return {a, hi + pad};
}

}  // namespace dimkit::matching
