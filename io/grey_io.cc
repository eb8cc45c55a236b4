#include "io/grey_io.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include <cpl_error.h>
#include <gdal_priv.h>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/gdal_dataset.h"
#include "io/raster_io.h"

namespace dimkit::io {
namespace {

// The bands that make the grey: {b} for one band, {r, g, b} for luminance.
std::vector<int> GreyBands(GDALDataset* d, int requested, const std::string& path) {
  const int n = d->GetRasterCount();
  if (requested > 0) {
    DIMKIT_REQUIRE(requested <= n, path, ": --band ", requested, " requested, the image has ", n, " band(s)");
    return {requested};
  }
  int red = 0, green = 0, blue = 0, pan = 0;
  for (int b = 1; b <= n; ++b) {
    switch (d->GetRasterBand(b)->GetColorInterpretation()) {
      case GCI_RedBand: if (!red) red = b; break;
      case GCI_GreenBand: if (!green) green = b; break;
      case GCI_BlueBand: if (!blue) blue = b; break;
      default: break;
    }
  }
  // GDAL 3.6 has no panchromatic colour interpretation (3.10 adds one): products name the band.
  for (int b = 1; b <= n && !pan; ++b) {
    std::string name = d->GetRasterBand(b)->GetDescription();
    for (char& ch : name) ch = char(std::tolower(static_cast<unsigned char>(ch)));
    if (name == "p" || name == "pan" || name.find("panchromatic") != std::string::npos) pan = b;
  }
  if (pan) return {pan};
  if (red && green && blue) return {red, green, blue};
  // Unlabelled three-band 8-bit files are RGB in practice (JPEG, PNG written without
  // photometric tags); multispectral products (B, G, R, NIR in UInt16) take their first band.
  if (n >= 3 && d->GetRasterBand(1)->GetRasterDataType() == GDT_Byte) return {1, 2, 3};
  return {1};
}

// Reads `bands` of window (x0, y0, w, h) into a buffer of bw x bh (GDAL decimates by nearest
// neighbour when smaller) as grey; nodata (of any band read) -> NaN; palettes through the palette.
RasterF ReadBands(GDALDataset* d, const std::vector<int>& bands, const std::string& path, int x0, int y0, int w,
                  int h, int bw, int bh) {
  DIMKIT_REQUIRE(x0 >= 0 && y0 >= 0 && w > 0 && h > 0 && x0 + w <= d->GetRasterXSize() && y0 + h <= d->GetRasterYSize(),
                 path, ": window ", x0, ",", y0, ",", w, ",", h, " is not inside the ", d->GetRasterXSize(), " x ",
                 d->GetRasterYSize(), " raster");
  static constexpr float kW[3] = {0.299f, 0.587f, 0.114f};
  RasterF out(bw, bh);
  // One band (the common case) is read straight into the output: no second buffer to fault in.
  std::vector<float> own;
  if (bands.size() > 1) own.resize(size_t(bw) * bh);
  for (size_t k = 0; k < bands.size(); ++k) {
    float* const buf = bands.size() == 1 ? out.Data() : own.data();
    const size_t n = size_t(bw) * bh;
    GDALRasterBand* band = d->GetRasterBand(bands[k]);
    GDALColorTable* palette = band->GetColorTable();
    if (palette != nullptr && band->GetColorInterpretation() == GCI_PaletteIndex) {
      std::vector<int32_t> idx(n);
      if (band->RasterIO(GF_Read, x0, y0, w, h, idx.data(), bw, bh, GDT_Int32, 0, 0) != CE_None)
        throw InputError(StrCat(path, ": read failed (GDAL: ", CPLGetLastErrorMsg(), ")"));
      for (size_t i = 0; i < idx.size(); ++i) {
        const GDALColorEntry* e = idx[i] >= 0 && idx[i] < palette->GetColorEntryCount() ? palette->GetColorEntry(idx[i]) : nullptr;
        buf[i] = e ? float(std::lround(0.299 * e->c1 + 0.587 * e->c2 + 0.114 * e->c3)) : NAN;
      }
    } else {
      if (band->RasterIO(GF_Read, x0, y0, w, h, buf, bw, bh, GDT_Float32, 0, 0) != CE_None)
        throw InputError(StrCat(path, ": read failed (GDAL: ", CPLGetLastErrorMsg(), ")"));
      int has = 0;
      const double nd = band->GetNoDataValue(&has);
      if (has && !std::isnan(nd))
        for (size_t i = 0; i < n; ++i)
          if (buf[i] == float(nd)) buf[i] = NAN;
    }
    if (bands.size() == 1) break;
    for (size_t i = 0; i < n; ++i) out.Data()[i] = k == 0 ? kW[k] * buf[i] : out.Data()[i] + kW[k] * buf[i];
  }
  return out;
}

}  // namespace

GreyRange ReadGreyRange(const std::string& path, const RadiometryOptions& options) {
  options.Check();
  RadiometryFacts facts;
  facts.path = path;
  if (IsPfm(path)) {
    DIMKIT_REQUIRE(options.band <= 1, path, ": --band ", options.band, " requested, a PFM image has one");
    facts.type = "Float32";
    facts.samples = ReadPfm(path).Vector();
    GreyRange r = ChooseGreyRange(options, std::move(facts));
    r.band = 1;
    return r;
  }
  DatasetPtr d = OpenRaster(path);
  const std::vector<int> bands = GreyBands(d.get(), options.band, path);
  GDALRasterBand* first = d->GetRasterBand(bands[0]);
  facts.type = first->GetColorTable() && first->GetColorInterpretation() == GCI_PaletteIndex
                   ? "Byte" : GDALGetDataTypeName(first->GetRasterDataType());
  if (const char* nbits = first->GetMetadataItem("NBITS", "IMAGE_STRUCTURE")) {
    const int n = std::atoi(nbits);
    if (n > 0) facts.nbits = n;
  }
  const int w = d->GetRasterXSize(), h = d->GetRasterYSize();
  // Decimate so that about max_samples pixels are read: a percentile of a million pixels is as
  // good as one of a billion, and reading a 40k x 40k product whole would take minutes.
  const double step = std::max(1.0, std::sqrt(double(w) * h / options.max_samples));
  const int bw = std::max(1, int(w / step)), bh = std::max(1, int(h / step));
  facts.samples = ReadBands(d.get(), bands, path, 0, 0, w, h, bw, bh).Vector();
  GreyRange r = ChooseGreyRange(options, std::move(facts));
  r.band = bands.size() == 1 ? bands[0] : 0;
  return r;
}

RasterF ReadGrey(const std::string& path, const GreyRange& range, int x0, int y0, int width, int height,
                 Mask* valid) {
  RasterF grey;
  if (IsPfm(path)) {
    const RasterF whole = ReadPfm(path);
    if (width < 0) {
      grey = whole;
    } else {
      DIMKIT_REQUIRE(x0 >= 0 && y0 >= 0 && width > 0 && height > 0 && x0 + width <= whole.Width() &&
                         y0 + height <= whole.Height(),
                     path, ": window outside the image");
      grey = RasterF(width, height);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) grey.At(x, y) = whole.At(x0 + x, y0 + y);
    }
  } else {
    DatasetPtr d = OpenRaster(path);
    const std::vector<int> bands = GreyBands(d.get(), range.band, path);
    if (width < 0) { x0 = 0; y0 = 0; width = d->GetRasterXSize(); height = d->GetRasterYSize(); }
    grey = ReadBands(d.get(), bands, path, x0, y0, width, height, width, height);
  }
  // The map and nodata -> 0 in one pass over the pixels.
  const bool identity = range.IsIdentity();
  const float scale = float(255.0 / (range.max - range.min)), offset = float(range.min);
  if (valid) *valid = Mask(grey.Width(), grey.Height());
  for (size_t i = 0; i < grey.Size(); ++i) {
    float& v = grey.Data()[i];
    const bool ok = std::isfinite(v);
    if (valid) valid->Data()[i] = ok ? 1 : 0;
    v = !ok ? 0.f : identity ? v : (v - offset) * scale;
  }
  return grey;
}

RasterF ReadGrey(const std::string& path, const GreyRange& range, Mask* valid) {
  return ReadGrey(path, range, 0, 0, -1, -1, valid);
}

nlohmann::json GreyRangeJson(const GreyRange& r) {
  return {{"min", r.min}, {"max", r.max}, {"band", r.band == 0 ? nlohmann::json("rgb luminance") : nlohmann::json(r.band)},
          {"source", r.source}};
}

GreyImages::GreyImages(RadiometryOptions options) : options_(options) { options_.Check(); }

GreyRange GreyImages::Range(const std::string& path, const std::string& label) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!label.empty()) labels_[path] = label;
    auto it = ranges_.find(path);
    if (it != ranges_.end()) return it->second;
  }
  const GreyRange r = ReadGreyRange(path, options_);
  std::lock_guard<std::mutex> lock(mutex_);
  return ranges_.emplace(path, r).first->second;
}

RasterF GreyImages::Read(const std::string& path, const std::string& label, Mask* valid) {
  return ReadGrey(path, Range(path, label), valid);
}

RasterF GreyImages::Read(const std::string& path, int x0, int y0, int width, int height, const std::string& label,
                         Mask* valid) {
  return ReadGrey(path, Range(path, label), x0, y0, width, height, valid);
}

Image8 GreyImages::Read8(const std::string& path, const std::string& label) { return ToImage8(Read(path, label)); }

nlohmann::json GreyImages::Json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json images = nlohmann::json::object();
  for (const auto& [path, r] : ranges_) {
    auto it = labels_.find(path);
    images[it != labels_.end() ? it->second : path] = GreyRangeJson(r);
  }
  return {{"rule", RadiometryText(options_)}, {"band", options_.band}, {"images", images}};
}

}  // namespace dimkit::io
