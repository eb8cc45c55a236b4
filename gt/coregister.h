// Co-registration of images to the Lidar by bundle adjustment on ground control points.
//
// Pinhole images: per-image pose (angle-axis of R and the centre C) with Ceres, optionally the
// intrinsics of each camera group (images with identical intrinsics), each parameter freezable.
// Ground points are fixed (the Lidar is the reference) or softly weighted by their standard
// deviations; observations are weighted by theirs. No robust loss on GCPs: a bad click must show
// in the report, not be hidden. Two passes: the first, for detection only, fits with a Cauchy
// loss so that a bad click cannot drag good observations past the flag threshold; the second,
// final pass is plain least squares without the observations the first flagged (|residual| >
// flag_sigma standard deviations). Every observation is reported with its residual before and
// after. An image with 6 or more GCP observations of which most are flagged keeps its given
// camera (a broken GCP file, not a few bad clicks).
// With 0.3 px noise a radial 3 su test would flag ~1% of clean observations; the flag uses the
// RMS of the residual's length, sqrt(2) su, instead. Check points never enter the adjustment; they are triangulated
// from the corrected cameras and compared with their ground coordinates in metres.
// RPC images: an image-space bias (shift, or the 6-parameter affine; core/camera.h's
// ApplyRpcBias) by linear least squares on their GCP observations. With tie_points, RPC images
// are oriented on SIFT tie tracks between them instead (gt/tie_points.h finds the tracks,
// gt/rpc_tie_points.h solves every bias jointly with the tracks' ground positions, GCPs fixed
// when there are, else one image held; a DEM, when given, ties the tracks' heights). That path
// needs no GCP file.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/raster.h"
#include "core/scene.h"
#include "core/terrain.h"
#include "gt/rpc_tie_points.h"

namespace dimkit::gt {

struct CoregisterOptions {
  bool refine_intrinsics = false;     // adjust f, cx, cy, k1, k2, k3, p1, p2 per camera group
  std::set<std::string> frozen_intrinsics = {"k3", "p1", "p2"};  // kept fixed when refining
  bool fixed_ground = true;           // false: ground points move within their sx, sy, sz
  double default_ground_sigma_m = 0.05;  // when a ground point has no sx/sy/sz
  double prior_rotation_deg = 0.05;   // pose priors at GNSS/INS quality: keep images with few or
                                      // clustered GCPs from trading rotation for position
  double prior_position_m = 0.5;
  double flag_sigma = 3.0;            // flag observations with |d| > flag_sigma x sigma_d, where
                                      // sigma_d = sqrt(2) su is the RMS of a 2-D residual's length
  bool reject_flagged = true;         // second pass without the flagged observations
  int min_observations = 3;           // fewer GCP observations: the image is left unadjusted
  double pnp_init_px = 50;            // initial RMSE above this: initialise the pose by solvePnP
  bool rpc_affine = false;            // RPC: 6-parameter affine instead of a shift
  // Tie points: SIFT matches between pinhole images (ratio test, RANSAC on the fundamental
  // matrix), chained into tracks, triangulated from the initial cameras and adjusted as free
  // points with a Huber loss; the second pass drops tie observations beyond tie_reject_px.
  // RPC images with tie_points: a bias per image solved jointly over the tracks (gt/rpc_tie_points.h),
  // absolute with GCPs, else relative to `fixed_image` (default: the first RPC image).
  bool tie_points = false;
  std::string fixed_image;            // --fixed ID
  int tie_features = 4000;            // SIFT features per image
  double tie_sigma_px = 1.0;          // standard deviation of a tie observation
  double tie_huber_px = 2.0;          // Huber loss scale, pixels
  double tie_reject_px = 3.0;
  int max_iterations = 100;
  void Check() const;
};

struct ObservationResidual {
  std::string gcp, image;
  bool check = false;                 // a check point: not in the adjustment
  double du_before = 0, dv_before = 0, du_after = 0, dv_after = 0, su = 0.5;
  bool flagged = false, used = false;
  double Before() const;
  double After() const;
};

struct ImageReport {
  std::string id;
  bool adjusted = false;
  std::string note;                   // why not, when not
  int observations = 0;
  double rmse_before = 0, rmse_after = 0;  // over its GCP (not check) observations, px
};

struct CheckPointError {
  std::string id;
  int views = 0;
  double dx = 0, dy = 0, dz = 0;      // free multi-view triangulation - ground, metres
  // Planimetric error of the triangulation with the height held at the ground point's (Lidar)
  // height: what registration error moves the GT by, without the height noise of a short-base
  // intersection leaking into x, y through off-nadir rays.
  double dx_at_height = 0, dy_at_height = 0;
};

struct CoregisterReport {
  std::vector<ObservationResidual> observations;
  std::vector<ImageReport> images;
  std::vector<CheckPointError> check_points;
  double rmse_before = 0, rmse_after = 0;
  int tie_tracks = 0, tie_observations = 0, tie_rejected = 0;
  double tie_rmse_px = 0;             // after adjustment, over the kept tie observations
  // RPC tie-point orientation: per overlapping pair, the tie points and the residual and
  // vertical-parallax RMS before and after.
  std::vector<RpcPairReport> rpc_pairs;
  std::vector<std::pair<std::string, std::array<double, 6>>> rpc_corrections;  // per RPC image
  struct CheckSummary {
    int count = 0;
    double planimetric_rms = 0, height_rms = 0, planimetric_at_height_rms = 0;  // metres
  };
  CheckSummary SummariseChecks() const;
  std::string solver_brief;
  bool converged = false;
  nlohmann::json ToJson() const;
  std::string Markdown() const;
};

// cameras[i] corresponds to scene.images[i]; the corrected cameras are returned in the same
// order (unadjusted images keep theirs). Throws InputError for inconsistent GCPs (an observation
// of an unknown image or GCP) and Error when the solve does not converge.
// `images` (same order; 8-bit grey) are needed only with tie_points; `terrain` (optional) ties
// RPC tie points' heights to a DEM (gt/rpc_tie_points.h).
std::vector<std::unique_ptr<Camera>> Coregister(
    const Scene& scene, const std::vector<const Camera*>& cameras,
    const std::vector<GroundPoint>& ground, const std::vector<GcpObservation>& observations,
    const CoregisterOptions& options, CoregisterReport* report,
    const std::vector<const Image8*>& images = {}, const Terrain* terrain = nullptr);

}  // namespace dimkit::gt
