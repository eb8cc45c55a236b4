// PCL's statistical outlier removal, isolated in its own translation unit (PCL headers are slow
// to compile). Coordinates are shifted to their centroid first: PCL works in float.
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "gt/reproject.h"

namespace dimkit::gt {

std::vector<uint8_t> StatisticalOutliers(const std::vector<double>& xyz, int k, double sigma) {
  const size_t n = xyz.size() / 3;
  double c[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) c[a] += xyz[3 * i + a] / n;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(n);
  for (size_t i = 0; i < n; ++i)
    (*cloud)[i] = pcl::PointXYZ(static_cast<float>(xyz[3 * i] - c[0]), static_cast<float>(xyz[3 * i + 1] - c[1]),
                                static_cast<float>(xyz[3 * i + 2] - c[2]));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor(/*extract_removed_indices=*/true);
  sor.setInputCloud(cloud);
  sor.setMeanK(k);
  sor.setStddevMulThresh(sigma);
  pcl::Indices kept;
  sor.filter(kept);
  std::vector<uint8_t> mask(n, 0);
  for (int i : kept) mask[static_cast<size_t>(i)] = 1;
  return mask;
}

}  // namespace dimkit::gt
