#include "gt/tie_points.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/radiometry.h"
#include "sim/plane_scene.h"

namespace dimkit::gt {
namespace {

// Three overlapping nadir views of a textured plane: every track's observations must be the
// same ground point, seen by at least two images; the image left out of `use` never appears.
TEST(TieTracks, ChainsMatchesOfTheSameGroundPoint) {
  std::vector<PinholeCamera> cams;
  std::vector<Image8> images;
  for (double x : {0.0, 25.0, 50.0}) {
    cams.push_back(sim::NadirPinhole(320, 240, 400, x, 150, -0.05));
    images.push_back(ToImage8(sim::RenderPinholePlane(cams.back(), 0.4)));
  }
  images.push_back(images[0]);  // a fourth image, not used
  std::vector<const Image8*> ptrs;
  for (const auto& im : images) ptrs.push_back(&im);
  const std::vector<Track> tracks = TieTracks(ptrs, {true, true, true, false}, TieTrackOptions{});
  ASSERT_GT(tracks.size(), 50u);
  size_t three = 0;
  for (const Track& t : tracks) {
    ASSERT_GE(t.size(), 2u);
    three += t.size() == 3;
    // The ground point of the first observation, on the plane z = 0.
    const TieObservation& o = t.front();
    ASSERT_LT(o.image, 3u);
    const PinholeCamera& c = cams[o.image];
    const Eigen::Vector3d a = c.Unproject(o.u, o.v, 1), b = c.Unproject(o.u, o.v, 2);
    const Eigen::Vector3d ground = a + (b - a) * (-a.z() / (b.z() - a.z()));
    for (const TieObservation& q : t) {
      ASSERT_LT(q.image, 3u) << "an observation in the image left out";
      Eigen::Vector3d uvd;
      ASSERT_TRUE(cams[q.image].Project(ground, &uvd));
      EXPECT_LT(std::hypot(uvd.x() - q.u, uvd.y() - q.v), 1.5);
    }
  }
  EXPECT_GT(three, 10u);  // the middle band is seen by all three
}

}  // namespace
}  // namespace dimkit::gt
