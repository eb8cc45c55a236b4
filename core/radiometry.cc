#include "core/radiometry.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.h"

namespace dimkit {

void RadiometryOptions::Check() const {
  if (mode == RadiometryMode::kRange) {
    DIMKIT_REQUIRE(std::isfinite(min) && std::isfinite(max) && min < max,
                   "--radiometry range:MIN,MAX needs MIN < MAX, got ", min, ",", max);
  }
  DIMKIT_REQUIRE(band >= 0, "--band must be >= 1 (or 0 for the default), got ", band);
  DIMKIT_REQUIRE(low_percentile >= 0 && low_percentile < high_percentile && high_percentile <= 100,
                 "radiometry percentiles must satisfy 0 <= low < high <= 100, got ", low_percentile, ", ",
                 high_percentile);
  DIMKIT_REQUIRE(max_samples >= 1000, "radiometry: max_samples must be >= 1000, got ", max_samples);
}

RadiometryOptions ParseRadiometry(const std::string& text) {
  RadiometryOptions o;
  if (text == "auto") return o;
  if (text == "type") { o.mode = RadiometryMode::kType; return o; }
  const std::string prefix = "range:";
  if (text.compare(0, prefix.size(), prefix) == 0) {
    const std::string rest = text.substr(prefix.size());
    const size_t comma = rest.find(',');
    char* end_a = nullptr;
    char* end_b = nullptr;
    if (comma != std::string::npos) {
      const std::string a = rest.substr(0, comma), b = rest.substr(comma + 1);
      o.min = std::strtod(a.c_str(), &end_a);
      o.max = std::strtod(b.c_str(), &end_b);
      if (!a.empty() && !b.empty() && *end_a == 0 && *end_b == 0) {
        o.mode = RadiometryMode::kRange;
        o.Check();
        return o;
      }
    }
  }
  throw InputError(StrCat("--radiometry: expected auto, type or range:MIN,MAX, got '", text, "'"));
}

std::string RadiometryText(const RadiometryOptions& o) {
  switch (o.mode) {
    case RadiometryMode::kAuto: return "auto";
    case RadiometryMode::kType: return "type";
    case RadiometryMode::kRange: {
      std::ostringstream s;
      s.precision(10);
      s << "range:" << o.min << "," << o.max;
      return s.str();
    }
  }
  return "auto";
}

namespace {
// The q-th percentile (0-100) of v by nearest rank; v is reordered.
double Percentile(std::vector<float>& v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::floor(q / 100.0 * double(v.size() - 1) + 0.5)));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}
}  // namespace

GreyRange ChooseGreyRange(const RadiometryOptions& o, RadiometryFacts facts) {
  o.Check();
  auto& s = facts.samples;
  s.erase(std::remove_if(s.begin(), s.end(), [](float v) { return !std::isfinite(v); }), s.end());
  DIMKIT_REQUIRE(!s.empty(), facts.path, ": no valid pixel in the band read (all nodata): nothing to match");
  const auto [lo_it, hi_it] = std::minmax_element(s.begin(), s.end());
  DIMKIT_REQUIRE(*lo_it < *hi_it, facts.path, ": the band read is constant (", *lo_it,
                 " everywhere): nothing to match");
  GreyRange r;
  r.band = o.band;
  if (o.mode == RadiometryMode::kRange) {
    r.min = o.min; r.max = o.max; r.source = "given";
    return r;
  }
  if (o.mode == RadiometryMode::kType || facts.type == "Byte") {
    r.min = 0;
    r.max = facts.type == "UInt16" ? 65535 : 255;
    r.source = facts.type == "Byte" ? "8-bit" : "type " + facts.type;
    return r;
  }
  if (facts.nbits && *facts.nbits >= 2 && *facts.nbits <= 31 && !(facts.type == "Float32" || facts.type == "Float64")) {
    r.min = 0;
    r.max = std::ldexp(1.0, *facts.nbits) - 1;
    r.source = StrCat("NBITS=", *facts.nbits);
    return r;
  }
  r.min = Percentile(s, o.low_percentile);
  r.max = Percentile(s, o.high_percentile);
  if (!(r.min < r.max)) {
    // More than (high - low) % of the pixels share one value (a mostly flat band with a few
    // details): fall back to the full span of the valid pixels, which is known to be non-empty.
    r.min = *std::min_element(s.begin(), s.end());
    r.max = *std::max_element(s.begin(), s.end());
    r.source = "min/max (percentiles coincide)";
    return r;
  }
  std::ostringstream src;
  src << "percentiles " << o.low_percentile << "/" << o.high_percentile;
  r.source = src.str();
  return r;
}

void ApplyGreyRange(const GreyRange& range, RasterF* grey) {
  if (range.IsIdentity()) return;
  const double scale = 255.0 / (range.max - range.min), offset = range.min;
  for (float& v : grey->Vector()) v = static_cast<float>((v - offset) * scale);
}

Image8 ToImage8(const RasterF& grey) {
  Image8 out(grey.Width(), grey.Height());
  for (size_t i = 0; i < grey.Size(); ++i) {
    const float v = grey.Data()[i];
    out.Data()[i] = std::isfinite(v) ? static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)) : 0;
  }
  return out;
}

}  // namespace dimkit
