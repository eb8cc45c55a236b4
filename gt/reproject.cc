#include "gt/reproject.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/memory.h"

namespace dimkit::gt {

void ProjectedPoints::Reserve(size_t n) {
  u.reserve(n); v.reserve(n); value.reserve(n); range.reserve(n); cls.reserve(n);
}

void ProjectedPoints::ReserveHuge(size_t n) {
  dimkit::ReserveHuge(&u, n); dimkit::ReserveHuge(&v, n); dimkit::ReserveHuge(&value, n);
  dimkit::ReserveHuge(&range, n); dimkit::ReserveHuge(&cls, n);
}

void ProjectedPoints::Clear() {
  u.clear(); v.clear(); value.clear(); range.clear(); cls.clear(); xyz.clear();
}

void ProjectedPoints::ResizeHuge(size_t n) {
  dimkit::ResizeHuge(&u, n); dimkit::ResizeHuge(&v, n); dimkit::ResizeHuge(&value, n);
  dimkit::ResizeHuge(&range, n); dimkit::ResizeHuge(&cls, n);
}

void ProjectedPoints::CopyIn(size_t at, const ProjectedPoints& o) {
  std::copy(o.u.begin(), o.u.end(), u.begin() + at); std::copy(o.v.begin(), o.v.end(), v.begin() + at);
  std::copy(o.value.begin(), o.value.end(), value.begin() + at);
  std::copy(o.range.begin(), o.range.end(), range.begin() + at);
  std::copy(o.cls.begin(), o.cls.end(), cls.begin() + at);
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

  const bool want_xyz = o.remove_outliers || keep_xyz;
  std::vector<double> kept_xyz;  // world coordinates of the projected points, when needed
  // Capacity for every point of the stream up front: untouched capacity costs no memory, and the
  // pages that do get filled are huge pages (see core/memory.h). Capped so that a billion-point
  // cloud does not reserve address space for points that mostly fall outside the image.
  if (const int64_t expected = stream->ExpectedCount(); expected > 0) {
    out.ReserveHuge(static_cast<size_t>(std::min<int64_t>(expected, int64_t{1} << 28)));
    if (want_xyz) ReserveHuge(&kept_xyz, 3 * static_cast<size_t>(std::min<int64_t>(expected, int64_t{1} << 26)));
  }

  // Blocks of a chunk are projected in parallel into block-local buffers, appended in order (the
  // result does not depend on the thread count). Pinhole projection is thread-safe; the RPC
  // camera's GDAL transformer is not, so RPC blocks run one after the other.
  constexpr size_t kBlock = 1 << 16;
  struct Block {
    ProjectedPoints p;
    std::vector<double> xyz;
    uint64_t dropped = 0, outside = 0;
  };
  PointChunk chunk;
  std::vector<Block> blocks;
  auto process = [&](size_t b) {
    thread_local std::vector<double> xyz, uvd;
    thread_local std::vector<uint32_t> src;
    Block& blk = blocks[b];
    blk.p.Clear();  // capacity kept from chunk to chunk: no fresh pages
    blk.xyz.clear();
    blk.dropped = blk.outside = 0;
    const size_t begin = b * kBlock, end = std::min(chunk.Size(), begin + kBlock);
    xyz.clear();
    src.clear();
    for (size_t i = begin; i < end; ++i) {
      if (drop[chunk.classification[i]]) { ++blk.dropped; continue; }
      xyz.insert(xyz.end(), {chunk.x[i], chunk.y[i], chunk.z[i]});
      src.push_back(static_cast<uint32_t>(i));
    }
    uvd.resize(xyz.size());
    cam.ProjectBatch(xyz.data(), src.size(), uvd.data());
    for (size_t k = 0; k < src.size(); ++k) {
      const double u = uvd[3 * k], v = uvd[3 * k + 1], val = uvd[3 * k + 2];
      if (!(u >= lo_u && u <= hi_u && v >= lo_v && v <= hi_v) || !std::isfinite(val)) {
        ++blk.outside;
        continue;
      }
      const Eigen::Vector3d X(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
      const double range = rpc ? los->Range(X, u, v) : (X - pinhole->center()).norm();
      blk.p.Push(static_cast<float>(u), static_cast<float>(v), static_cast<float>(val),
                 static_cast<float>(range), chunk.classification[src[k]]);
      if (want_xyz) blk.xyz.insert(blk.xyz.end(), {X.x(), X.y(), X.z()});
    }
  };
  while (stream->Next(1 << 20, &chunk)) {
    st.read += chunk.Size();
    blocks.resize((chunk.Size() + kBlock - 1) / kBlock);
    if (pinhole) {
      tbb::parallel_for(size_t{0}, blocks.size(), process);
    } else {
      for (size_t b = 0; b < blocks.size(); ++b) process(b);
    }
    // Appended in parallel at offsets summed in block order: the output's fresh pages are
    // faulted in in parallel (ResizeHuge), then each block copies its points in.
    std::vector<size_t> at(blocks.size() + 1, out.Size());
    for (size_t b = 0; b < blocks.size(); ++b) {
      st.dropped_class += blocks[b].dropped;
      st.behind_or_outside += blocks[b].outside;
      at[b + 1] = at[b] + blocks[b].p.Size();
    }
    const size_t xyz_at = kept_xyz.size();
    out.ResizeHuge(at.back());
    if (want_xyz) ResizeHuge(&kept_xyz, xyz_at + 3 * (at.back() - at.front()));
    tbb::parallel_for(size_t{0}, blocks.size(), [&](size_t b) {
      out.CopyIn(at[b], blocks[b].p);
      if (want_xyz) std::copy(blocks[b].xyz.begin(), blocks[b].xyz.end(), kept_xyz.begin() + xyz_at + 3 * (at[b] - at[0]));
    });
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
