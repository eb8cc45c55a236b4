// Learned features and similarities (MV-DeepSimNets): a feature network run by OpenCV DNN on
// the CPU in fixed-size tiles, cosine similarity of L2-normalised features, and the MLP decision
// network with its first layer split so that per-pixel projections are computed once per image.
// The model arrives in memory (model.json's fields and the ONNX bytes): io/ reads the files.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/raster.h"
#include "matching/learned_kernels.h"
#include "matching/options.h"
#include "matching/priors.h"
#include "matching/pyramid.h"
#include "matching/similarity.h"

namespace dimkit::matching {

// model.json (docs/matching.md): the network's fixed tile and the input normalisation.
struct ModelSpec {
  std::string name;
  int feature_dim = 64;
  int tile = 512;          // the ONNX graph's fixed input size (square)
  int overlap = 64;        // pixels discarded at each side of a tile (receptive field)
  int pad_multiple = 8;
  double scale = 1 / 255.0, mean = 0.4357, std = 0.1952;  // x -> (x * scale - mean) / std
  bool has_mlp = false;
  // Parses and checks the fields; `where` names the file in messages.
  static ModelSpec FromJson(const nlohmann::json& j, const std::string& where);
};

// The feature network. Construction loads the ONNX bytes and runs one tile to check that the
// graph's input and output agree with the spec (InputError naming `where` otherwise).
class FeatureNetwork {
 public:
  FeatureNetwork(const ModelSpec& spec, const std::string& onnx_bytes, const std::string& where);
  ~FeatureNetwork();
  // Features of a grey image (0-255) at every pixel: tiles of spec.tile with spec.overlap
  // discarded on inner sides, the image mirrored at its border. Channel-planar. With `normalise`,
  // every pixel's vector has unit length (for cosine).
  PlanarImage Compute(const RasterF& image, bool normalise, Progress* progress = nullptr) const;
  // One tile exactly as the graph sees it (sides multiples of pad_multiple, no mirroring).
  // The graph is fully convolutional: any such size runs, not only spec.tile.
  PlanarImage ComputeTile(const RasterF& tile) const;
  const ModelSpec& Spec() const { return spec_; }
  // Largest tile Compute runs (pixels, with its overlap); larger = less recomputed overlap,
  // more memory in OpenCV DNN (measured in bench/feature_bench).
  void SetMaxTilePixels(int64_t pixels) { max_tile_pixels_ = pixels; }
  // The tiles Compute runs on a W x H image: nx x ny tiles of width x height pixels.
  struct Tiling {
    int width, height, nx, ny;
  };
  Tiling Tiles(int W, int H) const;

 private:
  struct Impl;
  ModelSpec spec_;
  int64_t max_tile_pixels_ = 1 << 20;
  std::unique_ptr<Impl> impl_;
};

// Scales every pixel's feature vector to unit length (NaN vectors stay NaN).
void NormalizeFeatures(PlanarImage* f);

// The decision network as dense layers read from its ONNX file: y = W x + b, ReLU between
// layers, a logit out; similarity = sigmoid(logit).
class DecisionMlp {
 public:
  DecisionMlp(const std::string& onnx_bytes, int feature_dim, const std::string& where);
  // Dense layers given directly (out x in row-major weights, biases), for tests and tools.
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> w;  // out x in, row-major
    std::vector<float> b;
  };
  DecisionMlp(std::vector<Layer> layers, int feature_dim);
  int Hidden() const { return static_cast<int>(layers_.front().b.size()); }
  int FeatureDim() const { return feature_dim_; }
  // First layer split: [W_R | W_Q] [f_R; f_Q] + b = (W_R f_R + b) + W_Q f_Q.
  // The query half of every pixel of an image, for the fast path (fp16, pixel-interleaved).
  ProjectedFeatures ProjectQuery(const PlanarImage& features) const;
  // Fast path, cell-major: the reference half (W_R f + b) of n cells whose features are rows of
  // f (n x ld), into out (n x HiddenStride()).
  void ReferenceHalfRows(const float* f, int n, int ld, float* out) const;
  // From first-layer sums (n x HiddenStride(), cell-major, before the ReLU) to similarities;
  // h is overwritten.
  void FromFirstLayerRows(float* h, int n, float* out) const;
  int HiddenStride() const { return fast_.front().out_stride; }
  // Similarities of n cells from their first-layer sums (Hidden() x n, column = cell, already
  // including b): ReLU, then the remaining layers as batched matrix products.
  void FromFirstLayer(const float* h1, int n, float* out) const;
  // First-layer halves on n feature columns (feature_dim x n, column = cell, leading dimension
  // ld): out (Hidden() x n) = W_R f (+ b) or += W_Q f.
  void ReferenceHalf(const float* f, int n, int ld, float* out) const;
  void AddQueryHalf(const float* f, int n, float* out) const;
  // The whole network on concatenated pairs (n x 2 feature_dim, row-major): for the tests.
  void Evaluate(const float* pairs, int n, float* out) const;

 private:
  void CheckLayers(const std::string& where) const;
  void MakeFastLayers();
  std::vector<Layer> layers_;
  int feature_dim_;
  // W^T padded for DenseForward: [0] the reference half with b, [1] the query half without,
  // then layers 1.. of layers_.
  std::vector<DenseLayerT> fast_;
};

// Cosine of L2-normalised features; a query sample is renormalised after interpolation.
// ComputeWarped is the fast path on int8 pixel-interleaved copies (learned_kernels.h), made
// here when not given (the factory shares them between pairs).
class CosineSimilarity : public PairSimilarity {
 public:
  CosineSimilarity(std::shared_ptr<const PlanarImage> reference, std::shared_ptr<const PlanarImage> query,
                   std::shared_ptr<const QuantizedFeatures> quantized_reference = nullptr,
                   std::shared_ptr<const QuantizedFeatures> quantized_query = nullptr);
  Range SimilarityRange() const override { return Range::kSigned; }
  bool PointWise() const override { return true; }
  int Margin() const override { return 0; }
  const PlanarImage& QuerySource() const override { return *query_; }
  void Compute(const TileRegion& r, const float* sampled, const uint8_t* valid,
               float* out) const override;
  bool ComputeWarped(const TileRegion& r, const float* mu, const float* mv, float* out) const override;

 private:
  std::shared_ptr<const PlanarImage> reference_, query_;
  std::shared_ptr<const QuantizedFeatures> qref_, qquery_;
};

// The MLP on (reference, query) features, with the first layer split: the reference half
// W_R f_R + b of a tile is computed once per tile and pair (a thread-local cache) and reused by
// every hypothesis; the query half W_Q f_Q is applied to the sampled features of the cells
// (it is linear, so this equals sampling a projected image, at a sixth of the memory and of
// the sampling). Only the cells inside the envelope (TileRegion::needed) are evaluated.
//
// ComputeWarped, the fast path: the query half sampled from the projected query (fp16,
// DecisionMlp::ProjectQuery, made here when not given), the reference half per tile in
// cell-major rows, and the layers after as blocked matrix products (DenseForward).
class MlpSimilarity : public PairSimilarity {
 public:
  MlpSimilarity(std::shared_ptr<const DecisionMlp> mlp, std::shared_ptr<const PlanarImage> reference_features,
                std::shared_ptr<const PlanarImage> query_features,
                std::shared_ptr<const ProjectedFeatures> projected_query = nullptr);
  Range SimilarityRange() const override { return Range::kUnit; }
  bool PointWise() const override { return true; }
  int Margin() const override { return 0; }
  const PlanarImage& QuerySource() const override { return *query_; }
  void Compute(const TileRegion& r, const float* sampled, const uint8_t* valid,
               float* out) const override;
  bool ComputeWarped(const TileRegion& r, const float* mu, const float* mv, float* out) const override;

 private:
  std::shared_ptr<const DecisionMlp> mlp_;
  std::shared_ptr<const PlanarImage> reference_, query_;
  std::shared_ptr<const ProjectedFeatures> projected_;
  uint64_t id_;  // tells the tile cache apart from objects that once had this address
};

// The similarity of each level for `dimkit match / stereo --similarity cosine|mlp`: NCC at the
// levels coarser than 1 / learned_from_scale (the paper: learned features from R/4), learned
// features at the others. Features (and MLP projections) are computed once per image and level,
// never per hypothesis.
enum class LearnedKind { kCosine, kMlp };
struct LearnedSetup {
  std::shared_ptr<const FeatureNetwork> features;
  std::shared_ptr<const DecisionMlp> mlp;  // for kMlp
  LearnedKind kind = LearnedKind::kCosine;
  int learned_from_scale = SimilarityOptions().learned_from_scale;  // 1 = every level learned
  NccOptions ncc;                          // the coarser levels
  bool progress = false;
  // Per query (by index; empty = none): features of each pair computed in its aligned geometry
  // and brought back (the reference's then differ per pair).
  std::vector<std::shared_ptr<const PairPrior>> priors;
  // InputError for a bad learned_from_scale or NCC window; a missing network is a bug (CHECK).
  void Check() const;
};

// What the learned similarity did, filled as the matcher runs.
struct LearnedStats {
  double feature_seconds = 0;   // in the feature network
  int64_t feature_maps = 0;     // images (per level and prior) whose features were computed
};

struct LearnedFactory {
  SimilarityFactory factory;
  std::shared_ptr<const LearnedStats> stats;  // read after the match
};

// Caches features by what the images are (LevelImage::key, and the prior of the pair they are
// seen through), so one factory serves a whole run, late fusion's pairs included.
LearnedFactory MakeLearnedFactory(const LearnedSetup& setup);

}  // namespace dimkit::matching
