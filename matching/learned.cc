#include "matching/learned.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <atomic>
#include <map>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "core/error.h"
#include "core/json_fields.h"

namespace dimkit::matching {

ModelSpec ModelSpec::FromJson(const nlohmann::json& j, const std::string& where) {
  // Strict (core/json_fields.h): a misspelt key would silently leave a default in place.
  JsonFields f(j, where, "");
  ModelSpec s;
  if (f.Has("name")) s.name = f.String("name");
  s.feature_dim = f.PositiveInt("feature_dim");
  s.tile = f.PositiveInt("tile");
  s.overlap = f.Int("overlap");
  if (f.Has("pad_multiple")) s.pad_multiple = f.PositiveInt("pad_multiple");
  DIMKIT_REQUIRE(s.feature_dim >= 1 && s.feature_dim <= 1024, where, ": field 'feature_dim': expected 1..1024, got ", s.feature_dim);
  DIMKIT_REQUIRE(s.pad_multiple >= 1 && s.tile % s.pad_multiple == 0, where, ": field 'tile': expected a multiple of ",
                 s.pad_multiple, ", got ", s.tile);
  DIMKIT_REQUIRE(s.overlap >= 0 && 2 * s.overlap < s.tile, where, ": field 'overlap': expected 0 <= overlap < tile / 2, got ",
                 s.overlap);
  if (f.Has("input")) {
    JsonFields in(f.Get("input"), where, "input");
    if (in.Has("scale")) s.scale = in.Number("scale");
    if (in.Has("mean")) s.mean = in.Number("mean");
    if (in.Has("std")) s.std = in.Number("std");
    in.Finish();
    DIMKIT_REQUIRE(s.std > 0, where, ": field 'input.std': expected > 0");
  }
  s.has_mlp = f.Has("mlp");
  if (f.Has("features")) f.String("features");
  if (s.has_mlp) f.String("mlp");
  // What the converters and the trainer record for people and for the tests (docs/formats.md,
  // "model.json"): known, not read here.
  for (const char* record : {"mlp_layers", "reference", "training", "checks", "converted_from"}) f.Allow(record);
  f.Finish();
  return s;
}

struct FeatureNetwork::Impl {
  mutable cv::dnn::Net net;
};

FeatureNetwork::FeatureNetwork(const ModelSpec& spec, const std::string& onnx, const std::string& where)
    : spec_(spec), impl_(std::make_unique<Impl>()) {
  try {
    impl_->net = cv::dnn::readNetFromONNX(onnx.data(), onnx.size());
  } catch (const cv::Exception& e) {
    throw InputError(StrCat(where, ": OpenCV DNN cannot load it: ", e.what()));
  }
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // One tile through the graph: its input size and feature dimension must be model.json's.
  cv::Mat out;
  try {
    const int shape[4] = {1, 1, spec.tile, spec.tile};
    impl_->net.setInput(cv::Mat(4, shape, CV_32F, cv::Scalar(0)));
    out = impl_->net.forward();
  } catch (const cv::Exception& e) {
    throw InputError(StrCat(where, ": a ", spec.tile, "x", spec.tile, " tile (model.json 'tile') does not run: ", e.what()));
  }
  DIMKIT_REQUIRE(out.dims == 4 && out.size[2] == spec.tile && out.size[3] == spec.tile, where,
                 ": the network's output is not one feature map of the input's size (", spec.tile, "x", spec.tile, ")");
  DIMKIT_REQUIRE(out.size[1] == spec.feature_dim, where, ": the network gives ", out.size[1],
                 "-dimensional features but model.json says feature_dim ", spec.feature_dim);
}

FeatureNetwork::~FeatureNetwork() = default;

PlanarImage FeatureNetwork::ComputeTile(const RasterF& tile) const {
  DIMKIT_CHECK(tile.Width() % spec_.pad_multiple == 0 && tile.Height() % spec_.pad_multiple == 0);
  const int TW = tile.Width(), TH = tile.Height(), shape[4] = {1, 1, TH, TW};
  cv::Mat in(4, shape, CV_32F);
  float* p = in.ptr<float>();
  for (size_t i = 0; i < tile.Size(); ++i)
    p[i] = static_cast<float>((tile.Data()[i] * spec_.scale - spec_.mean) / spec_.std);
  impl_->net.setInput(in);
  const cv::Mat out = impl_->net.forward();
  DIMKIT_CHECK(out.dims == 4 && out.size[2] == TH && out.size[3] == TW && out.size[1] == spec_.feature_dim);
  PlanarImage f;
  f.width = TW;
  f.height = TH;
  f.channels = spec_.feature_dim;
  f.data.assign(out.ptr<float>(), out.ptr<float>() + size_t(TW) * TH * spec_.feature_dim);
  return f;
}

FeatureNetwork::Tiling FeatureNetwork::Tiles(int W, int H) const {
  // Fewer, larger tiles recompute less of the overlap each discards at its inner sides (512-px
  // tiles on a 768 x 576 image ran 2.4 times its pixels through the network; one 896 x 704
  // tile runs 1.4 times). The split of each axis into n tiles with the fewest pixels computed
  // in all, each tile within max_tile_pixels (or the graph's own tile, if that is larger).
  const int m = spec_.pad_multiple, o = spec_.overlap;
  auto round_up = [m](int v) { return (v + m - 1) / m * m; };
  const int64_t budget = std::max<int64_t>(max_tile_pixels_, int64_t(spec_.tile) * spec_.tile);
  Tiling best{0, 0, 0, 0};
  int64_t best_cost = std::numeric_limits<int64_t>::max();
  for (int nx = 1; nx <= W; ++nx) {
    const int tw = round_up((W + nx - 1) / nx + 2 * o);
    if (int64_t(tw) * round_up(1 + 2 * o) > budget) continue;
    for (int ny = 1; ny <= H; ++ny) {
      const int th = round_up((H + ny - 1) / ny + 2 * o);
      if (int64_t(tw) * th > budget) continue;
      const int64_t cost = int64_t(nx) * ny * tw * th;
      if (cost < best_cost) best_cost = cost, best = {tw, th, nx, ny};
      break;  // more rows of tiles only cost more
    }
    if (tw <= round_up(1 + 2 * o)) break;  // one kept column per tile: narrower is no use
  }
  DIMKIT_CHECK(best.nx > 0);
  return best;
}

PlanarImage FeatureNetwork::Compute(const RasterF& image, bool normalise, Progress* progress) const {
  const int W = image.Width(), H = image.Height(), o = spec_.overlap, C = spec_.feature_dim;
  // The graph is fully convolutional: an image smaller than a tile (the coarser levels) runs in
  // a smaller square tile instead of a mostly mirrored one.
  const Tiling tiling = Tiles(W, H);
  const int TW = tiling.width, TH = tiling.height;
  const int inner_x = TW - 2 * o, inner_y = TH - 2 * o;  // pixels kept per tile and axis
  PlanarImage f;
  f.width = W;
  f.height = H;
  f.channels = C;
  f.data.assign(size_t(W) * H * C, 0.f);
  auto mirror = [](int i, int n) {
    if (n == 1) return 0;
    const int period = 2 * (n - 1);
    i %= period;
    if (i < 0) i += period;
    return i < n ? i : period - i;
  };
  RasterF tile(TW, TH);
  for (int ty = 0; ty < H; ty += inner_y)
    for (int tx = 0; tx < W; tx += inner_x) {
      // The tile's kept block [tx, tx + inner_x) x [ty, ty + inner_y) sits at offset o inside it.
      for (int y = 0; y < TH; ++y)
        for (int x = 0; x < TW; ++x) tile.At(x, y) = image.At(mirror(tx - o + x, W), mirror(ty - o + y, H));
      const PlanarImage t = ComputeTile(tile);
      for (int c = 0; c < C; ++c)
        for (int y = ty; y < std::min(H, ty + inner_y); ++y) {
          const float* src = t.Channel(c) + size_t(y - ty + o) * TW + o;
          std::copy(src, src + std::min(inner_x, W - tx), f.data.data() + (size_t(c) * H + y) * W + tx);
        }
      if (progress) progress->Advance();
    }
  if (normalise) NormalizeFeatures(&f);
  return f;
}

void NormalizeFeatures(PlanarImage* f) {
  const size_t plane = size_t(f->width) * f->height;
  std::vector<float> norm(plane, 0.f);
  for (int c = 0; c < f->channels; ++c)
    for (size_t i = 0; i < plane; ++i) norm[i] += f->data[c * plane + i] * f->data[c * plane + i];
  for (float& n : norm) n = n > 0 ? 1.f / std::sqrt(n) : 0.f;  // NaN stays NaN
  for (int c = 0; c < f->channels; ++c)
    for (size_t i = 0; i < plane; ++i) f->data[c * plane + i] *= norm[i];
}

DecisionMlp::DecisionMlp(const std::string& onnx, int feature_dim, const std::string& where)
    : feature_dim_(feature_dim) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(onnx.data(), onnx.size());
  } catch (const cv::Exception& e) {
    throw InputError(StrCat(where, ": OpenCV DNN cannot load it: ", e.what()));
  }
  // The dense layers in graph order (OpenCV imports Gemm / MatMul + Add as InnerProduct).
  for (const std::string& name : net.getLayerNames()) {
    cv::Ptr<cv::dnn::Layer> l = net.getLayer(name);
    if (l->type != "InnerProduct") continue;
    DIMKIT_REQUIRE(!l->blobs.empty(), where, ": dense layer '", name, "' has no weights");
    const cv::Mat& w = l->blobs[0];
    Layer layer;
    layer.out = w.size[0];
    layer.in = static_cast<int>(w.total() / w.size[0]);
    layer.w.assign(w.ptr<float>(), w.ptr<float>() + w.total());
    if (l->blobs.size() > 1) layer.b.assign(l->blobs[1].ptr<float>(), l->blobs[1].ptr<float>() + layer.out);
    else layer.b.assign(layer.out, 0.f);
    layers_.push_back(std::move(layer));
  }
  CheckLayers(where);
  MakeFastLayers();
}

DecisionMlp::DecisionMlp(std::vector<Layer> layers, int feature_dim)
    : layers_(std::move(layers)), feature_dim_(feature_dim) {
  CheckLayers("the MLP");
  MakeFastLayers();
}

void DecisionMlp::MakeFastLayers() {
  // W^T of columns [c0, c0 + in) of a layer, outputs padded to a multiple of 16.
  auto transposed = [](const Layer& l, int c0, int in, bool bias) {
    DenseLayerT t;
    t.in = in;
    t.out = l.out;
    t.out_stride = (l.out + 15) / 16 * 16;
    t.wt.assign(size_t(in) * t.out_stride, 0.f);
    t.b.assign(t.out_stride, 0.f);
    for (int m = 0; m < l.out; ++m) {
      for (int k = 0; k < in; ++k) t.wt[size_t(k) * t.out_stride + m] = l.w[size_t(m) * l.in + c0 + k];
      if (bias) t.b[m] = l.b[m];
    }
    return t;
  };
  fast_.clear();
  fast_.push_back(transposed(layers_.front(), 0, feature_dim_, true));
  fast_.push_back(transposed(layers_.front(), feature_dim_, feature_dim_, false));
  for (size_t i = 1; i < layers_.size(); ++i) {
    DenseLayerT t = transposed(layers_[i], 0, layers_[i].in, true);
    // Inputs are the previous layer's padded outputs: zero rows for the padding.
    t.wt.resize(size_t(fast_.back().out_stride) * t.out_stride, 0.f);
    fast_.push_back(std::move(t));
  }
}

ProjectedFeatures DecisionMlp::ProjectQuery(const PlanarImage& f) const {
  DIMKIT_CHECK(f.channels == feature_dim_);
  const DenseLayerT& l = fast_[1];
  ProjectedFeatures p;
  p.width = f.width;
  p.height = f.height;
  p.hidden = l.out;
  p.stride = l.out_stride;
  const size_t plane = size_t(f.width) * f.height;
  p.h.assign(plane * p.stride, 0);
  p.ok.assign(plane, 1);
  constexpr size_t kBlock = 256;
  std::vector<float> in(kBlock * feature_dim_), out(kBlock * p.stride);
  for (size_t i0 = 0; i0 < plane; i0 += kBlock) {
    const int n = int(std::min(kBlock, plane - i0));
    for (int c = 0; c < feature_dim_; ++c) {
      const float* src = f.Channel(c) + i0;
      for (int j = 0; j < n; ++j) in[size_t(j) * feature_dim_ + c] = src[j];
    }
    DenseForward(l, in.data(), feature_dim_, n, false, out.data());
    for (int j = 0; j < n; ++j) {
      const float* o = out.data() + size_t(j) * p.stride;
      uint16_t* h = p.h.data() + (i0 + j) * p.stride;
      for (int k = 0; k < p.hidden; ++k) {
        if (!std::isfinite(o[k])) {
          p.ok[i0 + j] = 0;
          break;
        }
        if (std::abs(o[k]) > 65000.f) p.fits = false;
        h[k] = FloatToHalf(o[k]);
      }
      if (!p.ok[i0 + j]) std::fill_n(h, p.stride, 0);
    }
  }
  return p;
}

void DecisionMlp::ReferenceHalfRows(const float* f, int n, int ld, float* out) const {
  DenseForward(fast_[0], f, ld, n, false, out);
}

void DecisionMlp::FromFirstLayerRows(float* h, int n, float* out) const {
  const int S = fast_.front().out_stride;
  for (size_t i = 0; i < size_t(n) * S; ++i) h[i] = std::max(h[i], 0.f);
  thread_local std::vector<float> a, b;
  const float* in = h;
  int in_stride = S;
  for (size_t i = 2; i < fast_.size(); ++i) {
    std::vector<float>& dst = i % 2 ? b : a;
    dst.resize(size_t(n) * fast_[i].out_stride);
    DenseForward(fast_[i], in, in_stride, n, i + 1 < fast_.size(), dst.data());
    in = dst.data();
    in_stride = fast_[i].out_stride;
  }
  for (int j = 0; j < n; ++j) out[j] = 1.f / (1.f + std::exp(-in[size_t(j) * in_stride]));
}

void DecisionMlp::CheckLayers(const std::string& where) const {
  DIMKIT_REQUIRE(!layers_.empty(), where, ": no dense layer found (expected the MLP decision network)");
  DIMKIT_REQUIRE(layers_.front().in == 2 * feature_dim_, where, ": the MLP takes ", layers_.front().in,
                 " inputs, made for ", layers_.front().in / 2, "-dimensional features, but the features are ",
                 feature_dim_, "-dimensional");
  for (size_t i = 1; i < layers_.size(); ++i)
    DIMKIT_REQUIRE(layers_[i].in == layers_[i - 1].out, where, ": dense layers ", i - 1, " and ", i, " do not chain");
  DIMKIT_REQUIRE(layers_.back().out == 1, where, ": the MLP's last layer gives ", layers_.back().out,
                 " values; expected one logit");
  for (const Layer& l : layers_)
    DIMKIT_CHECK(l.w.size() == size_t(l.in) * l.out && l.b.size() == size_t(l.out));
}

namespace {
using MatrixRM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}

void DecisionMlp::ReferenceHalf(const float* f, int n, int ld, float* out) const {
  const Layer& l = layers_.front();
  // W_R is the first feature_dim columns of W1.
  Eigen::Map<const MatrixRM, 0, Eigen::OuterStride<>> wr(l.w.data(), l.out, feature_dim_, Eigen::OuterStride<>(l.in));
  Eigen::Map<const MatrixRM, 0, Eigen::OuterStride<>> fm(f, feature_dim_, n, Eigen::OuterStride<>(ld));
  Eigen::Map<MatrixRM> pm(out, l.out, n);
  pm.noalias() = wr * fm;
  for (int k = 0; k < l.out; ++k) pm.row(k).array() += l.b[k];
}

void DecisionMlp::AddQueryHalf(const float* f, int n, float* out) const {
  const Layer& l = layers_.front();
  Eigen::Map<const MatrixRM, 0, Eigen::OuterStride<>> wq(l.w.data() + feature_dim_, l.out, feature_dim_, Eigen::OuterStride<>(l.in));
  Eigen::Map<const MatrixRM> fm(f, feature_dim_, n);
  Eigen::Map<MatrixRM> pm(out, l.out, n);
  pm.noalias() += wq * fm;
}

void DecisionMlp::FromFirstLayer(const float* h1, int n, float* out) const {
  MatrixRM h = Eigen::Map<const MatrixRM>(h1, layers_.front().out, n).cwiseMax(0.f);
  for (size_t i = 1; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    Eigen::Map<const MatrixRM> w(l.w.data(), l.out, l.in);
    MatrixRM next = w * h;
    for (int k = 0; k < l.out; ++k) next.row(k).array() += l.b[k];
    if (i + 1 < layers_.size()) next = next.cwiseMax(0.f);
    h.swap(next);
  }
  for (int i = 0; i < n; ++i) out[i] = 1.f / (1.f + std::exp(-h(0, i)));
}

void DecisionMlp::Evaluate(const float* pairs, int n, float* out) const {
  const Layer& l = layers_.front();
  Eigen::Map<const MatrixRM> w(l.w.data(), l.out, l.in);
  Eigen::Map<const MatrixRM> x(pairs, n, l.in);
  MatrixRM h1 = w * x.transpose();
  for (int k = 0; k < l.out; ++k) h1.row(k).array() += l.b[k];
  FromFirstLayer(h1.data(), n, out);
}

namespace {

// Which tile a per-thread cache entry holds (the MLP's reference halves).
struct TileKey {
  uint64_t id = 0;
  int x0 = -1, y0 = -1, w = 0, h = 0;
};

// The entry of similarity `id` for tile t in a thread's cache: the sweep runs the hypotheses of
// one tile outer and its queries inner, so one entry per query suffices. Returns the entry
// holding it, else an entry of another tile (or a new one) re-keyed to it with *fresh = true:
// its contents must then be computed.
template <typename Entry>
Entry* TileEntry(std::vector<Entry>* cache, uint64_t id, const TileRegion& t, bool* fresh) {
  *fresh = false;
  for (Entry& c : *cache)
    if (c.id == id && c.x0 == t.x0 && c.y0 == t.y0 && c.w == t.w && c.h == t.h) return &c;
  *fresh = true;
  Entry* e = nullptr;
  for (Entry& c : *cache)
    if (c.x0 != t.x0 || c.y0 != t.y0 || c.id == id) { e = &c; break; }
  if (!e) e = &cache->emplace_back();
  static_cast<TileKey&>(*e) = {id, t.x0, t.y0, t.w, t.h};
  return e;
}

}  // namespace

CosineSimilarity::CosineSimilarity(std::shared_ptr<const PlanarImage> reference,
                                   std::shared_ptr<const PlanarImage> query,
                                   std::shared_ptr<const QuantizedFeatures> quantized_reference,
                                   std::shared_ptr<const QuantizedFeatures> quantized_query)
    : reference_(std::move(reference)), query_(std::move(query)),
      qref_(std::move(quantized_reference)), qquery_(std::move(quantized_query)) {
  DIMKIT_CHECK(reference_->channels == query_->channels);
  if (!qref_) qref_ = std::make_shared<QuantizedFeatures>(QuantizedFeatures::FromPlanar(*reference_));
  if (!qquery_) qquery_ = std::make_shared<QuantizedFeatures>(QuantizedFeatures::FromPlanar(*query_));
  DIMKIT_CHECK(qref_->width == reference_->width && qquery_->width == query_->width &&
               qref_->channels == reference_->channels && qquery_->channels == query_->channels);
}

bool CosineSimilarity::ComputeWarped(const TileRegion& t, const float* mu, const float* mv, float* out) const {
  const int ox = t.x0 - t.rx0, oy = t.y0 - t.ry0;
  for (int y = 0; y < t.h; ++y) {
    const size_t o = size_t(y + oy) * t.rw + ox;
    float* row = out + size_t(y) * t.w;
    if (!t.needed) {
      CosineWarpedRow(*qref_, t.x0, t.y0 + y, t.w, *qquery_, mu + o, mv + o, row);
      continue;
    }
    // Runs of cells inside the envelope; the others are not stored.
    const uint8_t* need = t.needed + size_t(y) * t.w;
    for (int x = 0; x < t.w;) {
      if (!need[x]) {
        row[x++] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      int e = x;
      while (e < t.w && need[e]) ++e;
      CosineWarpedRow(*qref_, t.x0 + x, t.y0 + y, e - x, *qquery_, mu + o + x, mv + o + x, row + x);
      x = e;
    }
  }
  return true;
}

void CosineSimilarity::Compute(const TileRegion& t, const float* s, const uint8_t* valid,
                               float* out) const {
  const int C = reference_->channels, W = reference_->width;
  const size_t rn = size_t(t.rw) * t.rh, plane = size_t(W) * reference_->height;
  const int ox = t.x0 - t.rx0, oy = t.y0 - t.ry0;
  thread_local std::vector<float> dot, nq;
  for (int y = 0; y < t.h; ++y) {
    dot.assign(t.w, 0.f);
    nq.assign(t.w, 0.f);
    for (int c = 0; c < C; ++c) {
      const float* __restrict fr = reference_->data.data() + c * plane + size_t(t.y0 + y) * W + t.x0;
      const float* __restrict fq = s + c * rn + size_t(y + oy) * t.rw + ox;
      for (int x = 0; x < t.w; ++x) {
        dot[x] += fr[x] * fq[x];
        nq[x] += fq[x] * fq[x];
      }
    }
    const uint8_t* v = valid + size_t(y + oy) * t.rw + ox;
    for (int x = 0; x < t.w; ++x)
      out[size_t(y) * t.w + x] = v[x] && nq[x] > 0 ? std::clamp(dot[x] / std::sqrt(nq[x]), -1.f, 1.f)
                                                   : std::numeric_limits<float>::quiet_NaN();
  }
}

MlpSimilarity::MlpSimilarity(std::shared_ptr<const DecisionMlp> mlp,
                             std::shared_ptr<const PlanarImage> reference_features,
                             std::shared_ptr<const PlanarImage> query_features,
                             std::shared_ptr<const ProjectedFeatures> projected_query)
    : mlp_(std::move(mlp)), reference_(std::move(reference_features)), query_(std::move(query_features)),
      projected_(std::move(projected_query)) {
  static std::atomic<uint64_t> next_id{1};
  id_ = next_id++;
  DIMKIT_CHECK(reference_->channels == mlp_->FeatureDim() && query_->channels == mlp_->FeatureDim());
  if (!projected_) projected_ = std::make_shared<ProjectedFeatures>(mlp_->ProjectQuery(*query_));
  DIMKIT_CHECK(projected_->width == query_->width && projected_->stride == mlp_->HiddenStride());
}

bool MlpSimilarity::ComputeWarped(const TileRegion& t, const float* mu, const float* mv, float* out) const {
  if (!projected_->fits) return false;
  const int C = mlp_->FeatureDim(), S = mlp_->HiddenStride(), W = reference_->width;
  const size_t plane = size_t(W) * reference_->height, tn = size_t(t.w) * t.h;
  const int ox = t.x0 - t.rx0, oy = t.y0 - t.ry0;
  // The reference half of the tile in cell-major rows, once per (pair, tile) on this thread.
  struct TileRows : TileKey {
    std::vector<float> p;     // tn x S
    std::vector<uint8_t> ok;  // finite reference features
  };
  thread_local std::vector<TileRows> cache;
  bool fresh;
  TileRows* half = TileEntry(&cache, id_, t, &fresh);
  if (fresh) {
    thread_local std::vector<float> fr;
    fr.resize(tn * C);
    half->ok.assign(tn, 1);
    for (int c = 0; c < C; ++c)
      for (int y = 0; y < t.h; ++y) {
        const float* src = reference_->data.data() + c * plane + size_t(t.y0 + y) * W + t.x0;
        for (int x = 0; x < t.w; ++x) {
          const size_t i = size_t(y) * t.w + x;
          fr[i * C + c] = src[x];
          if (!std::isfinite(src[x])) half->ok[i] = 0;
        }
      }
    half->p.resize(tn * S);
    mlp_->ReferenceHalfRows(fr.data(), int(tn), C, half->p.data());
  }
  thread_local std::vector<int> cells;
  thread_local std::vector<float> cu, cv, rows, sim;
  thread_local std::vector<uint8_t> ok;
  cells.clear();
  cu.clear();
  cv.clear();
  for (int y = 0; y < t.h; ++y)
    for (int x = 0; x < t.w; ++x) {
      const size_t i = size_t(y) * t.w + x;
      out[i] = std::numeric_limits<float>::quiet_NaN();
      if ((t.needed && !t.needed[i]) || !half->ok[i]) continue;
      cells.push_back(int(i));
      cu.push_back(mu[size_t(y + oy) * t.rw + ox + x]);
      cv.push_back(mv[size_t(y + oy) * t.rw + ox + x]);
    }
  int n = int(cells.size());
  if (n == 0) return true;
  rows.resize(size_t(n) * S);
  for (int j = 0; j < n; ++j) std::copy_n(half->p.data() + size_t(cells[j]) * S, S, rows.data() + size_t(j) * S);
  ok.resize(n);
  AddProjectedSamples(*projected_, cu.data(), cv.data(), n, rows.data(), ok.data());
  // Keep the cells with a sample.
  int m = 0;
  for (int j = 0; j < n; ++j) {
    if (!ok[j]) continue;
    if (m != j) {
      std::copy_n(rows.data() + size_t(j) * S, S, rows.data() + size_t(m) * S);
      cells[m] = cells[j];
    }
    ++m;
  }
  n = m;
  sim.resize(n);
  mlp_->FromFirstLayerRows(rows.data(), n, sim.data());
  for (int j = 0; j < n; ++j) out[cells[j]] = sim[j];
  return true;
}

void MlpSimilarity::Compute(const TileRegion& t, const float* s, const uint8_t* valid, float* out) const {
  const int K = mlp_->Hidden(), C = mlp_->FeatureDim(), W = reference_->width;
  const size_t rn = size_t(t.rw) * t.rh, plane = size_t(W) * reference_->height;
  const int ox = t.x0 - t.rx0, oy = t.y0 - t.ry0;
  // The reference half of the tile, once per (pair, tile) on this thread.
  struct TileHalf : TileKey {
    std::vector<float> p;  // K x (w h)
  };
  thread_local std::vector<TileHalf> halves;
  bool fresh;
  TileHalf* half = TileEntry(&halves, id_, t, &fresh);
  if (fresh) {
    thread_local std::vector<float> fr;
    const int n = t.w * t.h;
    fr.resize(size_t(C) * n);
    for (int c = 0; c < C; ++c)
      for (int y = 0; y < t.h; ++y) {
        const float* src = reference_->data.data() + c * plane + size_t(t.y0 + y) * W + t.x0;
        std::copy(src, src + t.w, fr.data() + size_t(c) * n + size_t(y) * t.w);
      }
    half->p.resize(size_t(K) * n);
    mlp_->ReferenceHalf(fr.data(), n, n, half->p.data());
  }
  // The cells to evaluate: in the envelope, with a valid sample and a finite reference feature
  // (a prior leaves NaN where a native pixel has no aligned position).
  thread_local std::vector<int> cells;
  thread_local std::vector<float> fq, h1, sim;
  cells.clear();
  const size_t tn = size_t(t.w) * t.h;
  for (int y = 0; y < t.h; ++y)
    for (int x = 0; x < t.w; ++x) {
      const size_t i = size_t(y) * t.w + x;
      out[i] = std::numeric_limits<float>::quiet_NaN();
      if ((t.needed && !t.needed[i]) || !valid[size_t(y + oy) * t.rw + ox + x]) continue;
      if (!std::isfinite(half->p[i]) || !std::isfinite(s[size_t(y + oy) * t.rw + ox + x])) continue;
      cells.push_back(static_cast<int>(i));
    }
  const int n = static_cast<int>(cells.size());
  if (n == 0) return;
  fq.resize(size_t(C) * n);
  for (int c = 0; c < C; ++c) {
    const float* pq = s + c * rn;
    float* row = fq.data() + size_t(c) * n;
    for (int j = 0; j < n; ++j) {
      const int x = cells[j] % t.w, y = cells[j] / t.w;
      row[j] = pq[size_t(y + oy) * t.rw + ox + x];
    }
  }
  h1.resize(size_t(K) * n);
  for (int k = 0; k < K; ++k) {
    const float* pr = half->p.data() + k * tn;
    float* row = h1.data() + size_t(k) * n;
    for (int j = 0; j < n; ++j) row[j] = pr[cells[j]];
  }
  mlp_->AddQueryHalf(fq.data(), n, h1.data());
  sim.resize(n);
  mlp_->FromFirstLayer(h1.data(), n, sim.data());
  for (int j = 0; j < n; ++j) out[cells[j]] = sim[j];
}

void LearnedSetup::Check() const {
  DIMKIT_CHECK(features && (kind == LearnedKind::kCosine || mlp));
  CheckLearnedFromScale(learned_from_scale);
  ncc.Check();
}

LearnedFactory MakeLearnedFactory(const LearnedSetup& setup) {
  setup.Check();
  // Features of the current level by (image key, pair prior or -1). Levels run coarse to fine,
  // so a new level drops the previous one's.
  struct Cache {
    int scale = 0;
    std::map<std::pair<std::string, int>, std::shared_ptr<const PlanarImage>> features;
    // The fast paths' copies, by the same keys: int8 vectors (cosine), projected query halves (MLP).
    std::map<std::pair<std::string, int>, std::shared_ptr<const QuantizedFeatures>> quantized;
    std::map<std::pair<std::string, int>, std::shared_ptr<const ProjectedFeatures>> projected;
    std::string ncc_key;
    std::shared_ptr<const NccReference> ncc_stats;
  };
  auto cache = std::make_shared<Cache>();
  auto stats = std::make_shared<LearnedStats>();
  SimilarityFactory factory = [setup, cache, stats](int scale, const LevelImage& ref, const LevelImage& query,
                                                    int q) -> std::unique_ptr<PairSimilarity> {
    if (scale > setup.learned_from_scale) {
      if (cache->ncc_key != ref.key || !cache->ncc_stats) {
        cache->ncc_stats = std::make_shared<NccReference>(ref.pixels, setup.ncc);
        cache->ncc_key = ref.key;
      }
      return std::make_unique<NccSimilarity>(ref.pixels, cache->ncc_stats, query.pixels, setup.ncc);
    }
    if (cache->scale != scale) {
      cache->features.clear();
      cache->quantized.clear();
      cache->projected.clear();
      cache->scale = scale;
    }
    // Features of an image, native (prior key -1) or through pair q's prior.
    const PairPrior* prior = q < int(setup.priors.size()) ? setup.priors[q].get() : nullptr;
    auto features = [&](const LevelImage& im, bool reference) {
      const std::pair<std::string, int> key{im.key, prior ? q : -1};
      auto it = cache->features.find(key);
      if (it != cache->features.end()) return it->second;
      const auto t0 = std::chrono::steady_clock::now();
      const RasterF& px = im.pixels;
      const FeatureNetwork::Tiling tiles = setup.features->Tiles(px.Width(), px.Height());
      Progress bar(StrCat("features 1/", scale), int64_t(tiles.nx) * tiles.ny, setup.progress);
      PlanarImage f;
      if (prior) {
        const AlignMaps maps = prior->Maps(scale, reference, px.Width(), px.Height());
        f = FromAligned(setup.features->Compute(ToAligned(px, maps), false, &bar), maps);
      } else {
        f = setup.features->Compute(px, false, &bar);
      }
      if (setup.kind == LearnedKind::kCosine) NormalizeFeatures(&f);
      bar.Done();
      stats->feature_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++stats->feature_maps;
      auto shared = std::make_shared<const PlanarImage>(std::move(f));
      cache->features[key] = shared;
      return shared;
    };
    const std::pair<std::string, int> rkey{ref.key, prior ? q : -1}, qkey{query.key, prior ? q : -1};
    const auto fr = features(ref, true), fq = features(query, false);
    if (setup.kind == LearnedKind::kCosine) {
      auto quantized = [&](const std::pair<std::string, int>& key, const PlanarImage& f) {
        auto& slot = cache->quantized[key];
        if (!slot) slot = std::make_shared<const QuantizedFeatures>(QuantizedFeatures::FromPlanar(f));
        return slot;
      };
      return std::make_unique<CosineSimilarity>(fr, fq, quantized(rkey, *fr), quantized(qkey, *fq));
    }
    auto& projected = cache->projected[qkey];
    if (!projected) projected = std::make_shared<const ProjectedFeatures>(setup.mlp->ProjectQuery(*fq));
    return std::make_unique<MlpSimilarity>(setup.mlp, fr, fq, projected);
  };
  return {std::move(factory), stats};
}

}  // namespace dimkit::matching
