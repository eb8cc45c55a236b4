#include "matching/fusion.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/rectification.h"
#include "matching/priors.h"

namespace dimkit::matching {
namespace {

RasterF Mirror(const RasterF& r) {
  RasterF m(r.Width(), r.Height());
  for (int y = 0; y < r.Height(); ++y)
    std::reverse_copy(r.Row(y), r.Row(y) + r.Width(), m.Row(y));
  return m;
}

}  // namespace

nlohmann::json PairDepthInfo::ToJson() const {
  return {{"disparities", {dmin, dmax}}, {"mirrored", mirrored}, {"valid_pixels", valid}};
}

DepthMap PairwiseDepth(const View& reference, const View& query, double zmin, double zmax,
                       const MatchOptions& options, const SimilarityFactory& factory,
                       const std::string& pair, PairDepthInfo* info) {
  const auto* a = dynamic_cast<const PinholeCamera*>(reference.camera);
  const auto* b = dynamic_cast<const PinholeCamera*>(query.camera);
  DIMKIT_REQUIRE(a && b, "fuse: pair ", pair, " is not two pinhole cameras (late fusion rectifies pinhole pairs only)");
  DIMKIT_REQUIRE(a->Width() == b->Width() && a->Height() == b->Height(), "fuse: pair ", pair,
                 ": the images differ in size");
  DIMKIT_REQUIRE(zmin > 0 && zmax > zmin, "fuse: depth range [", zmin, ", ", zmax, "] is empty or not positive");
  const RectifiedPair rect(*a, *b, 1.0);
  const AlignMaps mr = rect.Maps(0), mq = rect.Maps(1);
  RasterF left = ToAligned(*reference.image, mr), right = ToAligned(*query.image, mq);
  // MatchStereo wants the reference on the left (positive disparities): when it is the right
  // image, mirroring both rows makes it the left one.
  PairDepthInfo local;
  PairDepthInfo& in = info ? *info : local;
  in.mirrored = rect.DisparitySign() < 0;
  if (in.mirrored) {
    left = Mirror(left);
    right = Mirror(right);
  }
  const double fb = rect.Focal() * rect.Baseline();
  // In double first: a depth range reaching near zero needs disparities no int holds.
  const double lo = std::max(0.0, std::floor(fb / (zmax * 1.1)) - 2), hi = std::ceil(fb / (zmin * 0.9)) + 2;
  DIMKIT_REQUIRE(std::isfinite(hi) && hi - lo + 1 <= options.hypotheses.max_hypotheses, "fuse: pair ", pair,
                 ": depths ", zmin, "-", zmax, " m need disparities ", lo, "-", hi, ", more than the ",
                 options.hypotheses.max_hypotheses, " a pair may have: narrow --depth-range");
  in.dmin = int(lo);
  in.dmax = int(hi);
  MatchResult r = MatchStereo(left, right, in.dmin, in.dmax, options, factory, nullptr, false, pair);
  RasterF disparity = in.mirrored ? Mirror(r.value) : std::move(r.value);
  // Back to native: each reference pixel's rectified position, its disparity (nearest: never a
  // blend across a depth edge), the triangulated point, its depth along the reference's axis.
  const int W = a->Width(), H = a->Height(), AW = disparity.Width(), AH = disparity.Height();
  DepthMap depth(W, H, kInvalidDepth);
  tbb::parallel_for(0, H, [&](int v) {
    for (int u = 0; u < W; ++u) {
      const float x = mr.from_x.At(u, v), y = mr.from_y.At(u, v);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      const int ix = int(std::lround(x)), iy = int(std::lround(y));
      if (ix < 0 || iy < 0 || ix >= AW || iy >= AH) continue;
      const float d = disparity.At(ix, iy);
      if (!std::isfinite(d) || d <= 0) continue;
      const Eigen::Vector3d X = rect.UnprojectAligned(0, x, y, fb / d);
      const double z = (a->rotation() * (X - a->center())).z();
      if (z > 0) depth.At(u, v) = float(z);
    }
  });
  in.valid = 0;
  for (float z : depth.Vector()) in.valid += std::isfinite(z);
  return depth;
}

void FuseOptions::Check() const {
  DIMKIT_REQUIRE(tolerance > 0 && tolerance < 1, "--tolerance: expected in (0, 1), got ", tolerance);
  DIMKIT_REQUIRE(min_agree >= 1, "--min-agree: expected >= 1, got ", min_agree);
}

DepthMap FuseDepths(const std::vector<const DepthMap*>& maps, const FuseOptions& options, FuseStats* stats) {
  options.Check();
  DIMKIT_CHECK(!maps.empty());
  const int W = maps[0]->Width(), H = maps[0]->Height();
  for (const DepthMap* m : maps) DIMKIT_CHECK(m->Width() == W && m->Height() == H);
  const int need = std::min<int>(options.min_agree, int(maps.size()));
  DepthMap out(W, H, kInvalidDepth);
  std::vector<int64_t> fused(H, 0), disagreed(H, 0), unseen(H, 0);
  tbb::parallel_for(0, H, [&](int v) {
    std::vector<float> vals, agree;
    for (int u = 0; u < W; ++u) {
      vals.clear();
      for (const DepthMap* m : maps) {
        const float z = m->At(u, v);
        if (std::isfinite(z)) vals.push_back(z);
      }
      if (vals.empty()) { ++unseen[v]; continue; }
      std::sort(vals.begin(), vals.end());
      const size_t n = vals.size();
      const float med = n % 2 ? vals[n / 2] : 0.5f * (vals[n / 2 - 1] + vals[n / 2]);
      agree.clear();
      for (float z : vals)
        if (std::fabs(z - med) <= options.tolerance * med) agree.push_back(z);
      if (int(agree.size()) < need) { ++disagreed[v]; continue; }
      const size_t k = agree.size();
      out.At(u, v) = k % 2 ? agree[k / 2] : 0.5f * (agree[k / 2 - 1] + agree[k / 2]);
      ++fused[v];
    }
  });
  if (stats) {
    *stats = FuseStats();
    for (int v = 0; v < H; ++v) stats->fused += fused[v], stats->disagreed += disagreed[v], stats->unseen += unseen[v];
  }
  return out;
}

}  // namespace dimkit::matching
