#include "io/grey_io.h"

#include <cmath>
#include <filesystem>
#include <vector>

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include "io/raster_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

// A GeoTIFF of `type` with `bands` bands; value(x, y, band) fills it.
template <typename F>
void WriteTiff(const std::string& path, int w, int h, int bands, GDALDataType type, F value,
               std::vector<const char*> options = {}, std::optional<double> nodata = {},
               std::vector<std::string> descriptions = {}) {
  EnsureGdal();
  options.push_back(nullptr);
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* d = drv->Create(path.c_str(), w, h, bands, type, const_cast<char**>(options.data()));
  ASSERT_NE(d, nullptr);
  for (int b = 1; b <= bands; ++b) {
    std::vector<double> buf(size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) buf[size_t(y) * w + x] = value(x, y, b);
    ASSERT_EQ(d->GetRasterBand(b)->RasterIO(GF_Write, 0, 0, w, h, buf.data(), w, h, GDT_Float64, 0, 0), CE_None);
    if (nodata) d->GetRasterBand(b)->SetNoDataValue(*nodata);
    if (size_t(b) <= descriptions.size()) d->GetRasterBand(b)->SetDescription(descriptions[size_t(b) - 1].c_str());
  }
  GDALClose(d);
}

double Texture(int x, int y) { return 0.5 + 0.5 * std::sin(0.37 * x + 0.11 * y * y); }

TEST(GreyIo, EightBitImagesReadAsTheyAre) {
  testing::ScratchDir dir;
  WriteTiff(dir.Path("a.tif"), 20, 10, 1, GDT_Byte, [](int x, int y, int) { return 10 + x + 3 * y; });
  GreyImages g;
  const RasterF r = g.Read(dir.Path("a.tif"), "a");
  EXPECT_FLOAT_EQ(r.At(5, 2), 21);
  EXPECT_EQ(g.Json()["images"]["a"]["source"], "8-bit");
  EXPECT_EQ(g.Json()["rule"], "auto");
}

TEST(GreyIo, RgbIsReadAsLuminance) {
  testing::ScratchDir dir;
  std::vector<uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 10, 10};
  WriteRgbPng(dir.Path("c.png"), 4, 1, rgb.data());
  // A 4x1 image: the constant check needs variation, which the four colours give.
  const Image8 g = GreyImages().Read8(dir.Path("c.png"));
  EXPECT_EQ(g.At(0, 0), 76);   // 0.299 * 255
  EXPECT_EQ(g.At(1, 0), 150);  // 0.587 * 255
  EXPECT_EQ(g.At(2, 0), 29);   // 0.114 * 255
  EXPECT_EQ(g.At(3, 0), 10);
}

TEST(GreyIo, TwelveBitInUInt16IsStretchedFromTheData) {
  testing::ScratchDir dir;
  // A real 12-bit product's range: 276..1263 in UInt16, no NBITS tag.
  auto dn = [](int x, int y, int) { return std::round(276 + 987 * Texture(x, y)); };
  WriteTiff(dir.Path("p.tif"), 200, 150, 1, GDT_UInt16, dn);
  GreyImages g;
  const GreyRange r = g.Range(dir.Path("p.tif"));
  EXPECT_NEAR(r.min, 276, 3);
  EXPECT_NEAR(r.max, 1263, 3);
  const RasterF grey = g.Read(dir.Path("p.tif"));
  double lo = 1e9, hi = -1e9;
  for (float v : grey.Vector()) { lo = std::min<double>(lo, v); hi = std::max<double>(hi, v); }
  EXPECT_LT(lo, 2);
  EXPECT_GT(hi, 253);
  // The old rule, by type, squeezes the same data into a few grey levels.
  GreyImages old(ParseRadiometry("type"));
  const RasterF dark = old.Read(dir.Path("p.tif"));
  EXPECT_NEAR(dark.At(0, 0), dn(0, 0, 1) * 255.0 / 65535, 1e-4);
  // NBITS, when declared, decides.
  WriteTiff(dir.Path("n.tif"), 200, 150, 1, GDT_UInt16, dn, {"NBITS=12"});
  const GreyRange n = g.Range(dir.Path("n.tif"));
  EXPECT_EQ(n.max, 4095);
  EXPECT_EQ(n.source, "NBITS=12");
}

TEST(GreyIo, SixteenBitAndFloatAndElevenBit) {
  testing::ScratchDir dir;
  for (auto [name, type, scale] : {std::tuple{"u16.tif", GDT_UInt16, 60000.0}, std::tuple{"f32.tif", GDT_Float32, 0.4},
                                   std::tuple{"u11.tif", GDT_UInt16, 2047.0}}) {
    const double k = scale;  // clang 14 cannot capture a structured binding
    WriteTiff(dir.Path(name), 64, 64, 1, type, [k](int x, int y, int) { return k * Texture(x, y); });
    const GreyRange r = GreyImages().Range(dir.Path(name));
    EXPECT_NEAR(r.max, scale, scale * 0.02) << name;
    EXPECT_NEAR(r.min, 0, scale * 0.02) << name;
  }
}

TEST(GreyIo, NodataStaysOutOfTheRangeAndReadsAsZero) {
  testing::ScratchDir dir;
  WriteTiff(dir.Path("z.tif"), 100, 100, 1, GDT_UInt16,
            [](int x, int y, int) { return x < 30 ? 0.0 : 2000 + 1000 * Texture(x, y); }, {}, 0.0);
  GreyImages g;
  const GreyRange r = g.Range(dir.Path("z.tif"));
  EXPECT_GT(r.min, 1900);
  const RasterF grey = g.Read(dir.Path("z.tif"));
  EXPECT_EQ(grey.At(0, 0), 0);
}

TEST(GreyIo, WindowReadEqualsTheWholeCropped) {
  testing::ScratchDir dir;
  WriteTiff(dir.Path("w.tif"), 90, 70, 1, GDT_UInt16, [](int x, int y, int) { return 500 + 3000 * Texture(x, y); });
  GreyImages g;
  const RasterF whole = g.Read(dir.Path("w.tif"));
  const RasterF part = g.Read(dir.Path("w.tif"), 10, 20, 30, 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 30; ++x) ASSERT_EQ(part.At(x, y), whole.At(x + 10, y + 20));
}

TEST(GreyIo, BandSelection) {
  testing::ScratchDir dir;
  // Four UInt16 bands (B, G, R, NIR unlabelled): the default is band 1; --band picks another.
  WriteTiff(dir.Path("ms.tif"), 32, 32, 4, GDT_UInt16, [](int x, int y, int b) { return 100 * b + 50 * Texture(x, y); });
  EXPECT_EQ(GreyImages().Range(dir.Path("ms.tif")).band, 1);
  RadiometryOptions o;
  o.band = 3;
  const GreyRange r = GreyImages(o).Range(dir.Path("ms.tif"));
  EXPECT_EQ(r.band, 3);
  EXPECT_GT(r.min, 290);
  o.band = 5;
  EXPECT_INPUT_ERROR(GreyImages(o).Range(dir.Path("ms.tif")), "ms.tif", "--band 5", "4 band");
  // A band named panchromatic is the default.
  WriteTiff(dir.Path("pan.tif"), 32, 32, 2, GDT_UInt16, [](int x, int y, int b) { return 100 * b + 50 * Texture(x, y); },
            {}, {}, {"NIR", "Panchromatic"});
  EXPECT_EQ(GreyImages().Range(dir.Path("pan.tif")).band, 2);
}

TEST(GreyIo, ConstantOrEmptyBandsAreRefused) {
  testing::ScratchDir dir;
  WriteTiff(dir.Path("c.tif"), 16, 16, 1, GDT_UInt16, [](int, int, int) { return 700; });
  EXPECT_INPUT_ERROR(GreyImages().Range(dir.Path("c.tif")), "c.tif", "constant");
  WriteTiff(dir.Path("nd.tif"), 16, 16, 1, GDT_UInt16, [](int, int, int) { return 0; }, {}, 0.0);
  EXPECT_INPUT_ERROR(GreyImages().Range(dir.Path("nd.tif")), "nd.tif", "nodata");
  EXPECT_INPUT_ERROR(GreyImages().Range(dir.Path("none.tif")), "none.tif", "no such file");
}

TEST(GreyIo, LargeImagesAreSampledDecimated) {
  testing::ScratchDir dir;
  WriteTiff(dir.Path("big.tif"), 1500, 1000, 1, GDT_UInt16, [](int x, int y, int) { return 300 + 900 * Texture(x, y); });
  RadiometryOptions o;
  o.max_samples = 10000;
  const GreyRange coarse = GreyImages(o).Range(dir.Path("big.tif"));
  const GreyRange fine = GreyImages().Range(dir.Path("big.tif"));
  EXPECT_NEAR(coarse.min, fine.min, 10);
  EXPECT_NEAR(coarse.max, fine.max, 10);
}

}  // namespace
}  // namespace dimkit::io
