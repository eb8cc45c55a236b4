#include "pipelines/scene_files.h"

#include <filesystem>
#include <iomanip>
#include <ostream>

#include "core/error.h"
#include "core/progress.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/dem_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

SceneFiles::SceneFiles(const std::string& manifest, const RadiometryOptions& radiometry, const std::string& dem,
                       const std::string& geoid)
    : scene_(io::ReadScene(manifest)), grey_(radiometry) {
  DIMKIT_REQUIRE(!dem.empty() || geoid.empty(), "--dem-geoid ", geoid, " given without --dem");
  if (!dem.empty()) dem_ = io::OpenDem(dem, geoid, scene_.crs);
  for (const SceneImage& im : scene_.images) {
    DIMKIT_REQUIRE(fs::exists(im.image_path), im.image_path, ": no such file (image '", im.id, "' of ", manifest, ")");
    cameras_.push_back(io::ReadImageCamera(im, scene_.crs));
  }
}

Image8 SceneFiles::Grey8(int index) const { return ToImage8(Grey(index)); }

RasterF SceneFiles::Grey(int index, Mask* valid) const {
  const SceneImage& im = scene_.images[size_t(index)];
  return grey_.Read(im.image_path, im.id, valid);
}

RasterF SceneFiles::Grey(int index, int x0, int y0, int width, int height, Mask* valid) const {
  const SceneImage& im = scene_.images[size_t(index)];
  return grey_.Read(im.image_path, x0, y0, width, height, im.id, valid);
}

std::unique_ptr<PointStream> SceneFiles::Lidar() const {
  if (scene_.lidar.empty()) return nullptr;
  for (const std::string& path : scene_.lidar)
    DIMKIT_REQUIRE(fs::exists(path), path, ": no such file (listed in the scene's 'lidar')");
  return io::OpenPointStreams(scene_.lidar);
}

std::optional<matching::LearnedSetup> LoadSimilarity(const matching::SimilarityOptions& o,
                                                     const matching::NccOptions& ncc, json* model_json) {
  o.Check();
  *model_json = nullptr;
  if (!o.Learned()) return std::nullopt;
  const std::string& model = o.model;
  DIMKIT_REQUIRE(fs::exists(model), "--model ", model, ": no such file");
  const json j = io::ReadJsonFile(model);
  const matching::ModelSpec spec = matching::ModelSpec::FromJson(j, model);
  DIMKIT_REQUIRE(j.contains("features") && j["features"].is_string(), model,
                 ": field 'features': expected the feature network's ONNX file name");
  const std::string features = io::ResolvePath(model, j["features"].get<std::string>());
  DIMKIT_REQUIRE(fs::exists(features), features, ": no such file (model.json 'features' of ", model, ")");
  matching::LearnedSetup setup;
  setup.features = std::make_shared<matching::FeatureNetwork>(spec, io::ReadTextFile(features), features);
  setup.kind = o.kind == matching::SimilarityKind::kMlp ? matching::LearnedKind::kMlp : matching::LearnedKind::kCosine;
  std::string mlp_path;
  if (setup.kind == matching::LearnedKind::kMlp) {
    DIMKIT_REQUIRE(spec.has_mlp && j["mlp"].is_string(), model,
                   ": --similarity mlp needs the field 'mlp' (the decision network's ONNX file)");
    mlp_path = io::ResolvePath(model, j["mlp"].get<std::string>());
    DIMKIT_REQUIRE(fs::exists(mlp_path), mlp_path, ": no such file (model.json 'mlp' of ", model, ")");
    setup.mlp = std::make_shared<matching::DecisionMlp>(io::ReadTextFile(mlp_path), spec.feature_dim, mlp_path);
  }
  setup.learned_from_scale = o.learned_from_scale;
  setup.ncc = ncc;
  setup.progress = Progress::DefaultEnabled();
  *model_json = {{"model", fs::absolute(model).string()}, {"name", spec.name},
                 {"features", features}, {"mlp", mlp_path}, {"feature_dim", spec.feature_dim},
                 {"tile", spec.tile}, {"overlap", spec.overlap},
                 {"learned_from_scale", o.learned_from_scale}};
  setup.Check();
  return setup;
}

matching::SimilarityFactory MakeFactory(const std::optional<matching::LearnedSetup>& learned,
                                        std::shared_ptr<const matching::LearnedStats>* stats) {
  *stats = std::make_shared<const matching::LearnedStats>();
  if (!learned) return nullptr;
  matching::LearnedFactory f = matching::MakeLearnedFactory(*learned);
  *stats = f.stats;
  return f.factory;
}

matching::LevelCallback LevelPrinter(std::ostream* err, const std::string& command) {
  if (!Progress::DefaultEnabled()) return nullptr;
  return [err, command](int level, int levels, const matching::LevelReport& r) {
    *err << command << ": level " << level + 1 << "/" << levels << " (1/" << r.scale << ", "
         << r.width << "x" << r.height << ", " << r.hypotheses << " hypotheses, "
         << std::fixed << std::setprecision(1) << r.mean_envelope << " per pixel): "
         << std::setprecision(2) << r.seconds << " s, " << 100.0 * r.valid / (double(r.width) * r.height)
         << " % valid\n";
  };
}

json LevelsJson(const matching::MatchResult& r) {
  json j = json::array();
  for (const auto& l : r.levels) j.push_back(l.ToJson());
  return j;
}

int64_t MaskNodata(const Mask& valid, RasterF* value, RasterF* confidence) {
  DIMKIT_CHECK_MSG(valid.Width() == value->Width() && valid.Height() == value->Height(), "nodata mask of ",
                   valid.Width(), "x", valid.Height(), " for a value of ", value->Width(), "x", value->Height());
  const bool conf = confidence && confidence->Width() == value->Width() && confidence->Height() == value->Height();
  int64_t taken = 0;
  for (size_t i = 0; i < value->Size(); ++i) {
    if (valid.Data()[i]) continue;
    taken += IsValid(value->Data()[i]);
    value->Data()[i] = kInvalidDepth;
    if (conf) confidence->Data()[i] = 0;
  }
  return taken;
}

void CheckRasterOutput(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  DIMKIT_REQUIRE(ext == ".tif" || ext == ".tiff" || ext == ".pfm", "--out ", path,
                 ": expected a .tif or .pfm file name");
}

}  // namespace dimkit::pipelines
