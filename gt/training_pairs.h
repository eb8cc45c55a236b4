// Epipolar training pairs from GT depth maps (`dimkit export-pairs`): the data a similarity
// network such as MS-AFF learns from.
//
// Each chosen pinhole pair is rectified with the matcher's own rectification
// (core/rectification.h), so that a network trained on these pairs later sees the geometry of
// `dimkit match --prior epipolar`. The first image's GT depth becomes left disparity
// (left (u, v) is right (u - d, v), d = focal * baseline / z with z along the rectified axis);
// the right image's GT marks the left pixels whose surface the right image does not see.
// Resampling the depth never interpolates across invalid pixels or discontinuities.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/raster.h"
#include "gt/gt_options.h"

namespace dimkit::gt {

struct PairExportOptions {
  double min_overlap = 0.3;          // share of the first image's GT points seen by the second
  double min_base_to_height = 0.05;  // B/H window (core/view_geometry.h, as match): at the first
  double max_base_to_height = 0.6;   // image's centre and median GT depth
  int max_pairs = 0;                 // best by overlap; 0 = every pair that qualifies
  double alpha = 1.0;                // stereoRectify's: 1 keeps every native pixel (the matcher's)
  DepthResample resample = DepthResample::kDepthAware;
  double discontinuity = 0.01;       // depth-aware: neighbours farther apart than this share of
                                     // the depth are not interpolated
  double occlusion_px = 1.0;         // hidden when the right image sees a surface whose disparity
                                     // exceeds the left pixel's by more than this
  int tile = 1024;                   // tile side, pixels (smaller rectified images: one tile)
  int tile_overlap = 128;
  double min_valid = 0.05;           // tiles with a smaller share of known disparity are skipped
  std::string layout = "default";    // or "kitti": also uint16 PNG disparities x 256, PNG images
  void Check() const;
};

struct PairView {
  std::string id;
  const Camera* camera = nullptr;
  const Image8* image = nullptr;
  const DepthMap* depth = nullptr;  // GT z-depth through `camera`; NaN = unknown
};

struct PairCandidate {
  int first = -1, second = -1;  // indices into the views
  double overlap = 0, base_to_height = 0;
  bool chosen = false;
  std::string reason;           // why not chosen
  nlohmann::json ToJson(const std::vector<PairView>& views) const;
};

// Every unordered pair, chosen first (ranked by ViewScore, core/view_geometry.h, as match ranks
// its queries), with a reason for the others:
// not both pinhole (RPC epipolar grids are not built), different image sizes, B/H outside the
// window, overlap below the limit, beyond max_pairs.
std::vector<PairCandidate> ChoosePairs(const std::vector<PairView>& views, const PairExportOptions& options);

// Occlusion mask values.
constexpr uint8_t kVisible = 0;
constexpr uint8_t kHidden = 1;   // the right image sees a closer surface there
constexpr uint8_t kOutside = 2;  // the left pixel's surface falls outside the right image

struct TrainingPair {
  std::string left_id, right_id;  // the first view becomes the right one when that makes d > 0
  Image8 left, right;             // rectified grey (bilinear); 0 outside the native image
  Mask left_valid, right_valid;   // 255 where the rectified pixel lies inside the native image
  DepthMap disparity;             // left disparity, pixels; NaN = unknown
  Mask occlusion;                 // kVisible / kHidden / kOutside where the disparity is known
  nlohmann::json meta;            // pair.json: ids, homographies, focal, baseline, sizes
};

// The pair of two pinhole views (InputError naming the pair otherwise).
TrainingPair MakeTrainingPair(const PairView& a, const PairView& b, const PairExportOptions& options);

// Native depth at (x, y) by the resampling rule (NaN where it gives none).
float ResampleDepth(const DepthMap& depth, double x, double y, const PairExportOptions& options);

struct TileBox {
  int x = 0, y = 0, w = 0, h = 0;
};
// Tiles of side `tile` covering w x h with at least `overlap` pixels shared between neighbours,
// the last tile of a row / column flush with the border; one tile per side when it is shorter.
std::vector<TileBox> MakeTiles(int w, int h, int tile, int overlap);

// The tile as a pair of its own (the layout of formats.md): images, validity, disparity and
// occlusion cropped, kOutside where the surface lands outside the right tile, meta["tile"] =
// the box in the rectified pair.
TrainingPair CropTile(const TrainingPair& pair, const TileBox& box);

struct TileStats {
  float min_disparity = 0, max_disparity = 0;  // of the known disparities (0, 0 when none)
  double valid_share = 0;                      // known disparity, of the tile's pixels
  double occluded_share = 0;                   // occlusion != kVisible, of the known ones
};
TileStats ComputeTileStats(const TrainingPair& pair, const TileBox& box);

}  // namespace dimkit::gt
