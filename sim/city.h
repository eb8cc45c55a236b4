// A procedural city (urban blocks on gently sloped terrain) as exact convex geometry, plus the
// bookkeeping the rest of the generator needs: road layout for textures, road-marking and roof
// corners for GCPs. Local frame: x in [0, width], y in [0, depth], z = world height.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sim/geometry.h"
#include "sim/random.h"
#include "sim/synth_options.h"

namespace dimkit::sim {

struct Interval {
  double lo, hi;
};

struct CityModel {
  CityGeometry geometry;
  double width = 0, depth = 0;
  // Terrain z = a x + b y + c (local metres).
  double terrain_a = 0, terrain_b = 0, terrain_c = 0;
  // The street grid is axis-aligned in the "grid frame": g = Rot(-rotation) (p - centre).
  double rotation = 0;
  Eigen::Vector2d centre{0, 0};
  std::vector<Interval> streets_x, streets_y;  // grid-frame street bands (gx in, gy in)
  // Road-marking rectangles in the grid frame (min corner, max corner).
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> markings;
  // GCP candidates, local coordinates: exact 3-D corners of flat roofs and of road markings.
  std::vector<Eigen::Vector3d> roof_corners, marking_corners;
  // Painted survey targets (0.8 m checkerboards) on free ground: local centres. Their centre is
  // where the four quadrants meet, an exact and identifiable point.
  std::vector<Eigen::Vector3d> targets;
  int buildings = 0, trees = 0, cars = 0, lots = 0;

  double TerrainHeight(double x, double y) const { return terrain_a * x + terrain_b * y + terrain_c; }
  Eigen::Vector2d ToGrid(const Eigen::Vector2d& p) const;
  Eigen::Vector2d FromGrid(const Eigen::Vector2d& g) const;
  bool IsRoad(const Eigen::Vector2d& grid) const;
  bool IsMarking(const Eigen::Vector2d& grid) const;
  // Albedo of a target at local (x, y), or -1 when no target is there.
  double TargetAlbedo(const Eigen::Vector2d& local) const;
};

// Throws InputError("city.buildings: ...") when the requested buildings do not fit.
CityModel GenerateCity(const SynthOptions& options);

// Paints up to `wanted` survey targets on bare terrain inside [lo, hi] (local x, y), at least
// 3 m apart. Called once the camera block is known, so that the targets lie where it looks.
void PlaceTargets(CityModel* city, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                  int wanted, uint64_t seed);

}  // namespace dimkit::sim
