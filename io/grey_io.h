// Images as grey on the 0-255 scale, under the radiometry rule of core/radiometry.h.
//
// GreyImages is the one place a command reads images for matching: it chooses each image's
// range once (from the whole image, so tiles and the homography prior see the same grey as the
// sweep) and serves every read through it. Its Json() is what sidecars record.
#pragma once

#include <map>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "core/radiometry.h"
#include "core/raster.h"

namespace dimkit::io {

// The facts of `path` (type and NBITS of the band read, a decimated sample of its valid pixels)
// and the range `options` chooses from them. InputError for a band the file lacks, a constant
// or all-nodata band, and files GDAL cannot read.
GreyRange ReadGreyRange(const std::string& path, const RadiometryOptions& options);

// The grey of `path` mapped by `range` (band or RGB luminance as range.band says); nodata (the
// band's declared nodata, NaN, infinities) -> 0, and, when `valid` is given, 0 there and 1
// elsewhere: a matcher's output is invalid where its reference had no data, not a match of the
// grey 0 plateau. The window form reads only [x0, x0 + width) x [y0, y0 + height).
RasterF ReadGrey(const std::string& path, const GreyRange& range, Mask* valid = nullptr);
RasterF ReadGrey(const std::string& path, const GreyRange& range, int x0, int y0, int width, int height,
                 Mask* valid = nullptr);

nlohmann::json GreyRangeJson(const GreyRange& range);

class GreyImages {
 public:
  explicit GreyImages(RadiometryOptions options = {});
  const RadiometryOptions& options() const { return options_; }
  // The range of `path`, chosen on first use; `label` (an image id) names it in Json().
  GreyRange Range(const std::string& path, const std::string& label = "");
  RasterF Read(const std::string& path, const std::string& label = "", Mask* valid = nullptr);
  RasterF Read(const std::string& path, int x0, int y0, int width, int height, const std::string& label = "",
               Mask* valid = nullptr);
  Image8 Read8(const std::string& path, const std::string& label = "");
  // {"rule": "auto", "band": 0, "images": {label or path: {min, max, band, source}}}.
  nlohmann::json Json() const;

 private:
  RadiometryOptions options_;
  mutable std::mutex mutex_;
  std::map<std::string, GreyRange> ranges_;     // by path
  std::map<std::string, std::string> labels_;   // path -> label
};

}  // namespace dimkit::io
