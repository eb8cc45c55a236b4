// GDAL datasets as io/ opens them (internal to io/: includes gdal_priv.h): one opener with
// dimkit's messages for every raster reader.
#pragma once

#include <memory>
#include <string>

#include <gdal_priv.h>

namespace dimkit::io {

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

// Read-only, quiet; InputError naming the path when it is missing, unreadable or has no band.
DatasetPtr OpenRaster(const std::string& path);

// PFM is dimkit's own reader, chosen by extension.
bool IsPfm(const std::string& path);

}  // namespace dimkit::io
