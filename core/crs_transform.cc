#include "core/crs_transform.h"

#include <cpl_error.h>
#include <ogr_spatialref.h>

namespace dimkit {

void OgrTransformDeleter::operator()(OGRCoordinateTransformation* t) const {
  OGRCoordinateTransformation::DestroyCT(t);
}

namespace {

// OGR's reader `read` on `text`, quietly, with the axes in GIS order either way.
template <typename Read>
bool Quietly(const std::string& text, OGRSpatialReference* crs, Read read) {
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = !text.empty() && read(text.c_str()) == OGRERR_NONE;
  CPLPopErrorHandler();
  crs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return ok;
}

}  // namespace

bool ReadCrs(const std::string& text, OGRSpatialReference* crs) {
  return Quietly(text, crs, [crs](const char* t) { return crs->SetFromUserInput(t); });
}

bool ReadCrsWkt(const std::string& wkt, OGRSpatialReference* crs) {
  return Quietly(wkt, crs, [crs](const char* t) { return crs->importFromWkt(t); });
}

OgrTransform ExactTransform(const OGRSpatialReference& from, const OGRSpatialReference& to) {
  OGRCoordinateTransformationOptions options;
  options.SetBallparkAllowed(false);
  CPLPushErrorHandler(CPLQuietErrorHandler);
  OgrTransform t(OGRCreateCoordinateTransformation(&from, &to, options));
  CPLPopErrorHandler();
  return t;
}

}  // namespace dimkit
