// Exact ray casting against a city of convex primitives.
//
// Every object (terrain slab, building block, gabled or hipped roof volume, roof superstructure,
// car, tree blob) is a convex polyhedron given as half-spaces n . x <= d, so a ray hit is computed
// in closed form (slab clipping): the depth truth is exact, not a rasterised approximation.
// A uniform grid over XY holds the primitives whose footprint touches each cell; rays walk it
// with a 2-D DDA and stop as soon as the closest hit lies before the next cell.
// Coordinates are *local* metres (world minus the scene origin) to keep full double precision.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace dimkit::sim {

enum class Material : uint8_t {
  kGround = 0,
  kRoad,
  kRoof,
  kRoofPlain,   // deliberately textureless roofs
  kFacade,      // assigned to the non-roof faces of buildings at shading time
  kSuperstructure,
  kTree,
  kCar,
};

// LAS classification of what a primitive is (ASPRS codes).
enum class ObjectClass : uint8_t { kGround = 2, kVegetation = 5, kBuilding = 6, kCar = 1 };

struct HalfSpace {
  Eigen::Vector3d n;  // outward unit normal
  double d;           // n . x <= d inside
};

struct Primitive {
  std::vector<HalfSpace> planes;
  Eigen::Vector3d box_min, box_max;  // axis-aligned bounds
  Material material = Material::kGround;
  ObjectClass object_class = ObjectClass::kGround;
  uint32_t object_id = 0;        // building / tree / car index (texture and GCP bookkeeping)
  bool semi_transparent = false; // trees: Lidar pulses may pass through

  // Builds bounds from the planes by clipping a large box (used after the planes are set).
  void ComputeBounds(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  bool Contains(const Eigen::Vector3d& p, double eps = 1e-9) const;
};

struct Hit {
  double t = 0;              // along the (unit) ray direction, metres
  int primitive = -1;        // index, -1 = no hit
  Eigen::Vector3d normal{0, 0, 1};
  Eigen::Vector3d point{0, 0, 0};
  bool valid() const { return primitive >= 0; }
};

class CityGeometry {
 public:
  // Cell size of the acceleration grid in metres.
  explicit CityGeometry(double cell = 4.0) : cell_(cell) {}

  int Add(Primitive p);
  // Builds the grid; call after the last Add.
  void Finalize();

  // Closest hit with t in (t_min, t_max]. `skip_transparent_mask` lets the Lidar pass through
  // chosen semi-transparent primitives: a primitive p is ignored when skip(p) returns true.
  template <typename Skip>
  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max,
           Skip&& skip) const;
  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min = 1e-6,
           double t_max = 1e30) const {
    return Cast(origin, dir, t_min, t_max, [](int) { return false; });
  }
  // True when anything lies on the segment (t_min, t_max) (shadow rays).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                double t_max) const;

  const std::vector<Primitive>& Primitives() const { return primitives_; }
  const Eigen::Vector3d& Min() const { return min_; }
  const Eigen::Vector3d& Max() const { return max_; }

  // Intersection of one ray with one primitive (closed form). Returns false on a miss.
  static bool Intersect(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                        double t_min, double t_max, double* t, Eigen::Vector3d* normal);

 private:
  double cell_;
  std::vector<Primitive> primitives_;
  Eigen::Vector3d min_{0, 0, 0}, max_{0, 0, 0};
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR layout: cells -> primitive indices
  std::vector<uint32_t> cell_items_;
};

}  // namespace dimkit::sim

#include "sim/geometry_inl.h"
