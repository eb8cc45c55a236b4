// dimkit convert: LAZ (both compressors) to LAS 1.4 keeps every record byte for byte and the
// VLRs that still hold; the output reads back through dimkit's own reader and matches the
// header it carries; other formats go through the point model.
#include <filesystem>

#include <gtest/gtest.h>

#include "io/cloud_io.h"
#include "io/las.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit::apps {
namespace {
using testing::CliResult;
CliResult Dimkit(std::vector<std::string> args) { return testing::RunCli(std::move(args)); }

std::vector<uint8_t> AllRecords(const std::string& path, io::LasHeader* h) {
  io::LasReader r(path);
  *h = r.Header();
  const uint8_t* p = r.ReadRecords(h->point_count);
  return std::vector<uint8_t>(p, p + h->point_count * h->record_length);
}

TEST(ConvertCommand, LazToLas14KeepsRecordsAndVlrs) {
  const std::string root = testing::SharedPath("data/lidar/laz");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar/laz");
  testing::ScratchDir dir;
  for (const std::string name : {"1.2-with-color.copc.laz", "las_with_several_extra_byte_bloc.laz", "simple.laz",
                                 "simple-laszip-compressor-version-1.2r0.laz"}) {
    const std::string in = root + "/" + name, out = dir.Path(name + ".las");
    const CliResult r = Dimkit({"convert", in, out});
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    EXPECT_NE(r.out.find("wrote"), std::string::npos);
    EXPECT_NE(r.out.find("dropped laszip encoded/22204"), std::string::npos) << r.out;
    io::LasHeader hi, ho;
    const std::vector<uint8_t> a = AllRecords(in, &hi), b = AllRecords(out, &ho);
    EXPECT_FALSE(ho.compressed);
    EXPECT_EQ(ho.version_minor, 4);
    EXPECT_EQ(ho.point_format, hi.point_format) << name;
    EXPECT_EQ(ho.record_length, hi.record_length) << name;
    EXPECT_EQ(ho.point_count, hi.point_count);
    EXPECT_TRUE(a == b) << name << ": records differ after conversion";
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(ho.scale[k], hi.scale[k]);
      EXPECT_EQ(ho.offset[k], hi.offset[k]);
      EXPECT_NEAR(ho.min[k], hi.min[k], hi.scale[k] / 2) << name;
      EXPECT_NEAR(ho.max[k], hi.max[k], hi.scale[k] / 2) << name;
    }
    // Every VLR but the compression's (and COPC's) survives, payload for payload.
    std::vector<io::LasVlr> vi = io::ReadLasVlrs(in, hi), vo = io::ReadLasVlrs(out, ho);
    std::erase_if(vi, [](const io::LasVlr& v) { return v.user_id == "laszip encoded" || v.user_id == "copc"; });
    ASSERT_EQ(vo.size(), vi.size()) << name;
    for (size_t i = 0; i < vi.size(); ++i) {
      EXPECT_EQ(vo[i].user_id, vi[i].user_id);
      EXPECT_EQ(vo[i].record_id, vi[i].record_id);
      EXPECT_TRUE(vo[i].data == vi[i].data) << name << ": VLR " << vi[i].user_id << "/" << vi[i].record_id;
    }
    if (name == "las_with_several_extra_byte_bloc.laz") {
      const bool extra = std::any_of(vo.begin(), vo.end(), [](const io::LasVlr& v) {
        return v.user_id == "LASF_Spec" && v.record_id == 4;
      });
      EXPECT_TRUE(extra) << "the extra bytes description must survive";
    }
  }
  // The decompressed twin of simple.laz equals the original simple.las record for record.
  io::LasHeader h1, h2;
  EXPECT_TRUE(AllRecords(dir.Path("simple.laz.las"), &h1) == AllRecords(testing::SharedPath("data/lidar/simple.las"), &h2));
}

TEST(ConvertCommand, OtherFormatsThroughThePointModel) {
  testing::ScratchDir dir;
  PointCloud c;
  c.PushBack(600000.5, 6800000.25, 10, 2, 1, 2, 100);
  c.PushBack(600010.5, 6800003.25, -2, 6, 2, 2, 300);
  io::WritePointCloud(dir.Path("c.xyz"), c);
  ASSERT_EQ(Dimkit({"convert", dir.Path("c.xyz"), dir.Path("c.las")}).code, 0);
  const PointCloud back = io::ReadPointCloud(dir.Path("c.las"));
  ASSERT_EQ(back.Size(), 2u);
  EXPECT_NEAR(back.x[1], 600010.5, 1e-3);
  EXPECT_NEAR(back.z[1], -2, 1e-3);
  ASSERT_EQ(Dimkit({"convert", dir.Path("c.las"), dir.Path("c.ply")}).code, 0);
  const PointCloud ply = io::ReadPointCloud(dir.Path("c.ply"));
  ASSERT_EQ(ply.Size(), 2u);
  EXPECT_NEAR(ply.y[0], 6800000.25, 1e-3);
}

TEST(ConvertCommand, BadArgumentsExit2WithOneLine) {
  testing::ScratchDir dir;
  PointCloud c;
  c.PushBack(1, 2, 3);
  io::WritePointCloud(dir.Path("c.las"), c);
  const CliResult laz = Dimkit({"convert", dir.Path("c.las"), dir.Path("c.laz")});
  EXPECT_EQ(laz.code, 2);
  EXPECT_NE(laz.err.find("does not encode"), std::string::npos) << laz.err;
  const CliResult same = Dimkit({"convert", dir.Path("c.las"), dir.Path("c.las")});
  EXPECT_EQ(same.code, 2);
  const CliResult missing = Dimkit({"convert", dir.Path("none.las"), dir.Path("o.las")});
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("none.las"), std::string::npos);
  const CliResult ext = Dimkit({"convert", dir.Path("c.las"), dir.Path("o.obj")});
  EXPECT_EQ(ext.code, 2);
  EXPECT_NE(ext.err.find("expected .las"), std::string::npos) << ext.err;
  EXPECT_FALSE(std::filesystem::exists(dir.Path("o.obj")));
  EXPECT_EQ(Dimkit({"convert", "--help"}).code, 0);
}

}  // namespace
}  // namespace dimkit::apps
