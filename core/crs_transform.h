// The one way dimkit asks PROJ (through OGR) for a CRS and a transformation between two:
// exact transformations only. A ballpark step (what PROJ falls back to when a geoid or datum
// grid is missing) would shift heights or positions by metres to tens of metres without a
// word, so it is refused and the caller says which CRSs and why (docs/architecture.md).
// Used by the RPC camera, the DSM and DEM readers, Metashape's geocentric chunks and the
// synthetic pushbroom sensor.
#pragma once

#include <memory>
#include <string>

class OGRSpatialReference;
class OGRCoordinateTransformation;

namespace dimkit {

struct OgrTransformDeleter {
  void operator()(OGRCoordinateTransformation* t) const;
};
using OgrTransform = std::unique_ptr<OGRCoordinateTransformation, OgrTransformDeleter>;

// Reads a CRS as a user writes it (EPSG:2154, WKT, a PROJ string) into *crs, axes in GIS order
// (x east or longitude, y north or latitude). False, quietly, when PROJ cannot read it: the
// caller names the field.
bool ReadCrs(const std::string& text, OGRSpatialReference* crs);
// The same from WKT (what rasters and LAS files carry).
bool ReadCrsWkt(const std::string& wkt, OGRSpatialReference* crs);

// An exact transformation from `from` to `to`; nullptr when PROJ has none without a ballpark
// step. Quiet: the caller reports the failure with its own context.
OgrTransform ExactTransform(const OGRSpatialReference& from, const OGRSpatialReference& to);

}  // namespace dimkit
