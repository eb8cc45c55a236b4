// SIFT keypoints and ratio-test matches, shared by the depth range (views.cc) and the homography
// prior (priors.cc). Internal to matching/: it exposes OpenCV types.
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "core/raster.h"

namespace dimkit::matching {

struct SiftFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

// Every feature, low contrast threshold (0.01): aerial images have large weakly textured areas.
SiftFeatures DetectSift(const Image8& image);

// Lowe's ratio test (0.75) from a to b; matched positions appended to *pa and *pb in step.
void RatioMatches(const SiftFeatures& a, const SiftFeatures& b, std::vector<cv::Point2f>* pa,
                  std::vector<cv::Point2f>* pb);

}  // namespace dimkit::matching
