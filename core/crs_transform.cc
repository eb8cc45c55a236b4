#include "core/crs_transform.h"

#include <cpl_error.h>
#include <ogr_spatialref.h>

namespace dimkit {

void OgrTransformDeleter::operator()(OGRCoordinateTransformation* t) const {
  OGRCoordinateTransformation::DestroyCT(t);
}

bool ReadCrs(const std::string& text, OGRSpatialReference* crs) {
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = !text.empty() && crs->SetFromUserInput(text.c_str()) == OGRERR_NONE;
  CPLPopErrorHandler();
  crs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return ok;
}

bool ReadCrsWkt(const std::string& wkt, OGRSpatialReference* crs) {
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const bool ok = !wkt.empty() && crs->importFromWkt(wkt.c_str()) == OGRERR_NONE;
  CPLPopErrorHandler();
  crs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return ok;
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
