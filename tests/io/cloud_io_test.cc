#include "io/cloud_io.h"

#include <fstream>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::io {
namespace {

PointCloud Sample() {
  PointCloud c;
  for (int i = 0; i < 300; ++i) c.PushBack(612345.125 + i * 0.011, 6812345.5 - i * 0.007, 42.001 * i);
  return c;
}

TEST(CloudIo, PlyAndPcdKeepDoublePrecision) {
  testing::ScratchDir dir;
  const PointCloud c = Sample();
  for (const char* name : {"c.ply", "c.pcd"}) {
    WritePointCloud(dir.Path(name), c);
    const PointCloud back = ReadPointCloud(dir.Path(name));
    ASSERT_EQ(back.Size(), c.Size()) << name;
    for (size_t i = 0; i < c.Size(); ++i) {
      // float would be off by up to 0.25 m at 6.8e6 m: demand the exact double.
      EXPECT_EQ(back.x[i], c.x[i]) << name;
      EXPECT_EQ(back.y[i], c.y[i]) << name;
    }
  }
}

TEST(CloudIo, XyzWithCommentsAndErrors) {
  testing::ScratchDir dir;
  std::ofstream(dir.Path("a.xyz")) << "# header\n1 2 3\n\n4.5\t5.5 6.5 # trailing\n7,8,9 extra\n";
  const PointCloud c = ReadPointCloud(dir.Path("a.xyz"));
  ASSERT_EQ(c.Size(), 3u);
  EXPECT_DOUBLE_EQ(c.x[1], 4.5);
  EXPECT_DOUBLE_EQ(c.z[2], 9);
  std::ofstream(dir.Path("b.xyz")) << "1 2 3\n4 five 6\n";
  EXPECT_INPUT_ERROR(ReadPointCloud(dir.Path("b.xyz")), "b.xyz", "line 2", "column 2");
  std::ofstream(dir.Path("c.xyz")) << "1 2\n";
  EXPECT_INPUT_ERROR(ReadPointCloud(dir.Path("c.xyz")), "line 1", "'x y z'");
}

TEST(CloudIo, StreamsLasAndRefusesUnknown) {
  testing::ScratchDir dir;
  WritePointCloud(dir.Path("c.las"), Sample());
  auto s = OpenPointStream(dir.Path("c.las"));
  EXPECT_EQ(s->ExpectedCount(), 300);
  const CloudSummary sum = Summarise(s.get(), 64);
  EXPECT_EQ(sum.points, 300u);
  EXPECT_NEAR(sum.min[0], 612345.125, 0.0006);
  // .laz goes to the LAS reader, which decodes LAZ (tests/io/laz_test.cc) and names what is wrong.
  std::ofstream(dir.Path("c.laz")) << "LASF";
  EXPECT_INPUT_ERROR(OpenPointStream(dir.Path("c.laz")), "c.laz", "truncated header");
  EXPECT_INPUT_ERROR(OpenPointStream(dir.Path("c.e57")), "c.e57", ".las, .laz, .ply, .pcd or .xyz");
  EXPECT_INPUT_ERROR(OpenPointStream(dir.Path("none.ply")), "none.ply", "no such file");
}

}  // namespace
}  // namespace dimkit::io
