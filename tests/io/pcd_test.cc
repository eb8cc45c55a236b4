// dimkit's PCD reader against PCL's own writer (binary, binary_compressed, ascii): the same
// points; and the damaged files PCL's reader crashed on are InputErrors.
#include "io/pcd.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

pcl::PointCloud<pcl::PointXYZI> Cloud(int n) {
  pcl::PointCloud<pcl::PointXYZI> c;
  for (int i = 0; i < n; ++i) {
    pcl::PointXYZI p;
    p.x = float(651000.25 + i * 0.5);  // big coordinates, as a projected Lidar tile has
    p.y = float(4833000.5 - i * 0.25);
    p.z = float(100 + std::sin(i) * 20);
    p.intensity = float((i * 37) % 4000);
    c.push_back(p);
  }
  c.points[3].x = std::nanf("");  // PCL's "no point": skipped
  return c;
}

void ExpectSame(const PointCloud& got, const pcl::PointCloud<pcl::PointXYZI>& want, const std::string& what) {
  ASSERT_EQ(got.Size(), want.size() - 1) << what;
  size_t k = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    if (!std::isfinite(want.points[i].x)) continue;
    EXPECT_EQ(got.x[k], double(want.points[i].x)) << what << " point " << i;
    EXPECT_EQ(got.y[k], double(want.points[i].y)) << what;
    EXPECT_EQ(got.z[k], double(want.points[i].z)) << what;
    EXPECT_EQ(got.intensity[k], uint16_t(want.points[i].intensity)) << what;
    ++k;
  }
}

TEST(Pcd, ReadsWhatPclWritesInEveryEncoding) {
  testing::ScratchDir dir;
  const auto c = Cloud(5000);  // several LZF back-references of every length
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeBinary(dir.Path("b.pcd"), c), 0);
  ASSERT_EQ(w.writeBinaryCompressed(dir.Path("c.pcd"), c), 0);
  ASSERT_EQ(w.writeASCII(dir.Path("a.pcd"), c, 12), 0);
  ExpectSame(ReadPcd(dir.Path("b.pcd")), c, "binary");
  ExpectSame(ReadPcd(dir.Path("c.pcd")), c, "binary_compressed");
  // ASCII at 12 digits: the float's decimal form, read back as the same float.
  const PointCloud a = ReadPcd(dir.Path("a.pcd"));
  ASSERT_EQ(a.Size(), c.size() - 1);
  EXPECT_NEAR(a.x[10], c.points[11].x, 1e-3);  // point 3 was skipped
  EXPECT_EQ(a.intensity[10], uint16_t(c.points[11].intensity));
}

// A real Lidar tile (../shared/data/lidar/autzen_trim.las, 110 000 points of Autzen Stadium in
// Oregon State Plane feet) through PCD: dimkit's writer (PCL, binary, double x y z), PCL's
// binary_compressed writer on the same blob, and back through dimkit's reader: every coordinate
// exactly as read from the LAS file (dimkit writes x y z only: no intensity comes back).
TEST(Pcd, ARealLidarTileRoundTripsExactly) {
  const std::string lidar = testing::SharedPath("data/lidar/autzen_trim.las");
  DIMKIT_SKIP_WITHOUT(lidar, "data/lidar/autzen_trim.las");
  testing::ScratchDir dir;
  const PointCloud las = ReadPointCloud(lidar);
  ASSERT_GT(las.Size(), 100000u);
  WritePointCloud(dir.Path("b.pcd"), las);
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPCDFile(dir.Path("b.pcd"), blob), 0);
  ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(dir.Path("c.pcd"), blob), 0);
  for (const char* name : {"b.pcd", "c.pcd"}) {
    const PointCloud p = ReadPcd(dir.Path(name));
    ASSERT_EQ(p.Size(), las.Size()) << name;
    size_t differ = 0;
    for (size_t i = 0; i < p.Size(); ++i)
      differ += p.x[i] != las.x[i] || p.y[i] != las.y[i] || p.z[i] != las.z[i] || p.intensity[i] != 0;
    EXPECT_EQ(differ, 0u) << name;
  }
}

TEST(Pcd, DamagedFilesAreInputErrors) {
  testing::ScratchDir dir;
  const auto c = Cloud(2000);
  pcl::PCDWriter w;
  ASSERT_EQ(w.writeBinaryCompressed(dir.Path("c.pcd"), c), 0);
  std::string bytes = ReadTextFile(dir.Path("c.pcd"));
  // The LZF stream damaged: its first control byte made a back-reference (to before the start),
  // then its compressed size cut by 10 bytes (the stream ends before the points do).
  const size_t data = bytes.find("DATA binary_compressed\n") + std::strlen("DATA binary_compressed\n");
  std::string d = bytes;
  d[data + 8] = char(0xe0);
  std::ofstream(dir.Path("d.pcd"), std::ios::binary) << d;
  EXPECT_INPUT_ERROR(ReadPcd(dir.Path("d.pcd")), "d.pcd", "compressed data is corrupt");
  d = bytes;
  uint32_t packed = 0;
  std::memcpy(&packed, &d[data], 4);
  packed -= 10;
  std::memcpy(&d[data], &packed, 4);
  std::ofstream(dir.Path("e.pcd"), std::ios::binary) << d;
  EXPECT_INPUT_ERROR(ReadPcd(dir.Path("e.pcd")), "e.pcd", "compressed data is corrupt");
  // The ascii data ends early; a line holds too few values.
  std::ofstream(dir.Path("a.pcd")) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
                                      "HEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5\n7 8 9 10 11 12\n";
  EXPECT_INPUT_ERROR(ReadPcd(dir.Path("a.pcd")), "data line 2 (point 2) has 2 values, the header says 3");
  // No x.
  std::ofstream(dir.Path("n.pcd")) << "VERSION 0.7\nFIELDS a y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                                      "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
  EXPECT_INPUT_ERROR(ReadPcd(dir.Path("n.pcd")), "no 'x', 'y', 'z' fields");
}

TEST(Pcd, LzfDecompressRefusesWhatDoesNotFit) {
  // "abcabcabc": a literal run of 3, then a back-reference of 6 at distance 3.
  const uint8_t ok[] = {2, 'a', 'b', 'c', (6 - 2) << 5, 2};
  uint8_t out[9];
  ASSERT_TRUE(LzfDecompress(ok, sizeof(ok), out, 9));
  EXPECT_EQ(std::memcmp(out, "abcabcabc", 9), 0);
  EXPECT_FALSE(LzfDecompress(ok, sizeof(ok), out, 8));   // longer than the output
  uint8_t big[10];
  EXPECT_FALSE(LzfDecompress(ok, sizeof(ok), big, 10));  // shorter than the output
  const uint8_t before_start[] = {0, 'a', (3 - 2) << 5, 5};
  EXPECT_FALSE(LzfDecompress(before_start, sizeof(before_start), out, 4));
  const uint8_t cut[] = {5, 'a', 'b'};
  EXPECT_FALSE(LzfDecompress(cut, sizeof(cut), out, 6));
}

}  // namespace
}  // namespace dimkit::io
