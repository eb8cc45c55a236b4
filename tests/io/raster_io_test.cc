#include "io/raster_io.h"
#include "io/grey_io.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::io {
namespace {

RasterF Ramp(int w, int h) {
  RasterF r(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) r.At(u, v) = 100.0f + u * 0.25f - v * 0.5f;
  r.At(1, 2) = kInvalidDepth;
  return r;
}

TEST(RasterIo, FloatGeoTiffRoundTripKeepsNaNAndGeo) {
  testing::ScratchDir dir;
  RasterF r = Ramp(37, 23);
  GeoReference geo;
  geo.transform = {600000, 0.5, 0, 6800000, 0, -0.5};
  r.SetGeo(geo);
  WriteFloatGeoTiff(dir.Path("d.tif"), r);
  const RasterF back = ReadFloatRaster(dir.Path("d.tif"));
  ASSERT_TRUE(SameSize(r, back));
  for (size_t i = 0; i < r.Size(); ++i) {
    if (std::isnan(r.Data()[i])) EXPECT_TRUE(std::isnan(back.Data()[i]));
    else EXPECT_EQ(back.Data()[i], r.Data()[i]);
  }
  ASSERT_TRUE(back.Geo().has_value());
  EXPECT_DOUBLE_EQ(back.Geo()->transform[0], 600000);
  const RasterInfo info = ReadRasterInfo(dir.Path("d.tif"));
  EXPECT_EQ(info.type, "Float32");
  EXPECT_TRUE(info.nodata && std::isnan(*info.nodata));
}

TEST(RasterIo, DeclaredNodataBecomesNaN) {
  testing::ScratchDir dir;
  EnsureGdal();
  const std::string path = dir.Path("nodata.tif");
  {
    GDALDataset* d = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
        path.c_str(), 4, 1, 1, GDT_Float32, nullptr);
    float row[4] = {1, -9999, 3, -9999};
    d->GetRasterBand(1)->SetNoDataValue(-9999);
    ASSERT_EQ(d->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 4, 1, row, 4, 1, GDT_Float32, 0, 0),
              CE_None);
    GDALClose(d);
  }
  const RasterF r = ReadFloatRaster(path);
  EXPECT_EQ(r.At(0, 0), 1);
  EXPECT_TRUE(std::isnan(r.At(1, 0)));
  EXPECT_EQ(r.At(2, 0), 3);
  EXPECT_TRUE(std::isnan(r.At(3, 0)));
}

TEST(RasterIo, PfmRoundTripBottomUpAndByteOrder) {
  testing::ScratchDir dir;
  const RasterF r = Ramp(5, 4);
  WritePfm(dir.Path("a.pfm"), r);
  const RasterF back = ReadFloatRaster(dir.Path("a.pfm"));
  EXPECT_EQ(back.At(3, 0), r.At(3, 0));
  EXPECT_EQ(back.At(4, 3), r.At(4, 3));
  EXPECT_TRUE(std::isnan(back.At(1, 2)));
  // A big-endian file written by hand: first stored row is the bottom one.
  std::ofstream f(dir.Path("be.pfm"), std::ios::binary);
  f << "Pf\n2 2\n1.0\n";
  auto be = [&](float v) {
    uint32_t b;
    std::memcpy(&b, &v, 4);
    b = __builtin_bswap32(b);
    f.write(reinterpret_cast<const char*>(&b), 4);
  };
  be(3); be(4); be(1); be(std::numeric_limits<float>::infinity());
  f.close();
  const RasterF b = ReadPfm(dir.Path("be.pfm"));
  EXPECT_EQ(b.At(0, 0), 1);
  EXPECT_TRUE(std::isnan(b.At(1, 0)));  // +inf = unknown in Middlebury's PFMs
  EXPECT_EQ(b.At(0, 1), 3);
  EXPECT_EQ(b.At(1, 1), 4);
  std::ofstream(dir.Path("short.pfm"), std::ios::binary) << "Pf\n2 2\n-1\nxx";
  EXPECT_INPUT_ERROR(ReadPfm(dir.Path("short.pfm")), "short.pfm", "truncated");
  std::ofstream(dir.Path("bad.pfm"), std::ios::binary) << "P5\n2 2\n255\n";
  EXPECT_INPUT_ERROR(ReadPfm(dir.Path("bad.pfm")), "bad.pfm", "not a PFM");
}

TEST(RasterIo, PaletteRasterIsReadThroughItsPalette) {
  testing::ScratchDir dir;
  EnsureGdal();
  const std::string path = dir.Path("pal.png");
  {
    GDALDataset* mem = GetGDALDriverManager()->GetDriverByName("MEM")->Create("", 3, 1, 1,
                                                                               GDT_Byte, nullptr);
    GDALColorTable table;
    GDALColorEntry black{0, 0, 0, 255}, white{255, 255, 255, 255}, grey{128, 128, 128, 255};
    table.SetColorEntry(0, &white);  // index 0 is *white*: a raw read would say 0
    table.SetColorEntry(1, &black);
    table.SetColorEntry(2, &grey);
    mem->GetRasterBand(1)->SetColorTable(&table);
    mem->GetRasterBand(1)->SetColorInterpretation(GCI_PaletteIndex);
    uint8_t idx[3] = {0, 1, 2};
    ASSERT_EQ(mem->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 3, 1, idx, 3, 1, GDT_Byte, 0, 0),
              CE_None);
    GDALClose(GetGDALDriverManager()->GetDriverByName("PNG")->CreateCopy(
        path.c_str(), mem, FALSE, nullptr, nullptr, nullptr));
    GDALClose(mem);
  }
  const RasterF r = ReadFloatRaster(path);
  EXPECT_EQ(r.At(0, 0), 255);
  EXPECT_EQ(r.At(1, 0), 0);
  EXPECT_EQ(r.At(2, 0), 128);
  const Mask m = ReadMask(path, 255);
  EXPECT_EQ(m.At(0, 0), 255);
  EXPECT_EQ(m.At(2, 0), 0);
}

TEST(RasterIo, Image8RoundTripAndNoLeftovers) {
  testing::ScratchDir dir;
  Image8 im(16, 9);
  for (size_t i = 0; i < im.Size(); ++i) im.Data()[i] = static_cast<uint8_t>(i * 7);
  WriteImage8(dir.Path("sub/x.png"), im);
  WriteImage8(dir.Path("sub/x.tif"), im);
  for (const char* name : {"sub/x.png", "sub/x.tif"}) {
    const Image8 back = GreyImages().Read8(dir.Path(name));
    EXPECT_EQ(back.Vector(), im.Vector()) << name;
  }
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.Path("sub"))) ++files;
  EXPECT_EQ(files, 2);  // no temporary or sidecar remains
  EXPECT_INPUT_ERROR(WriteImage8(dir.Path("x.jpg2"), im), "x.jpg2");
}

TEST(RasterIo, UnreadableFilesAreInputErrors) {
  testing::ScratchDir dir;
  EXPECT_INPUT_ERROR(ReadFloatRaster(dir.Path("none.tif")), "none.tif", "no such file");
  std::ofstream(dir.Path("junk.tif")) << "not a tiff";
  EXPECT_INPUT_ERROR(ReadFloatRaster(dir.Path("junk.tif")), "junk.tif", "cannot read");
}

TEST(RasterIo, MiddleburyMasksThroughPalette) {
  const std::string root = testing::SharedPath("data/middlebury/tsukuba");
  DIMKIT_SKIP_WITHOUT(root, "data/middlebury/tsukuba");
  const Mask m = ReadMask(root + "/nonocc.png", 255);
  EXPECT_EQ(m.Width(), 384);
  EXPECT_EQ(m.Height(), 288);
  size_t on = 0;
  for (uint8_t v : m.Vector()) on += v != 0;
  EXPECT_GT(on, m.Size() / 2);  // most pixels are non-occluded
  EXPECT_LT(on, m.Size());
}

}  // namespace
}  // namespace dimkit::io
