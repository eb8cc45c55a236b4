// What the match, fuse and stereo pipelines share: the scene read through io/ for the
// plan (matching/plan.h), the learned similarity loaded from its model.json, the per-level
// progress lines and the output checks.
#pragma once

#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/radiometry.h"
#include "core/scene.h"
#include "io/grey_io.h"
#include "matching/learned.h"
#include "matching/options.h"
#include "matching/plan.h"
#include "matching/pyramid.h"

namespace dimkit::pipelines {

// A scene manifest read through io/: every camera (each checked against its image's size, every
// image present) before any heavy work, and what a plan reads (grey images, the Lidar). Every
// grey read goes through one io::GreyImages, so each image's radiometry is chosen once and the
// prior, the sweep and the sidecar see the same range.
class SceneFiles : public matching::SceneData {
 public:
  // `dem` (optional; `geoid` when its heights are above a geoid) becomes Dem().
  explicit SceneFiles(const std::string& manifest, const RadiometryOptions& radiometry = {},
                      const std::string& dem = "", const std::string& geoid = "");
  const Scene& scene() const { return scene_; }
  const std::vector<std::shared_ptr<const Camera>>& cameras() const { return cameras_; }
  Image8 Grey8(int index) const override;
  // On the 0-255 scale in float; the window form reads [x0, x0 + w) x [y0, y0 + h) only.
  // `valid` (optional): 1 where the image has data, 0 at its nodata.
  RasterF Grey(int index, Mask* valid = nullptr) const;
  RasterF Grey(int index, int x0, int y0, int width, int height, Mask* valid = nullptr) const;
  // The ranges read so far, keyed by image id (the sidecars' "radiometry").
  nlohmann::json RadiometryJson() const { return grey_.Json(); }
  std::unique_ptr<PointStream> Lidar() const override;
  const Terrain* Dem() const override { return dem_.get(); }

 private:
  Scene scene_;
  std::vector<std::shared_ptr<const Camera>> cameras_;
  mutable io::GreyImages grey_;
  std::unique_ptr<Terrain> dem_;
};

// The learned similarity of `options` (nullopt for NCC), its model checked against its
// model.json before any work; *model_json receives what the sidecar records (null for NCC).
std::optional<matching::LearnedSetup> LoadSimilarity(const matching::SimilarityOptions& options,
                                                     const matching::NccOptions& ncc, nlohmann::json* model_json);

// The similarity factory of a run: the learned one when `learned` is set (its statistics in
// *stats), else nullptr (the matcher's NCC).
matching::SimilarityFactory MakeFactory(const std::optional<matching::LearnedSetup>& learned,
                                        std::shared_ptr<const matching::LearnedStats>* stats);

// A line per level on `err` when progress is on (a terminal), for the user watching.
matching::LevelCallback LevelPrinter(std::ostream* err, const std::string& command);

nlohmann::json LevelsJson(const matching::MatchResult& r);

// --out of a depth / disparity raster: .tif, .tiff or .pfm; InputError otherwise.
void CheckRasterOutput(const std::string& path);

// Invalidates `value` (and zeroes `confidence`, when given and of its size) where `valid` is 0:
// no match where the reference has no data. Returns how many valid pixels it took away.
int64_t MaskNodata(const Mask& valid, RasterF* value, RasterF* confidence = nullptr);

}  // namespace dimkit::pipelines
