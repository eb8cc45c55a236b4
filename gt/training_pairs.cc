#include "gt/training_pairs.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/statistics.h"
#include "core/view_geometry.h"
#include "core/rectification.h"

namespace dimkit::gt {
namespace {

constexpr float kNone = std::numeric_limits<float>::quiet_NaN();

const PinholeCamera* AsPinhole(const Camera* c) { return dynamic_cast<const PinholeCamera*>(c); }

double Median(std::vector<double> v) { return v.empty() ? 0 : MedianInPlace(&v); }

// The native image resampled on the aligned grid (bilinear, 0 outside) and where it is inside.
void Resample(const Image8& native, const AlignMaps& m, Image8* out, Mask* valid) {
  const int aw = m.to_x.Width(), ah = m.to_x.Height();
  cv::Mat src(native.Height(), native.Width(), CV_8U, const_cast<uint8_t*>(native.Data()));
  cv::Mat mx(ah, aw, CV_32F, const_cast<float*>(m.to_x.Data()));
  cv::Mat my(ah, aw, CV_32F, const_cast<float*>(m.to_y.Data()));
  *out = Image8(aw, ah);
  cv::Mat dst(ah, aw, CV_8U, out->Data());
  cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  *valid = Mask(aw, ah);
  for (int y = 0; y < ah; ++y)
    for (int x = 0; x < aw; ++x) {
      const float u = m.to_x.At(x, y), v = m.to_y.At(x, y);
      const bool in = u >= 0 && v >= 0 && u <= native.Width() - 1 && v <= native.Height() - 1;
      valid->At(x, y) = in ? 255 : 0;
      if (!in) out->At(x, y) = 0;
    }
}

// For every aligned pixel of image i: the disparity of the surface the native GT sees there,
// measured as x_left - x_right with both positions projected from the 3-D point (the aligned
// pixel's own column stands for its image's). NaN where the GT has none.
DepthMap AlignedDisparity(const RectifiedPair& rect, int i, const PairView& view, const AlignMaps& m,
                          const Mask& valid, const PairExportOptions& options) {
  const int aw = m.to_x.Width(), ah = m.to_x.Height();
  DepthMap d(aw, ah, kNone);
  tbb::parallel_for(0, ah, [&](int y) {
    for (int x = 0; x < aw; ++x) {
      if (!valid.At(x, y)) continue;
      const double u = m.to_x.At(x, y), v = m.to_y.At(x, y);
      const float z = ResampleDepth(*view.depth, u, v, options);
      if (!std::isfinite(z) || z <= 0) continue;
      Eigen::Vector3d other;
      if (!rect.ProjectAligned(1 - i, view.camera->Unproject(u, v, z), &other)) continue;
      d.At(x, y) = float(i == 0 ? x - other[0] : other[0] - x);
    }
  });
  return d;
}

}  // namespace

void PairExportOptions::Check() const {
  DIMKIT_REQUIRE(min_overlap >= 0 && min_overlap <= 1, "--min-overlap: expected in [0, 1], got ", min_overlap);
  DIMKIT_REQUIRE(min_base_to_height >= 0 && max_base_to_height > min_base_to_height, "--bh: expected 0 <= MIN < MAX, got ",
                 min_base_to_height, ",", max_base_to_height);
  DIMKIT_REQUIRE(max_pairs >= 0, "--max-pairs: expected >= 0, got ", max_pairs);
  DIMKIT_REQUIRE(alpha >= 0 && alpha <= 1, "--alpha: expected in [0, 1], got ", alpha);
  DIMKIT_REQUIRE(discontinuity > 0, "--discontinuity: expected > 0, got ", discontinuity);
  DIMKIT_REQUIRE(occlusion_px > 0, "--occlusion-px: expected > 0, got ", occlusion_px);
  DIMKIT_REQUIRE(tile >= 32, "--tile: expected >= 32 pixels, got ", tile);
  DIMKIT_REQUIRE(tile_overlap >= 0 && tile_overlap < tile, "--tile-overlap: expected in [0, tile), got ", tile_overlap);
  DIMKIT_REQUIRE(min_valid >= 0 && min_valid <= 1, "--min-valid: expected in [0, 1], got ", min_valid);
  DIMKIT_REQUIRE(layout == "default" || layout == "kitti", "--layout: expected default or kitti, got '", layout, "'");
}

float ResampleDepth(const DepthMap& depth, double x, double y, const PairExportOptions& options) {
  const int W = depth.Width(), H = depth.Height();
  const int nx = int(std::lround(x)), ny = int(std::lround(y));
  if (nx < 0 || ny < 0 || nx >= W || ny >= H) return kNone;
  const float nearest = depth.At(nx, ny);
  if (!std::isfinite(nearest) || options.resample == DepthResample::kNearest) return nearest;
  const int x0 = std::clamp(int(std::floor(x)), 0, W - 1), y0 = std::clamp(int(std::floor(y)), 0, H - 1);
  const int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
  const float q[4] = {depth.At(x0, y0), depth.At(x1, y0), depth.At(x0, y1), depth.At(x1, y1)};
  float lo = q[0], hi = q[0];
  for (float v : q) {
    if (!std::isfinite(v)) return nearest;  // never interpolate with an unknown neighbour
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (hi - lo > options.discontinuity * lo) return nearest;  // an edge: no mixed depths
  const double fx = std::clamp(x - x0, 0.0, 1.0), fy = std::clamp(y - y0, 0.0, 1.0);
  return float((q[0] * (1 - fx) + q[1] * fx) * (1 - fy) + (q[2] * (1 - fx) + q[3] * fx) * fy);
}

nlohmann::json PairCandidate::ToJson(const std::vector<PairView>& views) const {
  nlohmann::json j = {{"first", views[first].id}, {"second", views[second].id}, {"overlap", overlap},
                      {"base_to_height", base_to_height}, {"chosen", chosen}};
  if (!reason.empty()) j["reason"] = reason;
  return j;
}

std::vector<PairCandidate> ChoosePairs(const std::vector<PairView>& views, const PairExportOptions& options) {
  options.Check();
  std::vector<PairCandidate> out;
  for (int i = 0; i < int(views.size()); ++i)
    for (int j = i + 1; j < int(views.size()); ++j) {
      PairCandidate c;
      c.first = i, c.second = j;
      const PinholeCamera* a = AsPinhole(views[i].camera);
      const PinholeCamera* b = AsPinhole(views[j].camera);
      if (!a || !b) {
        c.reason = "not two pinhole cameras (RPC epipolar pairs are not built)";
      } else if (a->Width() != b->Width() || a->Height() != b->Height()) {
        c.reason = "the images differ in size";
      } else {
        // Overlap: the first image's GT points on a 48 x 48 grid that land inside the second.
        const DepthMap& d = *views[i].depth;
        int known = 0, seen = 0;
        std::vector<double> depths;
        for (int gy = 0; gy < 48; ++gy)
          for (int gx = 0; gx < 48; ++gx) {
            const int x = int((gx + 0.5) * d.Width() / 48), y = int((gy + 0.5) * d.Height() / 48);
            const float z = d.At(x, y);
            if (!std::isfinite(z) || z <= 0) continue;
            ++known;
            depths.push_back(z);
            Eigen::Vector3d p;
            if (b->Project(a->Unproject(x, y, z), &p) && p[0] >= 0 && p[1] >= 0 && p[0] <= b->Width() - 1 &&
                p[1] <= b->Height() - 1)
              ++seen;
          }
        c.overlap = known ? double(seen) / known : 0;
        // B/H as match defines it, at the first image's centre and median GT depth.
        const double median = Median(depths);
        c.base_to_height =
            median > 0 ? BaseToHeight(*a, *b, (a->Width() - 1) / 2.0, (a->Height() - 1) / 2.0, median).value_or(0) : 0;
        c.reason = known ? ViewRejection(c.overlap, c.base_to_height, options.min_overlap, options.min_base_to_height,
                                         options.max_base_to_height)
                         : StrCat("no GT depth in ", views[i].id);
      }
      out.push_back(c);
    }
  // Ranked as match ranks its queries (core/view_geometry.h), qualified ones first.
  std::stable_sort(out.begin(), out.end(), [](const PairCandidate& x, const PairCandidate& y) {
    if (x.reason.empty() != y.reason.empty()) return x.reason.empty();
    return ViewScore(x.overlap, x.base_to_height) > ViewScore(y.overlap, y.base_to_height);
  });
  int chosen = 0;
  for (PairCandidate& c : out) {
    if (!c.reason.empty()) continue;
    if (options.max_pairs > 0 && chosen >= options.max_pairs) {
      c.reason = StrCat("beyond --max-pairs ", options.max_pairs);
      continue;
    }
    c.chosen = true;
    ++chosen;
  }
  return out;
}

TrainingPair MakeTrainingPair(const PairView& first, const PairView& second, const PairExportOptions& options) {
  options.Check();
  const std::string name = StrCat(first.id, "-", second.id);
  const PinholeCamera* a = AsPinhole(first.camera);
  const PinholeCamera* b = AsPinhole(second.camera);
  DIMKIT_REQUIRE(a && b, "export-pairs: pair ", name, " is not two pinhole cameras (RPC epipolar pairs are not built)");
  DIMKIT_REQUIRE(a->Width() == b->Width() && a->Height() == b->Height(), "export-pairs: pair ", name,
                 ": the images differ in size");
  for (const PairView* v : {&first, &second}) {
    DIMKIT_REQUIRE(v->image->Width() == a->Width() && v->image->Height() == a->Height(), "export-pairs: image ",
                   v->id, " is ", v->image->Width(), "x", v->image->Height(), " but its camera ", a->Width(), "x",
                   a->Height());
    DIMKIT_REQUIRE(v->depth->Width() == a->Width() && v->depth->Height() == a->Height(), "export-pairs: the GT depth of ",
                   v->id, " is ", v->depth->Width(), "x", v->depth->Height(), " but its camera ", a->Width(), "x",
                   a->Height());
  }
  // Left is the view whose aligned columns are larger, so that disparities are positive.
  auto rect = std::make_unique<RectifiedPair>(*a, *b, options.alpha);
  const PairView* left = &first;
  const PairView* right = &second;
  if (rect->DisparitySign() < 0) {
    std::swap(left, right);
    rect = std::make_unique<RectifiedPair>(*AsPinhole(left->camera), *AsPinhole(right->camera), options.alpha);
  }
  DIMKIT_CHECK(rect->DisparitySign() > 0 && rect->DisparitiesAlongRows());
  TrainingPair p;
  p.left_id = left->id;
  p.right_id = right->id;
  const AlignMaps ml = rect->Maps(0), mr = rect->Maps(1);
  Resample(*left->image, ml, &p.left, &p.left_valid);
  Resample(*right->image, mr, &p.right, &p.right_valid);
  p.disparity = AlignedDisparity(*rect, 0, *left, ml, p.left_valid, options);
  const DepthMap right_disparity = AlignedDisparity(*rect, 1, *right, mr, p.right_valid, options);
  // Occlusion: the left pixel's surface lands at u - d in the right image; hidden when the right
  // image sees there (at both neighbouring columns) a surface of clearly larger disparity.
  const int W = rect->Width(), H = rect->Height();
  p.occlusion = Mask(W, H, kVisible);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float d = p.disparity.At(x, y);
      if (!std::isfinite(d)) continue;
      const double xr = x - d;
      const int c0 = int(std::floor(xr)), c1 = c0 + 1;
      if (c0 < 0 || c1 > W - 1 || !p.right_valid.At(c0, y) || !p.right_valid.At(c1, y)) {
        p.occlusion.At(x, y) = kOutside;
        continue;
      }
      const float r0 = right_disparity.At(c0, y), r1 = right_disparity.At(c1, y);
      if (std::isfinite(r0) && std::isfinite(r1) && std::min(r0, r1) > d + options.occlusion_px)
        p.occlusion.At(x, y) = kHidden;
    }
  auto mat = [](const Eigen::Matrix3d& m) {
    return nlohmann::json::array({m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)});
  };
  p.meta = {{"left", p.left_id},
            {"right", p.right_id},
            {"width", W},
            {"height", H},
            {"focal", rect->Focal()},
            {"baseline", rect->Baseline()},
            {"depth", "focal * baseline / disparity (z along the rectified optical axis)"},
            {"disparity", "left (u, v) is right (u - d, v)"},
            {"rectification", StrCat("OpenCV stereoRectify (CALIB_ZERO_DISPARITY, alpha ", options.alpha,
                                     "), distortion folded into the maps")},
            {"turned_90", rect->Turned()},
            {"homography_left", mat(rect->Homography(0))},
            {"homography_right", mat(rect->Homography(1))},
            {"homographies", "undistorted native pixel -> rectified pixel, row-major, before the quarter turn"},
            {"rectified_k", mat(rect->K())},
            {"rectified_rotation", mat(rect->Rotation())},
            {"occlusion", {{"0", "visible"}, {"1", "hidden by a closer surface in the right image"},
                           {"2", "outside the right image"}}},
            {"resample", ToString(options.resample)}};
  return p;
}

std::vector<TileBox> MakeTiles(int w, int h, int tile, int overlap) {
  DIMKIT_CHECK(tile > overlap && overlap >= 0);
  auto starts = [&](int n) {
    std::vector<int> s;
    if (n <= tile) return std::vector<int>{0};
    const int stride = tile - overlap, count = (n - overlap + stride - 1) / stride;
    // Spread the tiles evenly, first and last flush with the borders.
    for (int k = 0; k < count; ++k) s.push_back(int(std::lround(double(k) * (n - tile) / (count - 1))));
    return s;
  };
  std::vector<TileBox> out;
  for (int y : starts(h))
    for (int x : starts(w)) out.push_back({x, y, std::min(tile, w), std::min(tile, h)});
  return out;
}

namespace {
template <typename T>
Raster<T> Crop(const Raster<T>& r, const TileBox& b) {
  Raster<T> out(b.w, b.h);
  for (int y = 0; y < b.h; ++y) std::copy(r.Row(b.y + y) + b.x, r.Row(b.y + y) + b.x + b.w, out.Row(y));
  return out;
}
}  // namespace

TrainingPair CropTile(const TrainingPair& p, const TileBox& b) {
  DIMKIT_CHECK(b.x >= 0 && b.y >= 0 && b.x + b.w <= p.left.Width() && b.y + b.h <= p.left.Height());
  TrainingPair t;
  t.left_id = p.left_id;
  t.right_id = p.right_id;
  t.left = Crop(p.left, b);
  t.right = Crop(p.right, b);
  t.left_valid = Crop(p.left_valid, b);
  t.right_valid = Crop(p.right_valid, b);
  t.disparity = Crop(p.disparity, b);
  t.occlusion = Crop(p.occlusion, b);
  for (int y = 0; y < b.h; ++y)
    for (int x = 0; x < b.w; ++x) {
      const float d = t.disparity.At(x, y);
      if (std::isfinite(d) && (x - d < 0 || x - d > b.w - 1)) t.occlusion.At(x, y) = kOutside;
    }
  t.meta = p.meta;
  t.meta["width"] = b.w;
  t.meta["height"] = b.h;
  t.meta["tile"] = {{"x", b.x}, {"y", b.y}, {"width", b.w}, {"height", b.h},
                    {"pair_width", p.left.Width()}, {"pair_height", p.left.Height()}};
  return t;
}

TileStats ComputeTileStats(const TrainingPair& p, const TileBox& b) {
  TileStats s;
  int64_t known = 0, occluded = 0;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (int y = b.y; y < b.y + b.h; ++y)
    for (int x = b.x; x < b.x + b.w; ++x) {
      const float d = p.disparity.At(x, y);
      if (!std::isfinite(d)) continue;
      ++known;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      if (p.occlusion.At(x, y) != kVisible) ++occluded;
    }
  if (known) {
    s.min_disparity = lo;
    s.max_disparity = hi;
    s.occluded_share = double(occluded) / known;
  }
  s.valid_share = double(known) / (int64_t(b.w) * b.h);
  return s;
}

}  // namespace dimkit::gt
