// RpcCoefficients <-> GDAL's GDALRPCInfoV2, in one place (io/ reads RPC metadata from rasters
// with GDAL, core/ hands the coefficients to GDAL's transformer). Includes gdal.h: not a header
// for modules that should not see GDAL.
#pragma once

#include <gdal.h>

#include "core/camera.h"

namespace dimkit {

GDALRPCInfoV2 RpcToGdal(const RpcCoefficients& c);
RpcCoefficients RpcFromGdal(const GDALRPCInfoV2& info);

}  // namespace dimkit
