// A complete synthetic scene with exact truth, in memory (io/ writes it; see apps/synth).
//
// Urban blocks on sloped terrain seen by an aerial pinhole block and an airborne Lidar, with:
// exact per-image depth, the true cameras, cameras perturbed as a real orientation would be
// (so co-registration has work to do), GCPs on roof corners and road markings observed through
// the true cameras with noise, per-image masks of pixels whose surface the Lidar saw, and
// occlusion masks between image pairs.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "core/progress.h"
#include "core/raster.h"
#include "core/scene.h"
#include "sim/city.h"
#include "sim/synth_options.h"

namespace dimkit::sim {

struct SyntheticView {
  std::string id;
  std::unique_ptr<Camera> true_camera;   // world frame (PinholeCamera or RpcCamera)
  std::unique_ptr<Camera> given_camera;  // true camera perturbed (scene.json)
  // RPC views: the coefficients behind the cameras, and the fit's largest residual (pixels).
  std::optional<RpcCoefficients> true_rpc, given_rpc;
  double rpc_fit_residual_px = 0;
  std::array<double, 2> rpc_bias_px{0, 0};  // (du, dv) added to the given RPC's projections
  Image8 image;
  Image16 image16;                 // render.bits > 8: what is written instead of `image`
  DepthMap depth;     // exact z-depth (pinhole) or height (RPC), metres, through the true camera
  Mask lidar_seen;    // 255 where the pixel's surface carries Lidar points nearby
  bool oblique = false;
};

struct SyntheticOcclusion {
  int from, to;  // view indices
  Mask hidden;   // 255 where the surface seen at a pixel of `from` is not visible in `to`
};

struct SyntheticScene {
  SynthOptions options;
  std::vector<SyntheticView> views;
  PointCloud lidar;  // world coordinates
  std::vector<GroundPoint> ground_points;
  std::vector<GcpObservation> observations;
  std::vector<SyntheticOcclusion> occlusions;
  // Figures for synth.json.
  int buildings = 0, trees = 0, cars = 0;
  size_t lidar_pulses = 0, lidar_outliers = 0;
  double lidar_seen_radius_m = 0;
};

// Local (scene) <-> world: world = local + (origin_x, origin_y, 0).
Eigen::Vector3d Origin(const SynthOptions& options);

// Camera layout of the options (true cameras, world frame), in view order: strips of nadir
// views, then the oblique views. Ids are "v00", "v01", ...
std::vector<std::pair<std::string, PinholeCamera>> LayoutCameras(const SynthOptions& options,
                                                                 const CityModel& city);

SyntheticScene GenerateSyntheticScene(const SynthOptions& options, bool progress = false);

}  // namespace dimkit::sim
