// Terrain heights from a DEM, as the algorithm modules see them: the ellipsoidal height of the
// ground under a world point of the scene. io/ implements it on a raster (SRTM-like, with a
// geoid grid when its heights are above a geoid); matching/ takes a height range from it and
// gt/ a height prior for RPC tie points.
#pragma once

#include <optional>
#include <string>

namespace dimkit {

class Terrain {
 public:
  virtual ~Terrain() = default;
  // Ellipsoidal height (WGS84, metres) under world (x, y) of the scene CRS; nullopt outside the
  // DEM or on its nodata.
  virtual std::optional<double> HeightAt(double x, double y) const = 0;
  // What it is, for sidecars and messages ("dem N44E005.hgt + geoid egm96_15.gtx").
  virtual std::string Describe() const = 0;
  // The DEM's file, named in errors ("... does not cover the image").
  virtual std::string Path() const = 0;
};

}  // namespace dimkit
