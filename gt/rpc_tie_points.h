// Relative orientation of RPC images on tie points: a bias per image in image space (a shift, or
// the 6-parameter affine of the camera's `correction`), solved jointly with the tie points'
// ground positions by least squares (Ceres, Huber loss, a second pass without the observations
// beyond reject_px), as s2p's pointing correction, CARS' grid correction and MicMac's Campari do
// for the pointing errors RPCs carry (about a pixel between the images of one Pleiades pass).
//
// Gauge: with GCP observations the biases are absolute (GCP ground fixed); without, one image is
// held (`fixed`, by default the first RPC image) and the others are oriented relative to it. The
// affine's linear terms carry a weak prior (affine_prior_px across the image): without GCPs
// a scale along the epipolar direction trades against the heights, and the prior keeps it at 0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/terrain.h"
#include "gt/tie_points.h"

namespace dimkit::gt {

struct RpcTieOptions {
  bool affine = false;
  int fixed = -1;                 // index of the image held without GCPs; -1: the first RPC image
  double sigma_px = 1.0;          // standard deviation of a tie observation
  double huber_px = 2.0;
  double reject_px = 3.0;         // pass 2 drops tie observations beyond this
  int min_observations = 20;      // fewer tie observations: the image is left as it was
  // Without GCPs a shift along the epipolar direction only moves every height: this weak prior
  // (1 sigma, px) resolves it to the smallest shift; with GCPs the GCPs decide.
  double shift_prior_px = 100;
  double affine_prior_px = 0.5;   // 1 sigma of a linear term's change across the image, px
  int max_iterations = 50;
  // A DEM (optional): each tie point's height is tied to the DEM's under it with this sigma and
  // a Huber loss (buildings and trees stand on the terrain). Without GCPs it decides the shift
  // along the epipolar lines, which tie points alone cannot see.
  const Terrain* terrain = nullptr;
  double terrain_sigma_m = 10;
};

struct RpcGcpObservation {
  size_t image;
  Eigen::Vector3d ground;         // world (scene CRS)
  double u, v, su;
};

struct RpcPairReport {
  std::string a, b;
  int tie_points = 0;             // shared by a and b and kept by the solve
  // Two-view triangulation of each shared tie point: reprojection RMS, and RMS of the distance
  // of b's observation from the epipolar line of a's (the vertical parallax after rectification).
  double rms_before = 0, rms_after = 0, parallax_before = 0, parallax_after = 0;
};

struct RpcTieResult {
  std::vector<std::array<double, 6>> correction;  // per image (non-RPC images: untouched zeros)
  std::vector<bool> adjusted;
  std::vector<std::string> note;
  std::vector<RpcPairReport> pairs;
  int tracks = 0, observations = 0, rejected = 0;
  double rmse_px = 0;             // after, over the kept tie observations
  bool converged = false;
  std::string solver_brief;
};

// cams[i]: the RPC camera of image i (its current correction is the starting point), or null for
// images outside the solve; ids name them in messages. Throws InputError when an RPC image
// overlaps no other (nothing can tie it).
RpcTieResult AdjustRpcOnTiePoints(const std::vector<const RpcCamera*>& cams, const std::vector<std::string>& ids,
                                  const std::vector<Track>& tracks, const std::vector<RpcGcpObservation>& gcps,
                                  const RpcTieOptions& options);

// True when some of a's footprint (a grid of its pixels over its RPC height range) projects into b.
bool RpcImagesOverlap(const RpcCamera& a, const RpcCamera& b);

}  // namespace dimkit::gt
