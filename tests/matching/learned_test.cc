// The published MS-AFF network through OpenCV DNN against the reference outputs TorchScript
// computed at conversion (tools/models/convert_torchscript.py). Skips, saying why, when the
// converted model is absent (./scripts/test converts it whenever ../shared/models is there).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "io/atomic_file.h"
#include "io/grey_io.h"
#include "io/scene_io.h"
#include "matching/learned.h"
#include "matching/sweep.h"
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

// OpenCV DNN's features of the reference image against those of torch at export, and tiled
// inference against one tile.
void CheckFeatures(const std::string& dir) {
  const nlohmann::json j = io::ReadJsonFile(dir + "/model.json");
  const ModelSpec spec = ModelSpec::FromJson(j, dir + "/model.json");
  FeatureNetwork net(spec, io::ReadTextFile(dir + "/" + j["features"].get<std::string>()), "features.onnx");
  const int T = spec.tile, C = spec.feature_dim;
  RasterF image(T, T);
  image.Vector() = ReadF32(dir + "/reference/image.f32", size_t(T) * T);
  const PlanarImage got = net.ComputeTile(image);
  double worst = 0;
  if (j["reference"].contains("feature_pixels")) {
    // Features at sampled pixels (y, x), channel-major: C x N (a shipped model stays small).
    const int n = j["reference"]["features_shape"][1];
    const std::vector<float> want = ReadF32(dir + "/reference/features.f32", size_t(C) * n);
    std::vector<int32_t> pix(size_t(2) * n);
    std::ifstream f(dir + "/" + j["reference"]["feature_pixels"].get<std::string>(), std::ios::binary);
    f.read(reinterpret_cast<char*>(pix.data()), std::streamsize(pix.size() * 4));
    ASSERT_EQ(size_t(f.gcount()), pix.size() * 4);
    for (int c = 0; c < C; ++c)
      for (int k = 0; k < n; ++k)
        worst = std::max(worst, double(std::fabs(got.Channel(c)[pix[2 * k] * T + pix[2 * k + 1]] - want[size_t(c) * n + k])));
  } else {
    const std::vector<float> want = ReadF32(dir + "/reference/features.f32", size_t(C) * T * T);
    for (size_t i = 0; i < want.size(); ++i) worst = std::max(worst, double(std::fabs(got.data[i] - want[i])));
  }
  EXPECT_LT(worst, 1e-3) << "max |OpenCV DNN - torch| over the reference feature values";
  // Tiled inference against the single tile: tiles of T / 2 (the graph is fully convolutional,
  // so OpenCV reshapes it) with the model's overlap discarded, so that the T x T image is cut
  // into several tiles with seams inside it; compared away from the image border, where
  // mirroring and zero padding differ anyway.
  ModelSpec half = spec;
  half.tile = T / 2;
  ASSERT_GT(half.tile, 2 * spec.overlap);
  FeatureNetwork small(half, io::ReadTextFile(dir + "/" + j["features"].get<std::string>()), "features.onnx");
  const PlanarImage tiled = small.Compute(image, false);
  const int o = spec.overlap;
  double seam = 0;
  for (int c = 0; c < C; ++c)
    for (int y = o; y < T - o; ++y)
      for (int x = o; x < T - o; ++x)
        seam = std::max(seam, double(std::fabs(tiled.Channel(c)[y * T + x] - got.Channel(c)[y * T + x])));
  ::testing::Test::RecordProperty("tile_seam_max_abs", std::to_string(seam));
  EXPECT_LT(seam, 0.05) << "tiles of " << half.tile << " with overlap " << o << " differ from one tile by " << seam;
  std::cout << "features: max |OpenCV - TorchScript| = " << worst << ", tiled vs one tile = " << seam << "\n";
}

// The MLP read from ONNX (whole and split) against torch's similarities at export.
void CheckMlp(const std::string& dir) {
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
  std::vector<float> fr(size_t(n) * spec.feature_dim), fq(fr.size());
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < spec.feature_dim; ++c) {
      fr[size_t(c) * n + i] = pairs[size_t(i) * 2 * spec.feature_dim + c];
      fq[size_t(c) * n + i] = pairs[size_t(i) * 2 * spec.feature_dim + spec.feature_dim + c];
    }
  std::vector<float> h1(size_t(mlp.Hidden()) * n), split(n);
  mlp.ReferenceHalf(fr.data(), n, n, h1.data());
  mlp.AddQueryHalf(fq.data(), n, h1.data());
  mlp.FromFirstLayer(h1.data(), n, split.data());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(split[i], want[i], 1e-4);
}

TEST(MsAff, OpenCvFeaturesEqualTorchScript) {
  SKIP_WITHOUT_MODEL(dir);
  CheckFeatures(dir);
}

TEST(MsAff, MlpSimilaritiesEqualTorchScript) {
  SKIP_WITHOUT_MODEL(dir);
  CheckMlp(dir);
}

// The model dimkit ships (tools/train): always present, always checked.
const std::string kShipped = std::string(DIMKIT_SOURCE_DIR) + "/data-samples/models/dimkit-small";

TEST(ShippedModel, OpenCvFeaturesEqualTorch) { CheckFeatures(kShipped); }
TEST(ShippedModel, MlpSimilaritiesEqualTorch) { CheckMlp(kShipped); }

// MlpSimilarity (split first layer, per-tile reference half cached per thread) against the
// whole network on concatenated features, over several tiles and two pairs interleaved as the
// sweep calls them. Random weights: needs no model.
TEST(MlpSimilarity, EqualsTheWholeNetworkOnEveryNeededCell) {
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0.f, 0.5f);
  const int C = 5, W = 11, H = 9;
  auto layer = [&](int in, int out) {
    DecisionMlp::Layer l;
    l.in = in, l.out = out;
    for (int i = 0; i < in * out; ++i) l.w.push_back(g(rng));
    for (int i = 0; i < out; ++i) l.b.push_back(g(rng));
    return l;
  };
  auto mlp = std::make_shared<const DecisionMlp>(
      std::vector<DecisionMlp::Layer>{layer(2 * C, 7), layer(7, 6), layer(6, 1)}, C);
  auto image = [&] {
    auto p = std::make_shared<PlanarImage>(PlanarImage{W, H, C, std::vector<float>(size_t(C) * W * H)});
    for (float& v : p->data) v = g(rng);
    return p;
  };
  // Reference features per pair, as a prior makes them.
  const std::vector<std::shared_ptr<PlanarImage>> refs{image(), image()}, queries{image(), image()};
  for (auto& r : refs) r->data[3 * W + 4] = std::numeric_limits<float>::quiet_NaN();  // no feature
  std::vector<std::unique_ptr<MlpSimilarity>> sims;
  for (int q = 0; q < 2; ++q) sims.push_back(std::make_unique<MlpSimilarity>(mlp, refs[q], queries[q]));
  // Tiles of 4 x 4 (clipped), region = tile + 1 px margin; "sampled" = the query's own pixels.
  for (int pass = 0; pass < 2; ++pass)
    for (int ty = 0; ty < H; ty += 4)
      for (int tx = 0; tx < W; tx += 4)
        for (int hyp = 0; hyp < 3; ++hyp)
          for (size_t qi = 0; qi < sims.size(); ++qi) {
            TileRegion t;
            t.x0 = tx, t.y0 = ty, t.w = std::min(4, W - tx), t.h = std::min(4, H - ty);
            t.rx0 = std::max(0, tx - 1), t.ry0 = std::max(0, ty - 1);
            t.rw = std::min(W, tx + t.w + 1) - t.rx0, t.rh = std::min(H, ty + t.h + 1) - t.ry0;
            const size_t rn = size_t(t.rw) * t.rh;
            std::vector<float> sampled(C * rn);
            std::vector<uint8_t> valid(rn), needed(size_t(t.w) * t.h);
            const int shift = hyp;  // query pixel = reference pixel shifted left by hyp
            for (int y = 0; y < t.rh; ++y)
              for (int x = 0; x < t.rw; ++x) {
                const int qx = t.rx0 + x - shift, qy = t.ry0 + y;
                valid[y * t.rw + x] = qx >= 0;
                for (int c = 0; c < C; ++c)
                  sampled[c * rn + y * t.rw + x] = qx >= 0 ? queries[qi]->data[(c * H + qy) * W + qx] : 0.f;
              }
            for (size_t i = 0; i < needed.size(); ++i) needed[i] = (i + hyp + qi) % 3 != 0;
            t.needed = needed.data();
            std::vector<float> out(size_t(t.w) * t.h);
            sims[qi]->Compute(t, sampled.data(), valid.data(), out.data());
            for (int y = 0; y < t.h; ++y)
              for (int x = 0; x < t.w; ++x) {
                const int u = tx + x, v = ty + y, qx = u - shift;
                const float got = out[y * t.w + x];
                if (!needed[y * t.w + x] || qx < 0 || (u == 4 && v == 3)) {
                  EXPECT_TRUE(std::isnan(got)) << u << "," << v;
                  continue;
                }
                std::vector<float> pair(2 * C);
                for (int c = 0; c < C; ++c) {
                  pair[c] = refs[qi]->data[(c * H + v) * W + u];
                  pair[C + c] = queries[qi]->data[(c * H + v) * W + qx];
                }
                float want;
                mlp->Evaluate(pair.data(), 1, &want);
                ASSERT_NEAR(got, want, 1e-5) << "tile " << tx << "," << ty << " query " << qi << " pixel " << u << "," << v;
              }
          }
}

TEST(ShippedModel, ModelsThatDisagreeWithModelJsonAreRefused) {
  const std::string dir = kShipped;
  nlohmann::json j = io::ReadJsonFile(dir + "/model.json");
  const std::string onnx = io::ReadTextFile(dir + "/features.onnx");
  const int dim = j["feature_dim"].get<int>(), wrong = 2 * dim;
  j["feature_dim"] = wrong;
  EXPECT_INPUT_ERROR(FeatureNetwork(ModelSpec::FromJson(j, "m.json"), onnx, "features.onnx"),
                     StrCat(dim, "-dimensional"), StrCat("feature_dim ", wrong));
  j["feature_dim"] = dim;
  j["tile"] = 500;  // not a multiple of pad_multiple
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "'tile'", "multiple of 8");
  j["tile"] = 512;
  EXPECT_INPUT_ERROR(DecisionMlp(io::ReadTextFile(dir + "/mlp.onnx"), wrong, "mlp.onnx"),
                     StrCat("made for ", dim, "-dimensional features"));
  j.erase("overlap");
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "m.json", "'overlap'");
  // A misspelt key would leave a default in place without a word: refused, as scene files are.
  j["overlap"] = 64;
  j["input"]["sdt"] = 0.2;
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "m.json", "unknown field 'input.sdt'");
  j["input"].erase("sdt");
  j["tile_size"] = 512;
  EXPECT_INPUT_ERROR(ModelSpec::FromJson(j, "m.json"), "unknown field 'tile_size'");
  j.erase("tile_size");
  ModelSpec::FromJson(j, "m.json");  // the records the tools write (training, checks...) are known
}

}  // namespace
}  // namespace dimkit::matching

namespace dimkit::matching {
namespace {

// The fast paths on real features of real images: the shipped model's features of the
// Middlebury venus pair (../shared), a 160 x 120 tile at whole and sub-pixel disparities over
// venus' range 0-19: cosine within 0.02 of the plain path, the MLP within 2e-3, as on the
// synthetic features of learned_kernels_test.
TEST(ShippedModel, FastPathsEqualThePlainOnesOnRealFeatures) {
  const std::string venus = testing::SharedPath("data/middlebury/venus");
  DIMKIT_SKIP_WITHOUT(venus, "data/middlebury/venus");
  const nlohmann::json j = io::ReadJsonFile(kShipped + "/model.json");
  const ModelSpec spec = ModelSpec::FromJson(j, "model.json");
  const FeatureNetwork net(spec, io::ReadTextFile(kShipped + "/features.onnx"), "features.onnx");
  const DecisionMlp mlp_net(io::ReadTextFile(kShipped + "/mlp.onnx"), spec.feature_dim, "mlp.onnx");
  auto mlp = std::make_shared<const DecisionMlp>(mlp_net);
  io::GreyImages grey;
  const RasterF l = grey.Read(venus + "/im2.ppm"), r = grey.Read(venus + "/im6.ppm");
  auto fl = std::make_shared<PlanarImage>(net.Compute(l, false)), fr = std::make_shared<PlanarImage>(net.Compute(r, false));
  auto ul = std::make_shared<PlanarImage>(*fl), ur = std::make_shared<PlanarImage>(*fr);
  NormalizeFeatures(ul.get());
  NormalizeFeatures(ur.get());
  const CosineSimilarity cosine(ul, ur);
  const MlpSimilarity mlp_sim(mlp, fl, fr);
  const int W = 160, H = 120, x0 = 200, y0 = 150;
  TileRegion t{x0, y0, W, H, x0, y0, W, H, nullptr};
  const size_t n = size_t(W) * H;
  std::vector<float> mu(n), mv(n);
  double worst_cos = 0, worst_mlp = 0;
  int64_t compared = 0;
  for (double d = 0; d < 20; d += 1.75) {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) mu[size_t(y) * W + x] = float(x0 + x - d), mv[size_t(y) * W + x] = float(y0 + y);
    for (int k = 0; k < 2; ++k) {
      const PairSimilarity& s = k == 0 ? static_cast<const PairSimilarity&>(cosine) : mlp_sim;
      const PlanarImage& src = s.QuerySource();
      std::vector<float> samples(n * src.channels), plain(n), fast(n);
      std::vector<uint8_t> valid(n);
      SampleBilinear(src, mu.data(), mv.data(), n, samples.data(), valid.data());
      s.Compute(t, samples.data(), valid.data(), plain.data());
      ASSERT_TRUE(s.ComputeWarped(t, mu.data(), mv.data(), fast.data()));
      for (size_t i = 0; i < n; ++i) {
        ASSERT_EQ(std::isnan(plain[i]), std::isnan(fast[i])) << "pixel " << i << " disparity " << d;
        if (std::isnan(plain[i])) continue;
        (k == 0 ? worst_cos : worst_mlp) = std::max(k == 0 ? worst_cos : worst_mlp, double(std::abs(plain[i] - fast[i])));
        compared += k == 0;
      }
    }
  }
  EXPECT_GT(compared, int64_t(n) * 11);
  EXPECT_LT(worst_cos, 0.02);
  EXPECT_LT(worst_mlp, 2e-3);
  std::printf("venus, %lld cells: largest |fast - plain| cosine %.4f, MLP %.5f\n", (long long)compared, worst_cos, worst_mlp);
}

}  // namespace
}  // namespace dimkit::matching
