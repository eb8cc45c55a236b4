#include "sim/true_dsm.h"

#include <tbb/parallel_for.h>

#include "sim/city.h"
#include "sim/synthetic_scene.h"

namespace dimkit::sim {

RasterF TrueDsm(const SynthOptions& options, const MapGrid& grid) {
  const CityModel city = GenerateCity(options);
  const Eigen::Vector3d origin = Origin(options);
  RasterF out(grid.width, grid.height, kInvalidDepth);
  const double top = city.geometry.Max().z() + 100;
  tbb::parallel_for(0, grid.height, [&](int j) {
    for (int i = 0; i < grid.width; ++i) {
      const Eigen::Vector3d o(grid.CentreX(i) - origin.x(), grid.CentreY(j) - origin.y(), top);
      const Hit h = city.geometry.Cast(o, {0, 0, -1});
      if (h.valid()) out.At(i, j) = static_cast<float>(top - h.t + origin.z());
    }
  });
  out.SetGeo(grid.Geo());
  return out;
}

MapGrid CityGrid(const SynthOptions& options, double resolution) {
  const CityModel city = GenerateCity(options);
  const Eigen::Vector3d origin = Origin(options);
  return MapGrid::FromBounds(origin.x(), origin.y(), origin.x() + city.width, origin.y() + city.depth, resolution, "");
}

}  // namespace dimkit::sim
