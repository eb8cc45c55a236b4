// Lidar tile selection against brute force: a box that holds a point projecting into the image
// (plus the margin) is never skipped, for a tilted, distorted pinhole and for a windowed camera;
// boxes behind the camera or beside its footprint are skipped.
#include "gt/tile_selection.h"

#include <random>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

namespace dimkit::gt {
namespace {

PinholeCamera Oblique() {
  OpenCvDistortion d;
  d.k1 = -0.12, d.k2 = 0.04, d.p1 = 0.001;
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  return PinholeCamera(800, 600, 700, 700, 410, 290, d, r, Eigen::Vector3d(500, 300, 400));
}

// Brute force: does some point of a 9^3 lattice of the box project inside the image + margin?
bool SomePointSeen(const Camera& c, const Box3& b, double m) {
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j)
      for (int k = 0; k <= 8; ++k) {
        const Eigen::Vector3d x(b[0] + (b[3] - b[0]) * i / 8, b[1] + (b[4] - b[1]) * j / 8, b[2] + (b[5] - b[2]) * k / 8);
        Eigen::Vector3d uvd;
        if (c.Project(x, &uvd) && uvd.x() >= -0.5 - m && uvd.x() <= c.Width() - 0.5 + m && uvd.y() >= -0.5 - m &&
            uvd.y() <= c.Height() - 0.5 + m)
          return true;
      }
  return false;
}

TEST(TileSelection, NeverSkipsABoxWithAVisiblePoint) {
  const PinholeCamera cam = Oblique();
  auto shared = std::make_shared<PinholeCamera>(cam);
  const auto window = CropCamera(shared, 200, 100, 300, 200);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-800, 1800), size(5, 200), zpos(-50, 120);
  const std::vector<const Camera*> cameras = {&cam, window.get()};
  for (const Camera* c : cameras) {
    int seen = 0, kept = 0, skipped_unseen = 0;
    for (int n = 0; n < 4000; ++n) {
      const double x = pos(rng), y = pos(rng), z = zpos(rng), sx = size(rng), sy = size(rng), sz = size(rng) / 4;
      const Box3 b{x, y, z, x + sx, y + sy, z + sz};
      const bool truth = SomePointSeen(*c, b, 16);
      const bool meets = BoxMeetsImage(*c, b, 16);
      seen += truth;
      kept += meets;
      if (truth) {
        EXPECT_TRUE(meets) << "box " << x << " " << y << " " << z << " skipped but seen";
      }
      skipped_unseen += !truth && !meets;
    }
    EXPECT_GT(seen, 20);
    // Selective too: most unseen boxes are skipped.
    EXPECT_GT(skipped_unseen, (4000 - seen) * 6 / 10) << "kept " << kept << " of 4000, seen " << seen;
  }
}

TEST(TileSelection, BehindAndBesideAreSkippedUnknownBoundsKept) {
  const PinholeCamera cam = Oblique();
  EXPECT_FALSE(BoxMeetsImage(cam, {400, 200, 500, 600, 400, 700}, 16));   // above the camera: behind
  EXPECT_FALSE(BoxMeetsImage(cam, {90000, 90000, 0, 90100, 90100, 50}, 16));
  const TileChoice c = ChooseTiles(cam, {{90000, 90000, 0, 90100, 90100, 50}, {1, 1, 1, 0, 0, 0}}, 16);
  EXPECT_EQ(c.used, std::vector<int>{1});  // the file without header bounds
  EXPECT_EQ(c.skipped, std::vector<int>{0});
}

}  // namespace
}  // namespace dimkit::gt
