// Radiometry: the grey range of an image and its linear map onto the 0-255 scale that every
// matcher threshold (min-std, the edge-aware P2's gamma, SIFT's contrast threshold) and every
// learned network's training range assume.
//
// One rule, chosen once per image from the facts of its file and shared by every consumer:
//   auto   8-bit: 0..255 (unchanged). Otherwise the NBITS the file declares (TIFF / GDAL
//          IMAGE_STRUCTURE): 0..2^n - 1; without it, robust percentiles (0.1 / 99.9 % by
//          default) of the valid pixels. A 12-bit product in UInt16 that fills 276..1263 so
//          becomes a full-contrast 0..255 image instead of 1..5 grey levels.
//   type   by the data type alone (UInt16: 0..65535, anything else 0..255): dimkit before 0.9.
//   range  MIN,MAX given by the user.
// The map is linear and stays in float (no re-quantisation): v' = (v - min) * 255 / (max - min);
// values outside the range map outside 0..255 (a percentile stretch saturates nothing).
// Nodata pixels never enter the statistics; readers give them 0.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/raster.h"

namespace dimkit {

enum class RadiometryMode { kAuto, kType, kRange };

struct RadiometryOptions {
  RadiometryMode mode = RadiometryMode::kAuto;
  double min = 0, max = 0;          // kRange only
  // Band read as grey (1-based); 0 = the default: the band labelled panchromatic if any, the
  // luminance 0.299 R + 0.587 G + 0.114 B of bands labelled red, green, blue, else band 1.
  int band = 0;
  double low_percentile = 0.1;      // auto without NBITS: the range's ends, percent of the valid
  double high_percentile = 99.9;    // pixels
  int max_samples = 1 << 20;        // auto: larger images are read decimated to about this many
  void Check() const;
};

// "auto", "type" or "range:MIN,MAX" (the --radiometry flag); InputError naming the text.
RadiometryOptions ParseRadiometry(const std::string& text);
std::string RadiometryText(const RadiometryOptions& options);

// What a file says about its pixels, for ChooseGreyRange.
struct RadiometryFacts {
  std::string path;                 // for messages
  std::string type;                 // GDAL data type name of the band read ("Byte", "UInt16", ...)
  std::optional<int> nbits;         // declared significant bits
  std::vector<float> samples;       // valid pixel values (nodata removed), possibly decimated;
                                    // needed by auto unless 8-bit or NBITS, and for the checks
};

// The range chosen for one image, and why (written to every sidecar).
struct GreyRange {
  double min = 0, max = 255;
  int band = 1;                     // the band read; 0 = RGB luminance
  std::string source;               // "8-bit", "NBITS=12", "percentiles 0.1/99.9", "type UInt16", "given"
  bool IsIdentity() const { return min == 0 && max == 255; }
  float Map(float v) const { return static_cast<float>((v - min) * (255.0 / (max - min))); }
};

// Applies the rule above. InputError naming facts.path when the valid pixels are constant or
// absent (nothing to match), or when a given range is empty.
GreyRange ChooseGreyRange(const RadiometryOptions& options, RadiometryFacts facts);

// v -> Map(v) over the raster, NaN kept.
void ApplyGreyRange(const GreyRange& range, RasterF* grey);

// Rounded and clamped to 0..255 (SIFT and the other 8-bit consumers); NaN -> 0.
Image8 ToImage8(const RasterF& grey);

}  // namespace dimkit
