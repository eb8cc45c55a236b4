#include "core/radiometry.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit {
namespace {

RadiometryFacts Facts(const std::string& type, std::vector<float> samples, std::optional<int> nbits = {}) {
  return {"img.tif", type, nbits, std::move(samples)};
}

std::vector<float> Ramp(float lo, float hi, int n) {
  std::vector<float> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[size_t(i)] = lo + (hi - lo) * float(i) / float(n - 1);
  return v;
}

TEST(Radiometry, EightBitIsUnchanged) {
  const GreyRange r = ChooseGreyRange({}, Facts("Byte", Ramp(40, 90, 1000)));
  EXPECT_TRUE(r.IsIdentity());
  EXPECT_EQ(r.source, "8-bit");
}

TEST(Radiometry, NbitsGivesTheRange) {
  const GreyRange r = ChooseGreyRange({}, Facts("UInt16", Ramp(276, 1263, 1000), 12));
  EXPECT_EQ(r.min, 0);
  EXPECT_EQ(r.max, 4095);
  EXPECT_EQ(r.source, "NBITS=12");
  const GreyRange r11 = ChooseGreyRange({}, Facts("UInt16", Ramp(0, 100, 1000), 11));
  EXPECT_EQ(r11.max, 2047);
}

TEST(Radiometry, PercentilesWithoutNbits) {
  // 12-bit values in UInt16 without NBITS, with a few hot pixels the percentiles must ignore.
  std::vector<float> v = Ramp(276, 1263, 100000);
  for (int i = 0; i < 50; ++i) v[size_t(i) * 1000] = 4095;
  const GreyRange r = ChooseGreyRange({}, Facts("UInt16", v));
  EXPECT_NEAR(r.min, 276 + 0.001 * 987, 2);
  EXPECT_NEAR(r.max, 1263 - 0.001 * 987, 2);
  EXPECT_EQ(r.source, "percentiles 0.1/99.9");
  EXPECT_NEAR(r.Map(float(r.min)), 0, 1e-4);
  EXPECT_NEAR(r.Map(float(r.max)), 255, 1e-3);
  // Float32 reflectance is handled the same way.
  const GreyRange f = ChooseGreyRange({}, Facts("Float32", Ramp(0.02f, 0.4f, 10000)));
  EXPECT_NEAR(f.min, 0.02, 1e-3);
  EXPECT_NEAR(f.max, 0.4, 1e-3);
}

TEST(Radiometry, TypeRuleIsTheOldOne) {
  RadiometryOptions o = ParseRadiometry("type");
  EXPECT_EQ(ChooseGreyRange(o, Facts("UInt16", Ramp(276, 1263, 100))).max, 65535);
  EXPECT_EQ(ChooseGreyRange(o, Facts("Float32", Ramp(276, 1263, 100))).max, 255);
}

TEST(Radiometry, GivenRange) {
  const RadiometryOptions o = ParseRadiometry("range:100,2100");
  const GreyRange r = ChooseGreyRange(o, Facts("UInt16", Ramp(0, 5000, 100)));
  EXPECT_EQ(r.min, 100);
  EXPECT_EQ(r.max, 2100);
  EXPECT_EQ(r.source, "given");
  EXPECT_EQ(RadiometryText(o), "range:100,2100");
}

TEST(Radiometry, NodataAndNanAreIgnored) {
  std::vector<float> v = Ramp(1000, 2000, 10000);
  v.insert(v.end(), 5000, NAN);
  const GreyRange r = ChooseGreyRange({}, Facts("Float32", v));
  EXPECT_NEAR(r.min, 1001, 1);
  EXPECT_NEAR(r.max, 1999, 1);
}

TEST(Radiometry, BadInputIsAnInputError) {
  EXPECT_INPUT_ERROR(ParseRadiometry("range:5,5"), "MIN < MAX");
  EXPECT_INPUT_ERROR(ParseRadiometry("range:9,2"), "MIN < MAX");
  EXPECT_INPUT_ERROR(ParseRadiometry("range:1"), "range:MIN,MAX", "range:1");
  EXPECT_INPUT_ERROR(ParseRadiometry("stretch"), "stretch");
  EXPECT_INPUT_ERROR(ChooseGreyRange({}, Facts("UInt16", std::vector<float>(100, 7.f))), "img.tif", "constant");
  EXPECT_INPUT_ERROR(ChooseGreyRange({}, Facts("UInt16", std::vector<float>(100, NAN))), "img.tif", "nodata");
}

TEST(Radiometry, MostlyFlatBandFallsBackToItsSpan) {
  std::vector<float> v(100000, 500.f);
  v[0] = 100; v[1] = 900;
  const GreyRange r = ChooseGreyRange({}, Facts("UInt16", v));
  EXPECT_EQ(r.min, 100);
  EXPECT_EQ(r.max, 900);
}

TEST(Radiometry, ApplyKeepsFloatAndNan) {
  GreyRange r;
  r.min = 1000; r.max = 2020;
  RasterF g(3, 1);
  g.At(0, 0) = 1000; g.At(1, 0) = 1002; g.At(2, 0) = NAN;
  ApplyGreyRange(r, &g);
  EXPECT_FLOAT_EQ(g.At(0, 0), 0);
  EXPECT_FLOAT_EQ(g.At(1, 0), 0.5f);  // not re-quantised
  EXPECT_TRUE(std::isnan(g.At(2, 0)));
  const Image8 b = ToImage8(g);
  EXPECT_EQ(b.At(2, 0), 0);
}

}  // namespace
}  // namespace dimkit
