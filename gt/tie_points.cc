#include "gt/tie_points.h"

#include <map>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

namespace dimkit::gt {
namespace {

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

std::vector<Track> TieTracks(const std::vector<const Image8*>& images, const std::vector<bool>& use,
                             const TieTrackOptions& options) {
  const size_t n = images.size();
  std::vector<std::vector<cv::KeyPoint>> kp(n);
  std::vector<cv::Mat> desc(n);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options.features);
  for (size_t i = 0; i < n; ++i) {
    if (!use[i] || !images[i]) continue;
    const cv::Mat m(images[i]->Height(), images[i]->Width(), CV_8U, const_cast<uint8_t*>(images[i]->Data()));
    sift->detectAndCompute(m, cv::noArray(), kp[i], desc[i]);
  }
  std::vector<size_t> base(n + 1, 0);
  for (size_t i = 0; i < n; ++i) base[i + 1] = base[i] + kp[i].size();
  std::vector<int> parent(base[n]);
  for (size_t k = 0; k < parent.size(); ++k) parent[k] = static_cast<int>(k);
  cv::BFMatcher matcher(cv::NORM_L2);
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b) {
      if (desc[a].empty() || desc[b].empty()) continue;
      std::vector<std::vector<cv::DMatch>> ab, ba;
      matcher.knnMatch(desc[a], desc[b], ab, 2);
      matcher.knnMatch(desc[b], desc[a], ba, 1);
      std::vector<cv::Point2f> pa, pb;
      std::vector<std::pair<int, int>> idx;
      for (const auto& m : ab) {
        if (m.size() < 2 || m[0].distance > float(options.ratio) * m[1].distance) continue;
        if (ba[m[0].trainIdx].empty() || ba[m[0].trainIdx][0].trainIdx != m[0].queryIdx) continue;
        pa.push_back(kp[a][m[0].queryIdx].pt);
        pb.push_back(kp[b][m[0].trainIdx].pt);
        idx.emplace_back(m[0].queryIdx, m[0].trainIdx);
      }
      if (int(pa.size()) < options.min_pair_matches) continue;
      std::vector<uchar> inlier;
      cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, options.ransac_px, 0.999, inlier);
      for (size_t k = 0; k < idx.size(); ++k)
        if (k < inlier.size() && inlier[k])
          parent[Find(parent, static_cast<int>(base[a] + idx[k].first))] = Find(parent, static_cast<int>(base[b] + idx[k].second));
    }
  std::map<int, Track> tracks;
  for (size_t i = 0; i < n; ++i)
    for (size_t k = 0; k < kp[i].size(); ++k)
      tracks[Find(parent, static_cast<int>(base[i] + k))].push_back({i, kp[i][k].pt.x, kp[i][k].pt.y});
  std::vector<Track> out;
  for (auto& [root, t] : tracks) {
    if (t.size() < 2) continue;
    std::set<size_t> seen;
    bool twice = false;
    for (const auto& o : t) twice |= !seen.insert(o.image).second;
    if (!twice) out.push_back(std::move(t));  // a track seen twice in one image is ambiguous
  }
  return out;
}


}  // namespace dimkit::gt
