#include "sim/synthetic_scene.h"

#include <array>
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "io/scene_io.h"
#include "sim/lidar_sim.h"
#include "sim/render.h"
#include "tests/test_util.h"

namespace dimkit::sim {
namespace {

SynthOptions Tiny() {
  return SynthOptionsFromJson(io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"),
                              "tiny.json");
}

const SyntheticScene& TinyScene() {
  static const SyntheticScene scene = GenerateSyntheticScene(Tiny());
  return scene;
}

TEST(SyntheticScene, FlatGroundDepthIsAnalytic) {
  SynthOptions o = Tiny();
  o.city.buildings = 0;
  o.city.trees = 0;
  o.city.cars = 0;
  o.city.terrain_slope_pct = 0;
  o.cameras.distortion = {-0.05, 0.01, 0.0005, -0.0003, 0};  // the ray model includes it
  const CityModel city = GenerateCity(o);
  const auto cams = LayoutCameras(o, city);
  const PinholeCamera& world = cams[1].second;
  const PinholeCamera cam(world.Width(), world.Height(), world.fx(), world.fy(), world.cx(),
                          world.cy(), world.distortion(), world.rotation(),
                          world.center() - Origin(o));
  const RenderedView r = RenderView(city, cam, o.render, o.seed, 1);
  double worst = 0;
  for (int v = 0; v < cam.Height(); ++v)
    for (int u = 0; u < cam.Width(); ++u) {
      // Analytic: the ray through (u, v) meets z = ground at t; depth = t * (d . view).
      const Eigen::Vector3d d = PixelRay(cam, u, v);
      const double t = (o.ground_height_m - cam.center().z()) / d.z();
      const double expected = t * d.dot(cam.ViewDirection());
      worst = std::max(worst, std::abs(r.depth.At(u, v) - expected));
    }
  EXPECT_LT(worst, 1e-4);  // float storage of ~100 m depths
}

TEST(SyntheticScene, RoofPixelsLieOnTheirRoofPlanes) {
  const SyntheticScene& s = TinyScene();
  const CityModel city = GenerateCity(s.options);
  const auto& prims = city.geometry.Primitives();
  const SyntheticView& view = s.views[0];
  const PinholeCamera& cam = dynamic_cast<const PinholeCamera&>(*view.true_camera);
  int checked = 0;
  for (int v = 2; v < cam.Height(); v += 3)
    for (int u = 2; u < cam.Width(); u += 3) {
      const float z = view.depth.At(u, v);
      if (!IsValid(z)) continue;
      // The world point the truth depth says is at (u, v) ...
      const Eigen::Vector3d X = cam.Unproject(u, v, z) - Origin(s.options);
      // ... must sit on the surface of some primitive (on one of its planes, inside it).
      bool on_surface = false;
      for (const Primitive& p : prims) {
        if (!p.Contains(X, 1e-3)) continue;
        for (const HalfSpace& h : p.planes) on_surface |= std::abs(h.n.dot(X) - h.d) < 1e-3;
      }
      EXPECT_TRUE(on_surface) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
  // And roof corners project to pixels whose truth depth matches their own depth.
  int corners = 0;
  for (const SyntheticView& vw : s.views)
    for (const Eigen::Vector3d& c : city.roof_corners) {
      Eigen::Vector3d uvd;
      if (!vw.true_camera->Project(c + Origin(s.options), &uvd)) continue;
      const int u = static_cast<int>(std::lround(uvd.x())), v = static_cast<int>(std::lround(uvd.y()));
      if (u < 2 || v < 2 || u >= cam.Width() - 2 || v >= cam.Height() - 2) continue;
      float best = 1e30f;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const float z = vw.depth.At(u + du, v + dv);
          if (IsValid(z)) best = std::min(best, std::abs(z - static_cast<float>(uvd.z())));
        }
      // A corner may hide behind a taller building; the visible ones match within a pixel's
      // depth change.
      if (best < 0.5f) ++corners;
    }
  EXPECT_GT(corners, 5);
}

TEST(SyntheticScene, LidarPointsLieOnSurfacesWithinNoise) {
  const SyntheticScene& s = TinyScene();
  const CityModel city = GenerateCity(s.options);
  const SimulatedLidar lidar = SimulateLidar(city, s.options, {0, 0}, {city.width, city.depth});
  double sum2 = 0;
  size_t n = 0;
  for (size_t i = 0; i < lidar.cloud.Size(); ++i) {
    if (lidar.primitive[i] < 0) continue;
    const Eigen::Vector3d noisy(lidar.cloud.x[i], lidar.cloud.y[i], lidar.cloud.z[i]);
    const Eigen::Vector3d& truth = lidar.true_points[i];
    const Primitive& p = city.geometry.Primitives()[lidar.primitive[i]];
    // The noise-free point is on the hit face ...
    EXPECT_LT(std::abs(lidar.normals[i].dot(truth) -
                       [&] { for (const auto& h : p.planes) if (h.n == lidar.normals[i]) return h.d; return 1e30; }()),
              1e-6);
    sum2 += (noisy - truth).squaredNorm();
    ++n;
  }
  ASSERT_GT(n, 10000u);
  const double sigma = std::sqrt(sum2 / n);
  EXPECT_NEAR(sigma, s.options.lidar.range_noise_m, 0.1 * s.options.lidar.range_noise_m);
  // Classes: ground, buildings and vegetation are all present, and class-7 outliers too.
  std::array<int, 256> classes{};
  for (uint8_t c : s.lidar.classification) ++classes[c];
  EXPECT_GT(classes[2], 0);
  EXPECT_GT(classes[5], 0);
  EXPECT_GT(classes[6], 0);
  EXPECT_EQ(classes[7], static_cast<int>(s.lidar_outliers));
  // World coordinates: large projected values.
  EXPECT_GT(s.lidar.x[0], 5e5);
  EXPECT_GT(s.lidar.y[0], 6e6);
}

TEST(SyntheticScene, DeterministicForASeed) {
  const SyntheticScene& a = TinyScene();
  const SyntheticScene b = GenerateSyntheticScene(Tiny());
  ASSERT_EQ(a.views.size(), b.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) {
    EXPECT_EQ(a.views[i].image.Vector(), b.views[i].image.Vector());
    EXPECT_EQ(std::memcmp(a.views[i].depth.Data(), b.views[i].depth.Data(),
                          a.views[i].depth.Size() * 4), 0);
  }
  EXPECT_EQ(a.lidar.x, b.lidar.x);
  SynthOptions other = Tiny();
  other.seed = 2;
  const SyntheticScene c = GenerateSyntheticScene(other);
  EXPECT_NE(a.views[0].image.Vector(), c.views[0].image.Vector());
}

TEST(SyntheticScene, GcpsReprojectWithinNoiseOnlyThroughTrueCameras) {
  const SyntheticScene& s = TinyScene();
  ASSERT_GE(s.ground_points.size(), 6u);
  double true2 = 0, given2 = 0;
  int n = 0;
  for (const GcpObservation& o : s.observations) {
    const GroundPoint* g = nullptr;
    for (const auto& p : s.ground_points) {
      if (p.id == o.id) g = &p;
    }
    ASSERT_NE(g, nullptr);
    const SyntheticView* view = nullptr;
    for (const auto& v : s.views) {
      if (v.id == o.image) view = &v;
    }
    ASSERT_NE(view, nullptr);
    Eigen::Vector3d a, b;
    ASSERT_TRUE(view->true_camera->Project({g->x, g->y, g->z}, &a));
    ASSERT_TRUE(view->given_camera->Project({g->x, g->y, g->z}, &b));
    true2 += std::pow(a.x() - o.u, 2) + std::pow(a.y() - o.v, 2);
    given2 += std::pow(b.x() - o.u, 2) + std::pow(b.y() - o.v, 2);
    ++n;
  }
  // Chi-square with 2n degrees of freedom at the stated noise: the true cameras must fit it
  // (within 4 standard deviations of the distribution), the perturbed ones must not.
  const double sigma2 = s.options.gcp.noise_px * s.options.gcp.noise_px;
  const double dof = 2.0 * n, spread = 4 * std::sqrt(2 * dof);
  EXPECT_NEAR(true2 / sigma2, dof, spread);
  EXPECT_GT(given2 / sigma2, dof + spread);  // co-registration has work to do
}

TEST(SyntheticScene, MasksAreConsistentWithTruth) {
  const SyntheticScene& s = TinyScene();
  for (const SyntheticView& v : s.views) {
    size_t seen = 0, valid = 0;
    for (size_t i = 0; i < v.depth.Size(); ++i) {
      valid += IsValid(v.depth.Data()[i]);
      seen += v.lidar_seen.Data()[i] != 0;
      if (v.lidar_seen.Data()[i]) {
        EXPECT_TRUE(IsValid(v.depth.Data()[i]));
      }
    }
    // Nadir views see mostly roofs and ground, which the Lidar covers.
    EXPECT_GT(static_cast<double>(seen) / valid, 0.8) << v.id;
  }
  ASSERT_FALSE(s.occlusions.empty());
  // A pixel of `from` marked visible in `to` must land where `to`'s truth depth agrees with its
  // own depth; one marked hidden (and inside `to`) must land behind `to`'s surface.
  for (const SyntheticOcclusion& o : s.occlusions) {
    const SyntheticView& a = s.views[o.from];
    const SyntheticView& b = s.views[o.to];
    size_t visible = 0, visible_ok = 0, hidden_inside = 0, hidden_ok = 0;
    for (int v = 0; v < a.depth.Height(); v += 2)
      for (int u = 0; u < a.depth.Width(); u += 2) {
        const float z = a.depth.At(u, v);
        if (!IsValid(z)) continue;
        Eigen::Vector3d uvd;
        if (!b.true_camera->Project(a.true_camera->Unproject(u, v, z), &uvd)) continue;
        const int ub = static_cast<int>(std::lround(uvd.x())), vb = static_cast<int>(std::lround(uvd.y()));
        // Away from b's border, where rounding would put outside points inside.
        if (ub < 1 || vb < 1 || ub >= b.depth.Width() - 1 || vb >= b.depth.Height() - 1) continue;
        if (!IsValid(b.depth.At(ub, vb))) continue;
        const double diff = uvd.z() - b.depth.At(ub, vb);
        float nearest = b.depth.At(ub, vb);
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du)
            if (IsValid(b.depth.At(ub + du, vb + dv))) nearest = std::min(nearest, b.depth.At(ub + du, vb + dv));
        if (o.hidden.At(u, v) == 0) {
          ++visible;
          visible_ok += std::abs(diff) < 0.5;  // nearest-pixel sampling near edges: 0.5 m
        } else {
          ++hidden_inside;
          hidden_ok += uvd.z() - nearest > 0.1;  // something nearer stands in the way
        }
      }
    ASSERT_GT(visible, 100u);
    EXPECT_GT(static_cast<double>(visible_ok) / visible, 0.97);
    if (hidden_inside > 50) {
      EXPECT_GT(static_cast<double>(hidden_ok) / hidden_inside, 0.8);
    }
  }
}

TEST(SynthOptions, BadConfigurationsNameTheKey) {
  using nlohmann::json;
  EXPECT_INPUT_ERROR(SynthOptionsFromJson(json::parse(R"({"lidar": {"densty": 3}})"), "c.json"),
                     "c.json", "lidar.densty");
  EXPECT_INPUT_ERROR(SynthOptionsFromJson(json::parse(R"({"cameras": {"width": "wide"}})"), "c.json"),
                     "cameras.width", "integer");
  SynthOptions o;
  o.cameras.width = -4;
  EXPECT_INPUT_ERROR(o.Check(), "cameras.width");
  o = SynthOptions();
  o.cameras.base_to_height = 0.7;
  EXPECT_INPUT_ERROR(o.Check(), "cameras.base_to_height", "no overlap");
  o = SynthOptions();
  o.city.buildings = 400;
  EXPECT_INPUT_ERROR(GenerateCity(o), "city.buildings", "do not fit");
  // Round trip: every option survives ToJson -> FromJson.
  SynthOptions custom;
  custom.lidar.density = 7.5;
  custom.cameras.distortion.k1 = -0.1;
  const SynthOptions back = SynthOptionsFromJson(SynthOptionsToJson(custom), "x");
  EXPECT_EQ(SynthOptionsToJson(back), SynthOptionsToJson(custom));
}

}  // namespace
}  // namespace dimkit::sim

namespace dimkit::sim {
namespace {
// data-samples/default.json documents the defaults: it must stay equal to them.
TEST(SynthOptions, DefaultJsonSampleEqualsTheBuiltInDefaults) {
  const auto j = io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/default.json");
  EXPECT_EQ(j, SynthOptionsToJson(SynthOptions()));
}
}  // namespace
}  // namespace dimkit::sim
