#include "gt/reproject.h"

#include <cmath>

#include "core/error.h"

namespace dimkit::gt {

void ProjectedPoints::Reserve(size_t n) {
  u.reserve(n); v.reserve(n); value.reserve(n); range.reserve(n); cls.reserve(n);
}

void ProjectedPoints::Push(float pu, float pv, float val, float rng, uint8_t c) {
  u.push_back(pu); v.push_back(pv); value.push_back(val); range.push_back(rng); cls.push_back(c);
}

namespace {

// For RPC cameras: unit line-of-sight directions (sensor -> ground) on a coarse grid over the
// image, from two heights through the inverse RPC. Satellite lines of sight vary slowly, so
// bilinear interpolation of a 17 x 17 grid is exact to far below a millimetre of range.
class LineOfSight {
 public:
  explicit LineOfSight(const Camera& cam) : w_(cam.Width()), h_(cam.Height()) {
    for (int j = 0; j <= kN; ++j)
      for (int i = 0; i <= kN; ++i) {
        const double u = (w_ - 1) * i / double(kN), v = (h_ - 1) * j / double(kN);
        const Eigen::Vector3d top = cam.Unproject(u, v, 1000), bottom = cam.Unproject(u, v, 0);
        dirs_[j][i] = (bottom - top).normalized();
      }
    origin_ = cam.Unproject((w_ - 1) / 2.0, (h_ - 1) / 2.0, 20000);
  }
  double Range(const Eigen::Vector3d& X, double u, double v) const {
    const double fu = std::clamp(u / (w_ - 1) * kN, 0.0, double(kN) - 1e-9);
    const double fv = std::clamp(v / (h_ - 1) * kN, 0.0, double(kN) - 1e-9);
    const int i = static_cast<int>(fu), j = static_cast<int>(fv);
    const double a = fu - i, b = fv - j;
    const Eigen::Vector3d d = ((1 - a) * (1 - b) * dirs_[j][i] + a * (1 - b) * dirs_[j][i + 1] +
                               (1 - a) * b * dirs_[j + 1][i] + a * b * dirs_[j + 1][i + 1]).normalized();
    return (X - origin_).dot(d);
  }

 private:
  static constexpr int kN = 16;
  int w_, h_;
  Eigen::Vector3d dirs_[kN + 1][kN + 1];
  Eigen::Vector3d origin_;
};

}  // namespace

ProjectedPoints Reproject(PointStream* stream, const Camera& cam, const ReprojectOptions& o,
                          ReprojectStats* stats, bool keep_xyz) {
  o.Check();
  ReprojectStats st;
  ProjectedPoints out;
  const bool rpc = cam.ValueIsHeight();
  const auto* pinhole = dynamic_cast<const PinholeCamera*>(&cam);
  DIMKIT_CHECK(rpc || pinhole != nullptr);
  std::unique_ptr<LineOfSight> los;
  if (rpc) los = std::make_unique<LineOfSight>(cam);
  const double lo_u = -o.margin_px - 0.5, lo_v = -o.margin_px - 0.5;
  const double hi_u = cam.Width() - 0.5 + o.margin_px, hi_v = cam.Height() - 0.5 + o.margin_px;
  bool drop[256] = {};
  for (int c : o.drop_classes) drop[c] = true;

  PointChunk chunk;
  std::vector<double> xyz, uvd;
  std::vector<double> kept_xyz;  // only for outlier removal
  while (stream->Next(1 << 20, &chunk)) {
    const size_t n = chunk.Size();
    st.read += n;
    xyz.resize(3 * n);
    size_t m = 0;
    std::vector<uint8_t> cls;
    cls.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      if (drop[chunk.classification[i]]) { ++st.dropped_class; continue; }
      xyz[3 * m] = chunk.x[i]; xyz[3 * m + 1] = chunk.y[i]; xyz[3 * m + 2] = chunk.z[i];
      cls.push_back(chunk.classification[i]);
      ++m;
    }
    uvd.resize(3 * m);
    cam.ProjectBatch(xyz.data(), m, uvd.data());
    for (size_t i = 0; i < m; ++i) {
      const double u = uvd[3 * i], v = uvd[3 * i + 1], val = uvd[3 * i + 2];
      if (!(u >= lo_u && u <= hi_u && v >= lo_v && v <= hi_v) || !std::isfinite(val)) {
        ++st.behind_or_outside;
        continue;
      }
      const Eigen::Vector3d X(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      const double range = rpc ? los->Range(X, u, v) : (X - pinhole->center()).norm();
      out.Push(static_cast<float>(u), static_cast<float>(v), static_cast<float>(val),
               static_cast<float>(range), cls[i]);
      if (o.remove_outliers || keep_xyz) kept_xyz.insert(kept_xyz.end(), {X.x(), X.y(), X.z()});
    }
  }
  if (o.remove_outliers && out.Size() > 0) {
    const std::vector<uint8_t> keep = StatisticalOutliers(kept_xyz, o.outlier_neighbours, o.outlier_sigma);
    ProjectedPoints filtered;
    filtered.Reserve(out.Size());
    std::vector<double> xyz_kept;
    for (size_t i = 0; i < out.Size(); ++i) {
      if (!keep[i]) { ++st.outliers; continue; }
      filtered.Push(out.u[i], out.v[i], out.value[i], out.range[i], out.cls[i]);
      if (keep_xyz) xyz_kept.insert(xyz_kept.end(), kept_xyz.begin() + 3 * i, kept_xyz.begin() + 3 * i + 3);
    }
    out = std::move(filtered);
    kept_xyz = std::move(xyz_kept);
  }
  if (keep_xyz) out.xyz = std::move(kept_xyz);
  st.projected = out.Size();
  if (stats) *stats = st;
  return out;
}

}  // namespace dimkit::gt
