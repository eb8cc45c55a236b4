// Coarse-to-fine matching: the full hypothesis range at the coarsest level R/2^(L-1), then at
// each finer level a per-pixel envelope from the coarser result (MicMac's dilations), sweep,
// SGM and winner-take-all at every level.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/raster.h"
#include "matching/cost_volume.h"
#include "matching/geometry.h"
#include "matching/options.h"
#include "matching/similarity.h"

namespace dimkit::matching {

struct LevelReport {
  int scale = 1, width = 0, height = 0, hypotheses = 0;
  int64_t cost_cells = 0, volume_cells = 0, valid = 0, lr_rejected = 0;
  double mean_envelope = 0;  // hypotheses per pixel
  double sweep_seconds = 0, sgm_seconds = 0, seconds = 0;
  nlohmann::json ToJson() const;
};

struct MatchResult {
  RasterF value;       // depth or height (metres), or disparity (pixels); NaN = none
  RasterF confidence;  // SGM cost margin per path, cost units (see Winners)
  Hypotheses hypotheses;  // of the finest level
  std::vector<LevelReport> levels;
};

// An image a similarity is made for: its pixels at one pyramid level and a key naming what they
// show ("v02@1/4", "v02-v01/left@1/2"), which is what a factory caches by: the same key, the same
// pixels, for as long as the factory lives.
struct LevelImage {
  const RasterF& pixels;
  std::string key;
};

// Makes the similarity of one (reference, query) pair at one level (scale = 2^k); the images
// are that level's. The default is NCC, which keeps the reference's window sums per key.
using SimilarityFactory = std::function<std::unique_ptr<PairSimilarity>(
    int scale, const LevelImage& reference, const LevelImage& query, int query_index)>;
SimilarityFactory NccFactory(const NccOptions& options);

// Called after each level (for progress lines).
using LevelCallback = std::function<void(int level, int levels, const LevelReport&)>;

struct View {
  const RasterF* image;  // grey, 8-bit scale (0-255)
  const Camera* camera;  // same size as the image
  // Tiled matching: the whole image's camera when `camera` is a window of it (CropCamera, the
  // window's origin a multiple of 2^(levels - 1)). The pyramid's depth and every level's
  // hypotheses then come from the whole image, so that tiles search what the whole would.
  const Camera* whole = nullptr;
  int origin_x = 0, origin_y = 0;  // the window's top-left pixel in the whole image
  std::string key;                 // what the image is (an image id): the similarities' cache key
};

// Half-resolution image: 2 x 2 means, size ceil(W / 2) x ceil(H / 2) (odd edges replicated).
RasterF DownsampleHalf(const RasterF& in);

// The number of levels actually used for an image of this size (fewer when the coarsest level
// would be smaller than options.min_side on its short side).
int EffectiveLevels(int width, int height, const PyramidOptions& options);

// Per-pixel hypothesis range at the finer level from the coarser result (values in the units of
// `fine`): see PyramidOptions. Pixels without a coarser value nearby take a wider neighbourhood,
// then the full range.
Envelope EnvelopeFromCoarse(const RasterF& coarse_value, const Hypotheses& fine, int fine_width,
                            int fine_height, const PyramidOptions& options);

// Multi-view depth (pinhole reference) or height (RPC reference) over values [vmin, vmax].
MatchResult MatchMultiView(const View& reference, const std::vector<View>& queries, double vmin,
                           double vmax, const MatchOptions& options,
                           const SimilarityFactory& factory = nullptr,
                           const LevelCallback& on_level = nullptr, bool progress = false);

// Rectified pair: left (x, y) matches right (x - d, y), d in [dmin, dmax] pixels. `key` names
// the pair for the factory's caches (key/left, key/right).
MatchResult MatchStereo(const RasterF& left, const RasterF& right, int dmin, int dmax,
                        const MatchOptions& options, const SimilarityFactory& factory = nullptr,
                        const LevelCallback& on_level = nullptr, bool progress = false,
                        const std::string& key = "stereo");

// Fills rejected pixels of a disparity map row by row with the smaller (farther) of the nearest
// valid disparities to the left and right: occlusions belong to the background.
void FillHolesFromBackground(RasterF* disparity);

// Peak memory estimate (bytes) of a match: images and their pyramids, the similarities' copies,
// and the finest level's cost and aggregation volumes with an envelope of 4 a + 4 hypotheses
// (the full range with one level).
int64_t EstimateMatchBytes(int width, int height, int queries, int finest_hypotheses,
                           const MatchOptions& options);

}  // namespace dimkit::matching
