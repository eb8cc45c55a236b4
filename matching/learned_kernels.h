// The fast paths of the learned similarities (issue #26). The plain paths sample every feature
// channel from its own plane at each warped position and then take the dot product (cosine) or
// the MLP's query half (a 128 x 64 matrix product per cell); both read 4 scattered floats per
// channel and cell. Here the query's vectors are pixel-interleaved, so a bilinear neighbour is
// one contiguous read, and the work per cell is cut by doing the linear parts first:
//   - cosine: int8 vectors (round(127 f) of unit f). <r, sum_k w_k q_k> = sum_k w_k <r, q_k> is
//     four integer dot products; |sum_k w_k q_k|^2 = sum_kl w_k w_l <q_k, q_l> comes from the
//     neighbour dot products stored per pixel, so renormalising after interpolation is free.
//   - MLP: the query half W_Q f is linear, so sampling the projected query (fp16, hidden values
//     per pixel) equals projecting the sampled features; the layers after run as register-
//     blocked matrix products over blocks of cells.
// Every kernel has a plain scalar twin (same arithmetic) for machines without AVX2, and the
// plain paths of learned.cc remain the reference the tests hold these to.
#pragma once

#include <cstdint>
#include <vector>

#include "matching/similarity.h"

namespace dimkit::matching {

// Unit feature vectors as int8, pixel-interleaved: pixel i's vector at q[i * stride], stride =
// channels rounded up to 16 (zero padded). gram: 5 exact integer dot products per pixel p with
// r = right neighbour, d = lower, rd = lower-right (clamped at the last column / row, as the
// bilinear sampler clamps): <p,p>, <p,r>, <p,d>, <p,rd>, <r,d>. ok = 0 where the float vector
// had a NaN (a prior leaves those where a native pixel has no aligned position).
struct QuantizedFeatures {
  int width = 0, height = 0, channels = 0, stride = 0;
  std::vector<int8_t> q;
  std::vector<float> gram;
  std::vector<uint8_t> ok;
  static QuantizedFeatures FromPlanar(const PlanarImage& unit_features);
};

// Cosine of the reference pixels (x0 + i, y), i < n, with the query sampled bilinearly at
// (mu[i], mv[i]) and renormalised: what CosineSimilarity::Compute gives on sampled planes, up
// to the int8 rounding (|difference| < 0.02 measured on unit 64-d vectors, tested). NaN outside
// the query's pixel centres or where a feature involved is missing.
void CosineWarpedRow(const QuantizedFeatures& reference, int x0, int y, int n,
                     const QuantizedFeatures& query, const float* mu, const float* mv, float* out);
// The same without AVX2 (the scalar twin the dispatcher falls back to; exact same results).
void CosineWarpedRowScalar(const QuantizedFeatures& reference, int x0, int y, int n,
                           const QuantizedFeatures& query, const float* mu, const float* mv,
                           float* out);

// Dense layers for blocks of cells, cell-major: out (n x out_stride) = act(in (n x in_stride)
// W^T + b), with W stored transposed and padded (wt: in x out_stride, zero columns beyond the
// layer's outputs), so padded outputs are 0 and feed zero weights of the next layer.
struct DenseLayerT {
  int in = 0, out = 0, out_stride = 0;  // out_stride: out rounded up to 16
  std::vector<float> wt;                // in x out_stride
  std::vector<float> b;                 // out_stride
};
// relu: max(0, .) on the outputs. n: cells; in_stride >= in.
void DenseForward(const DenseLayerT& l, const float* in, int in_stride, int n, bool relu, float* out);
void DenseForwardScalar(const DenseLayerT& l, const float* in, int in_stride, int n, bool relu,
                        float* out);

// A hidden-value image, fp16, pixel-interleaved (stride = hidden rounded up to 16): the MLP's
// query half of every pixel. ok = 0 where a feature was not finite.
struct ProjectedFeatures {
  int width = 0, height = 0, hidden = 0, stride = 0;
  bool fits = true;  // false when a value exceeds fp16's range (the MLP then takes its plain path)
  std::vector<uint16_t> h;
  std::vector<uint8_t> ok;
};

// rows (n x stride, float): row i += the bilinear sample of `query` at (mu[i], mv[i]) (the
// same bounds, clamping and weights as SampleBilinear). valid[i] = 0, the row left as it was,
// outside the query's pixel centres or where a neighbour is missing.
void AddProjectedSamples(const ProjectedFeatures& query, const float* mu, const float* mv, int n,
                         float* rows, uint8_t* valid);

// Float <-> IEEE half (round to nearest even), the F16C instructions' arithmetic.
uint16_t FloatToHalf(float f);
float HalfToFloat(uint16_t h);

}  // namespace dimkit::matching
