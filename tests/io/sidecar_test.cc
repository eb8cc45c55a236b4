#include "io/sidecar.h"

#include <gtest/gtest.h>

#include "core/version.h"
#include "io/scene_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {
using nlohmann::json;

TEST(Sidecar, PathHeaderAndKinds) {
  EXPECT_EQ(SidecarPath("run/v02.tif"), "run/v02.json");
  EXPECT_EQ(SidecarPath("run/v02.tif", "meta/x.json"), "meta/x.json");
  EXPECT_EQ(SidecarPath("dsm"), "dsm.json");
  const json h = SidecarHeader("dsm");
  EXPECT_EQ(h["dimkit"], "dsm");
  EXPECT_EQ(h["version"], Version());
  EXPECT_EQ(h.size(), 2u);
}

TEST(Sidecar, ReaderChecksTheHeader) {
  testing::ScratchDir dir;
  auto write = [&](const std::string& name, const json& j) {
    WriteJsonFile(dir.Path(name), j);
    return dir.Path(name);
  };
  EXPECT_INPUT_ERROR(ReadSidecar(write("a.json", json::array())), "a.json", "JSON object");
  EXPECT_INPUT_ERROR(ReadSidecar(write("b.json", {{"scene", "s.json"}})), "b.json", "'dimkit'", "not a dimkit sidecar");
  EXPECT_INPUT_ERROR(ReadSidecar(write("c.json", {{"dimkit", "match"}})), "c.json", "'version'");
  EXPECT_INPUT_ERROR(ReadSidecar(write("e.json", {{"dimkit", "eval"}, {"version", "0.1.0"}})), "e.json", "'label'",
                     "a string");
  const std::string eval =
      write("d.json", {{"dimkit", "eval"}, {"version", "0.1.0"}, {"label", "ncc"}, {"metrics", json::object()}});
  EXPECT_EQ(ReadSidecar(eval)["dimkit"], "eval");
  EXPECT_INPUT_ERROR(ReadSidecar(eval, {"match", "fuse"}), "d.json", "a sidecar of 'eval'", "match, fuse");
  EXPECT_INPUT_ERROR(ReadMapSidecar(eval), "a sidecar of 'eval'");
}

TEST(Sidecar, MapSidecarsOfWholeMapsAndTiles) {
  testing::ScratchDir dir;
  json whole = SidecarHeader("match");
  whole.update({{"scene", "/s/scene.json"}, {"reference", "v02"}, {"output", "/r/v02.tif"}, {"queries", {"v01"}},
                {"range", {{"min", 100}, {"max", 140}}}});
  WriteJsonFile(dir.Path("m.json"), whole);
  const MapSidecar m = ReadMapSidecar(dir.Path("m.json"));
  EXPECT_EQ(m.command, "match");
  EXPECT_EQ(m.scene, "/s/scene.json");
  EXPECT_EQ(m.reference, "v02");
  EXPECT_FALSE(m.tile.has_value());

  json tile = whole;
  tile["tile"] = {{"x0", 100}, {"y0", 80}, {"width", 200}, {"height", 160}};
  tile["region"] = {{"x0", 64}, {"y0", 64}, {"width", 256}, {"height", 192}};
  tile["image_size"] = {768, 576};
  tile["tile_margin"] = 32;
  WriteJsonFile(dir.Path("t.json"), tile);
  const MapSidecar t = ReadMapSidecar(dir.Path("t.json"));
  ASSERT_TRUE(t.tile && t.region && t.image_size);
  EXPECT_EQ((*t.tile)[2], 200);
  EXPECT_EQ((*t.region)[0], 64);
  EXPECT_EQ((*t.image_size)[1], 576);
  EXPECT_EQ(t.tile_margin, 32);

  json bad = tile;
  bad.erase("region");
  WriteJsonFile(dir.Path("b1.json"), bad);
  EXPECT_INPUT_ERROR(ReadMapSidecar(dir.Path("b1.json")), "'region'");
  bad = tile;
  bad["image_size"] = {100000000, 100000000};
  WriteJsonFile(dir.Path("b2.json"), bad);
  EXPECT_INPUT_ERROR(ReadMapSidecar(dir.Path("b2.json")), "'image_size'", "not an image size");
  bad = tile;
  bad["tile"]["width"] = "wide";
  WriteJsonFile(dir.Path("b3.json"), bad);
  EXPECT_INPUT_ERROR(ReadMapSidecar(dir.Path("b3.json")), "'tile.width'", "integer");
  bad = whole;
  bad["reference"] = 2;
  WriteJsonFile(dir.Path("b4.json"), bad);
  EXPECT_INPUT_ERROR(ReadMapSidecar(dir.Path("b4.json")), "'reference'", "a string");
}

TEST(Sidecar, TheWriterRefusesWhatItsReaderWouldNot) {
  testing::ScratchDir dir;
  json j = SidecarHeader("dsm");
  EXPECT_THROW(WriteSidecar(dir.Path("a.json"), j), std::logic_error);  // no grid, cells... (an internal error)
  j.update({{"grid", json::object()}, {"cells", json::object()}, {"points", json::object()}, {"statistic", "max"},
            {"source", "lidar"}});
  WriteSidecar(dir.Path("a.json"), j);
  EXPECT_EQ(ReadSidecar(dir.Path("a.json"), {"dsm"})["statistic"], "max");
  EXPECT_THROW(WriteSidecar(dir.Path("b.json"), {{"grid", 1}}), std::logic_error);  // no header
}

}  // namespace
}  // namespace dimkit::io
