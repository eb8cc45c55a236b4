#include "gt/walls.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "gt/visibility.h"

namespace dimkit::gt {
namespace {

// A narrow 20 m block (3 m wide, 12 m long) under a camera 100 m up, off-nadir: the Lidar samples
// its roof and the ground around it, not its facades. The ground behind the facade that faces
// the camera projects onto that facade's image, where no Lidar point is in front of it.
struct WallScene {
  PinholeCamera cam{400, 400, 500, 500, 199.5, 199.5, {},
                    (Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished(), {0, 0, 100}};
  ProjectedPoints p;
  std::vector<int> truth;  // 1 hidden, 0 visible
  explicit WallScene(bool bird = false) {
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> x(10, 50), y(-15, 15), rx(27, 30), ry(-6, 6), e(-0.02, 0.02);
    for (int i = 0; i < 500; ++i) Add({rx(rng), ry(rng), 20 + e(rng)}, 6, 0);
    for (int i = 0; i < 12000; ++i) {
      const Eigen::Vector3d X(x(rng), y(rng), e(rng));
      if (X.x() >= 27 && X.x() <= 30 && std::abs(X.y()) <= 6) continue;  // footprint
      Add(X, 2, Hidden(X));
    }
    if (bird) {  // the last ground point becomes an isolated outlier far above the ground
      Eigen::Vector3d uvd;
      const Eigen::Vector3d X(22, 10, 35);
      cam.Project(X, &uvd);
      p.u.back() = uvd.x(); p.v.back() = uvd.y(); p.value.back() = uvd.z();
      p.range.back() = (X - cam.center()).norm(); p.cls.back() = 1;
    }
  }
  // The ray to the camera passes through the block (slab test).
  bool Hidden(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d d = cam.center() - X;
    double t0 = 0, t1 = 1;
    const double lo[3] = {27, -6, 0}, hi[3] = {30, 6, 20};
    for (int a = 0; a < 3; ++a) {
      double ta = (lo[a] - X[a]) / d[a], tb = (hi[a] - X[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    return t0 < t1;
  }
  void Add(const Eigen::Vector3d& X, uint8_t cls, int hidden) {
    Eigen::Vector3d uvd;
    if (!cam.Project(X, &uvd) || uvd.x() < -8 || uvd.y() < -8 || uvd.x() > 407 || uvd.y() > 407) return;
    p.Push(uvd.x(), uvd.y(), uvd.z(), (X - cam.center()).norm(), cls);
    truth.push_back(hidden);
  }
  void Rates(const std::vector<uint8_t>& keep, double* removed, double* kept) const {
    int h = 0, hr = 0, v = 0, vk = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (truth[i]) { ++h; hr += !keep[i]; } else { ++v; vk += keep[i]; }
    }
    *removed = 100.0 * hr / h;
    *kept = 100.0 * vk / v;
  }
};

TEST(RemoveBehindWalls, GroundBehindAnUnsampledFacadeGoes) {
  const WallScene w;
  const VisibilityOptions o;
  std::vector<uint8_t> keep = FilterVisibility(w.p, o).keep;
  double removed_passes, kept_passes;
  w.Rates(keep, &removed_passes, &kept_passes);
  const WallStats st = RemoveBehindWalls(w.p, w.cam, 400, 400, 8, o, &keep);
  double removed, kept;
  w.Rates(keep, &removed, &kept);
  EXPECT_LT(removed_passes, 70.0);  // what the image-plane test alone leaves: the wall's case
  EXPECT_GE(removed, 97.0);
  // The ground in front of the facade stays; what goes lies within a pixel or two of a wall's
  // foot, where the column is barely above the ground.
  EXPECT_GE(kept, 99.0);
  EXPECT_GE(kept, kept_passes - 0.5);
  EXPECT_GT(st.edge_points, 20u);
  const std::vector<uint8_t> before = FilterVisibility(w.p, o).keep;
  EXPECT_EQ(st.removed, static_cast<uint64_t>(std::count(keep.begin(), keep.end(), 0) -
                                              std::count(before.begin(), before.end(), 0)));
}

TEST(RemoveBehindWalls, AnIsolatedHighPointRaisesNoWall) {
  const WallScene with_bird(true), without(false);
  const VisibilityOptions o;
  std::vector<uint8_t> a(with_bird.p.Size(), 1), b(without.p.Size(), 1);
  RemoveBehindWalls(with_bird.p, with_bird.cam, 400, 400, 8, o, &a);
  RemoveBehindWalls(without.p, without.cam, 400, 400, 8, o, &b);
  a.pop_back();  // the bird itself
  b.pop_back();
  EXPECT_EQ(a, b);
}

TEST(RemoveBehindWalls, VegetationStandsOnNoWall) {
  WallScene w;
  for (uint8_t& c : w.p.cls)
    if (c == 6) c = 5;  // the block's roof as a tree crown
  std::vector<uint8_t> keep(w.p.Size(), 1);
  const WallStats st = RemoveBehindWalls(w.p, w.cam, 400, 400, 8, VisibilityOptions(), &keep);
  EXPECT_EQ(st.edge_points, 0u);
  EXPECT_EQ(st.removed, 0u);
}

}  // namespace
}  // namespace dimkit::gt
