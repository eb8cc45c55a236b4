// The published MS-AFF network through OpenCV DNN against the reference outputs TorchScript
// computed at conversion (tools/models/convert_torchscript.py). Skips, saying why, when the
// converted model is absent (./scripts/test converts it whenever ../shared/models is there).
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/scene_io.h"
#include "matching/learned.h"
#include "tests/test_util.h"

namespace dimkit::matching {
namespace {
namespace fs = std::filesystem;

std::string ModelDir() {
  const char* env = std::getenv("DIMKIT_MSAFF_MODEL");
  const fs::path p = env ? fs::path(env) : fs::path(DIMKIT_BINARY_DIR) / "models" / "msaff";
  return fs::exists(p / "model.json") ? p.string() : std::string();
}

std::vector<float> ReadF32(const std::string& path, size_t n) {
  std::vector<float> v(n);
  std::ifstream f(path, std::ios::binary);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(float)));
  EXPECT_EQ(size_t(f.gcount()), n * sizeof(float)) << path;
  return v;
}

#define SKIP_WITHOUT_MODEL(dir)                                                                \
  const std::string dir = ModelDir();                                                          \
  if (dir.empty())                                                                             \
  GTEST_SKIP() << "no converted MS-AFF model (run tools/models/convert_torchscript.py "        \
                  "../shared/models/msaff --out build/models/msaff, or ./scripts/test with "   \
                  "../shared/models present)"

TEST(MsAff, OpenCvFeaturesEqualTorchScript) {
  SKIP_WITHOUT_MODEL(dir);
  const nlohmann::json j = io::ReadJsonFile(dir + "/model.json");
  const ModelSpec spec = ModelSpec::FromJson(j, dir + "/model.json");
  FeatureNetwork net(spec, io::ReadTextFile(dir + "/" + j["features"].get<std::string>()), "features.onnx");
  const int T = spec.tile, C = spec.feature_dim;
  RasterF image(T, T);
  image.Vector() = ReadF32(dir + "/reference/image.f32", size_t(T) * T);
  const std::vector<float> want = ReadF32(dir + "/reference/features.f32", size_t(C) * T * T);
  const PlanarImage got = net.ComputeTile(image);
  double worst = 0;
  for (size_t i = 0; i < want.size(); ++i) worst = std::max(worst, double(std::fabs(got.data[i] - want[i])));
  EXPECT_LT(worst, 1e-3) << "max |OpenCV DNN - TorchScript| over " << want.size() << " feature values";
  // Tiled inference (tiles of T with the overlap discarded) against the single tile, away from
  // the image border where mirroring and zero padding differ anyway.
  const PlanarImage tiled = net.Compute(image, false);
  const int o = spec.overlap;
  double seam = 0;
  for (int c = 0; c < C; ++c)
    for (int y = o; y < T - o; ++y)
      for (int x = o; x < T - o; ++x)
        seam = std::max(seam, double(std::fabs(tiled.Channel(c)[y * T + x] - got.Channel(c)[y * T + x])));
  RecordProperty("tile_seam_max_abs", std::to_string(seam));
  EXPECT_LT(seam, 0.05) << "tiles of " << T << " with overlap " << o << " differ from one tile by " << seam;
  std::cout << "features: max |OpenCV - TorchScript| = " << worst << ", tiled vs one tile = " << seam << "\n";
}

TEST(MsAff, MlpSimilaritiesEqualTorchScript) {
  SKIP_WITHOUT_MODEL(dir);
  const nlohmann::json j = io::ReadJsonFile(dir + "/model.json");
  const ModelSpec spec = ModelSpec::FromJson(j, dir + "/model.json");
  DecisionMlp mlp(io::ReadTextFile(dir + "/" + j["mlp"].get<std::string>()), spec.feature_dim, "mlp.onnx");
  const int n = j["reference"]["pairs_shape"][0];
  const std::vector<float> pairs = ReadF32(dir + "/reference/pairs.f32", size_t(n) * 2 * spec.feature_dim);
  const std::vector<float> want = ReadF32(dir + "/reference/similarities.f32", n);
  std::vector<float> got(n);
  mlp.Evaluate(pairs.data(), n, got.data());
  double worst = 0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, double(std::fabs(got[i] - want[i])));
  EXPECT_LT(worst, 1e-4);
  // The split first layer gives the same as the whole network.
  PlanarImage fr{1, n, spec.feature_dim, {}}, fq = fr;
  fr.data.resize(size_t(n) * spec.feature_dim);
  fq.data.resize(fr.data.size());
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < spec.feature_dim; ++c) {
      fr.data[size_t(c) * n + i] = pairs[size_t(i) * 2 * spec.feature_dim + c];
      fq.data[size_t(c) * n + i] = pairs[size_t(i) * 2 * spec.feature_dim + spec.feature_dim + c];
    }
  const PlanarImage pr = mlp.ProjectReference(fr), pq = mlp.ProjectQuery(fq);
  std::vector<float> h1(pr.data.size()), split(n);
  for (size_t i = 0; i < h1.size(); ++i) h1[i] = pr.data[i] + pq.data[i];
  mlp.FromFirstLayer(h1.data(), n, split.data());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(split[i], want[i], 1e-4);
}

TEST(MsAff, ModelsThatDisagreeWithModelJsonAreRefused) {
  SKIP_WITHOUT_MODEL(dir);
  nlohmann::json j = io::ReadJsonFile(dir + "/model.json");
  const std::string onnx = io::ReadTextFile(dir + "/features.onnx");
  j["feature_dim"] = 32;
  EXPECT_INPUT_ERROR(FeatureNetwork(ModelSpec::FromJson(j, "m.json"), onnx, "features.onnx"),
                     "64-dimensional", "feature_dim 32");
  j["feature_dim"] = 64;
  j["tile"] = 500;  // not a multiple of pad_multiple
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "'tile'", "multiple of 8");
  j["tile"] = 512;
  EXPECT_INPUT_ERROR(DecisionMlp(io::ReadTextFile(dir + "/mlp.onnx"), 32, "mlp.onnx"),
                     "made for 64-dimensional features");
  j.erase("overlap");
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "m.json", "'overlap'");
}

}  // namespace
}  // namespace dimkit::matching
