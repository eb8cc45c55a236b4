// Stage 1: the Lidar through one camera.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "gt/gt_options.h"

namespace dimkit::gt {

// Points that fall in front of the camera and inside the image (plus a margin).
// Structure of arrays, float where float is exact enough: u, v to 5e-4 px at 6000 px, depths and
// ranges to 6e-5 m at 1 km.
struct ProjectedPoints {
  std::vector<float> u, v;       // pixel coordinates, centre of the top-left pixel = (0, 0)
  std::vector<float> value;      // z-depth (pinhole) or ellipsoidal height (RPC), metres
  std::vector<float> range;      // distance to the camera along the line of sight, metres
  std::vector<uint8_t> cls;      // LAS class
  std::vector<double> xyz;       // world coordinates, only when asked for (truth reports)
  size_t Size() const { return u.size(); }
  void Reserve(size_t n);
  void Clear();  // keeps the capacity
  void ReserveHuge(size_t n);  // on huge pages (core/memory.h)
  void ResizeHuge(size_t n);   // u, v, value, range, cls; fresh pages faulted in in parallel
  // Copies other's u, v, value, range, cls over positions at .. at + other.Size() - 1.
  void CopyIn(size_t at, const ProjectedPoints& other);
  void Push(float pu, float pv, float val, float rng, uint8_t c);
};

struct ReprojectStats {
  uint64_t read = 0, dropped_class = 0, behind_or_outside = 0, outliers = 0, projected = 0;
};

// Reads the whole stream. For pinhole cameras range = ||X - C||; for RPC, the distance along the
// local line of sight (from two heights through the inverse RPC, on a coarse grid over the image).
ProjectedPoints Reproject(PointStream* stream, const Camera& camera, const ReprojectOptions& options,
                          ReprojectStats* stats, bool keep_xyz = false);

// PCL's statistical outlier removal on the 3-D points (in world metres): returns the mask of
// points kept. Used on the projected subset when ReprojectOptions::remove_outliers is set.
std::vector<uint8_t> StatisticalOutliers(const std::vector<double>& xyz, int k, double sigma);

}  // namespace dimkit::gt
