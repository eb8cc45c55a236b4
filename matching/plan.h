// The plan of a multi-view match, and its run: everything `dimkit match` and `dimkit fuse`
// decide before the sweep (the queries with their B/H and overlap, the range of values and where
// it comes from, the geometry prior of each pair, the window of a tile aligned to the pyramid,
// the consistency step), made by PlanMatch from a scene, its cameras and options, and carried
// out by RunMatchPlan. The command line only reads files into these and writes what comes out.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/point_cloud.h"
#include "core/raster.h"
#include "core/scene.h"
#include "core/terrain.h"
#include "matching/consistency.h"
#include "matching/geometry.h"
#include "matching/options.h"
#include "matching/priors.h"
#include "matching/pyramid.h"
#include "matching/views.h"

namespace dimkit::matching {

// A part of the reference to match alone (its pixels, top-left origin).
struct TileRequest {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

struct MatchPlanOptions {
  std::vector<std::string> views;                  // query ids; empty = chosen by `selection`
  ViewSelectionOptions selection;
  std::optional<std::pair<double, double>> range;  // given; else the DEM (--dem), else the
                                                   // Lidar's box, else SIFT
  double dem_margin = 30;                          // m around the DEM's heights (SRTM: ~10 m RMS,
                                                   // plus what stands on the terrain)
  int range_sift_images = 4;                       // images SIFT-matched with the reference for
                                                   // the range when no query is given
  PriorKind prior = PriorKind::kNone;              // shapes learned features only
  Rotate rotate = Rotate::kAuto;
  std::optional<TileRequest> tile;
  int tile_margin = 64;                            // px of context matched around a tile
  ConsistencyOptions consistency;                  // used when the queries' maps are given
  void Check() const;
};

// What a plan reads of a scene besides its cameras; apps/ implements it with io/.
class SceneData {
 public:
  virtual ~SceneData() = default;
  // Grey levels of image `index` on the 8-bit scale (SIFT matches, the homography prior).
  virtual Image8 Grey8(int index) const = 0;
  // The scene's Lidar as one stream; nullptr when the scene lists none.
  virtual std::unique_ptr<PointStream> Lidar() const = 0;
  // The DEM given for the range (--dem), or nullptr.
  virtual const Terrain* Dem() const { return nullptr; }
};

// The window a tile is matched in: the tile grown by the margin, clipped to the image, its origin
// moved down to a multiple of 2^(levels - 1) x the sweep's block size, so that every pyramid
// level's pixels, and the sweep's blocks over them, are the whole image's: the arithmetic, and so
// the numbers, are then the untiled run's away from the region's edges.
struct TileWindow {
  int x0 = 0, y0 = 0, w = 0, h = 0;       // the tile (what the mosaic keeps)
  int rx0 = 0, ry0 = 0, rw = 0, rh = 0;   // the region matched
};
TileWindow AlignTile(const TileRequest& tile, int margin, int width, int height, int levels, int block);

struct ValueRange {
  double min = 0, max = 0;
  std::string source;  // "--depth-range", "dem ... +- 30 m", "lidar z percentiles 0.1-99.9", "sift (...)"
  double mid = 0;      // harmonic mean depth (pinhole) or mean height (RPC): views and priors
};

struct MatchPlan {
  int ref = -1;                                   // scene image index
  std::string ref_id;
  std::shared_ptr<const Camera> ref_camera;       // the tile's window when tiled
  std::shared_ptr<const Camera> whole;            // the whole reference when tiled, else null
  std::optional<TileWindow> tile;
  std::vector<int> queries;                       // scene image indices, best first
  std::vector<std::string> query_ids;
  std::vector<const Camera*> query_cameras;
  nlohmann::json view_candidates;                 // every candidate, with why it was not chosen
  ValueRange range;
  PriorKind prior = PriorKind::kNone;
  std::vector<std::shared_ptr<const PairPrior>> priors;  // per query; empty for NCC
  nlohmann::json prior_pairs = nlohmann::json::array();
  std::vector<std::string> notes;                 // said to the user (a prior NCC ignores...)
  Hypotheses finest;                              // hypotheses of the finest level
  ConsistencyOptions consistency;

  bool ValueIsHeight() const { return ref_camera->ValueIsHeight(); }
  // Peak memory of the run (EstimateMatchBytes over the reference matched).
  int64_t EstimateBytes(const MatchOptions& options) const;
  // The sidecar's account of the plan: queries, candidates, range, priors, tile and region.
  nlohmann::json ToJson() const;
};

// Plans a match of `ref_id`. `cameras` are every scene image's, each checked against its image
// (io::ReadImageCamera). `learned`: the similarity is learned, so the prior's pairs are made
// (NCC runs natively and gets a note instead). `sweep`: the multi-view sweep's options, which
// size the hypotheses and align a tile; nullptr for late fusion (pairwise stereo: no tile).
// InputError naming the flag otherwise.
MatchPlan PlanMatch(const Scene& scene, const std::vector<std::shared_ptr<const Camera>>& cameras,
                    const std::string& ref_id, const MatchPlanOptions& options, bool learned,
                    const MatchOptions* sweep, const SceneData& data);

struct MatchRunResult {
  MatchResult match;                           // value after the consistency step
  nlohmann::json consistency = nullptr;        // its options and counts, when it ran
  int64_t valid = 0;                           // valid pixels of the value
  nlohmann::json ToJson() const;               // levels, consistency, valid pixels
};

// Runs the plan: the reference image (the tile's region when tiled) and the queries' grey images
// in plan order, on the 8-bit scale; `query_values`, when given, the queries' own depth / height
// maps for the consistency step, in plan order.
MatchRunResult RunMatchPlan(const MatchPlan& plan, const RasterF& reference,
                            const std::vector<RasterF>& queries, const MatchOptions& options,
                            const SimilarityFactory& factory, const std::vector<DepthMap>* query_values,
                            const LevelCallback& on_level = nullptr, bool progress = false);

}  // namespace dimkit::matching
