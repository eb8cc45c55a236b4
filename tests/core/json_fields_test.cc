#include "core/json_fields.h"

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit {
namespace {
using nlohmann::json;

TEST(JsonFields, ReadsTypedFieldsAndRefusesWhatNobodyAskedFor) {
  const json j = {{"width", 640}, {"f", 1500.5}, {"name", "v01"}, {"c", {1, 2, 3}}, {"note", nullptr}};
  JsonFields f(j, "cam.json", "");
  EXPECT_EQ(f.PositiveInt("width"), 640);
  EXPECT_DOUBLE_EQ(f.Positive("f"), 1500.5);
  EXPECT_EQ(f.String("name"), "v01");
  EXPECT_EQ(f.Numbers("c", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(f.Has("note"));  // null counts as absent, the key as known
  f.Finish();

  JsonFields g(j, "cam.json", "");
  g.PositiveInt("width");
  EXPECT_INPUT_ERROR(g.Finish(), "cam.json", "unknown field");
  g.Allow("f"), g.Allow("name"), g.Allow("c"), g.Allow("note");
  g.Finish();
}

TEST(JsonFields, ErrorsNameTheFileTheFieldAndWhatWasExpected) {
  const json j = {{"width", -3}, {"f", "fast"}, {"lens", {{"k1", "x"}}}, {"c", {1, 2}}};
  JsonFields f(j, "cam.json", "");
  EXPECT_INPUT_ERROR(f.PositiveInt("width"), "cam.json", "'width'", "positive integer");
  EXPECT_INPUT_ERROR(f.Number("f"), "'f'", "expected a number", "a string");
  EXPECT_INPUT_ERROR(f.Get("height"), "'height' is missing");
  EXPECT_INPUT_ERROR(f.Numbers("c", 3), "'c'", "array of 3");
  JsonFields lens(f.Get("lens"), "cam.json", "lens");
  EXPECT_INPUT_ERROR(lens.Number("k1"), "'lens.k1'");
  EXPECT_INPUT_ERROR(JsonFields(json::array(), "m.json", ""), "m.json", "top level", "an array");
}

}  // namespace
}  // namespace dimkit
