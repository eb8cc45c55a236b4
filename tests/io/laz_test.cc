// LAZ decoding against real files from PDAL's test suite (../shared/data/lidar/laz): every
// decoded record equals its LAS twin's byte for byte; the formats not decoded yet, and broken
// files, are refused with a message naming the file and what was wrong, never a crash.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/las.h"
#include "io/laz.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {
namespace fs = std::filesystem;

std::vector<uint8_t> Records(const std::string& path, LasHeader* h) {
  LasReader r(path);
  *h = r.Header();
  const uint8_t* p = r.ReadRecords(h->point_count);
  return std::vector<uint8_t>(p, p + h->point_count * h->record_length);
}

TEST(LazReader, DecodedRecordsEqualTheLasTwin) {
  const std::string root = testing::SharedPath("data/lidar");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar");
  const std::vector<std::pair<std::string, std::string>> twins = {
      {"laz/laszip-generated.laz", "laz/basefile.las"},
      {"laz/laszip-generated_with2bytespadding.laz", "laz/basefile.las"},
      {"laz/liblas-generated.laz", "laz/basefile.las"},
      {"laz/simple.laz", "simple.las"}};
  for (const auto& [laz, las] : twins) {
    LasHeader hz, hs;
    const std::vector<uint8_t> a = Records(root + "/" + laz, &hz), b = Records(root + "/" + las, &hs);
    ASSERT_TRUE(hz.compressed) << laz;
    ASSERT_EQ(hz.point_count, hs.point_count) << laz;
    ASSERT_EQ(hz.record_length, hs.record_length) << laz;
    size_t first_bad = a.size();
    for (size_t i = 0; i < a.size(); ++i)
      if (a[i] != b[i]) {
        first_bad = i;
        break;
      }
    EXPECT_EQ(first_bad, a.size()) << laz << ": record " << first_bad / hz.record_length << ", byte "
                                   << first_bad % hz.record_length << " differs from " << las;
    // Through the PointStream too (what gt and every command read).
    LasReader rz(root + "/" + laz), rs(root + "/" + las);
    PointChunk cz, cs;
    ASSERT_TRUE(rz.Next(400, &cz));
    ASSERT_TRUE(rs.Next(400, &cs));
    EXPECT_EQ(cz.x, cs.x);
    EXPECT_EQ(cz.z, cs.z);
    EXPECT_EQ(cz.classification, cs.classification);
  }
}

TEST(LazReader, RefusesWhatItDoesNotDecodeByName) {
  const std::string root = testing::SharedPath("data/lidar/laz");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar/laz");
  EXPECT_INPUT_ERROR(LasReader(root + "/1.2-with-color.copc.laz"), "1.2-with-color.copc.laz", "compressor 3",
                     "not supported yet");
  EXPECT_INPUT_ERROR(LasReader(root + "/simple-laszip-compressor-version-1.2r0.laz"), "POINT10 version 1");
}

// Truncated and corrupted copies of a real LAZ file: an InputError naming the file, never a
// crash or a hang, whichever bytes are damaged.
TEST(LazReader, BrokenFilesAreInputErrors) {
  const std::string root = testing::SharedPath("data/lidar/laz");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar/laz");
  std::ifstream f(root + "/simple.laz", std::ios::binary);
  const std::vector<char> good((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  testing::ScratchDir dir;
  const std::string path = dir.Path("broken.laz");
  auto attempt = [&](const std::vector<char>& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    try {
      LasReader r(path);
      PointChunk c;
      while (r.Next(500, &c)) {
      }
      return std::string("read");  // corrupt bytes can still decode to some points
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("broken.laz"), std::string::npos) << e.what();
      return std::string("refused");
    }
  };
  // Cut anywhere in the point data or the chunk table.
  int refused = 0;
  for (size_t cut = 400; cut < good.size(); cut += good.size() / 23) {
    refused += attempt(std::vector<char>(good.begin(), good.begin() + long(cut))) == "refused";
  }
  EXPECT_GT(refused, 15);
  // Flip bytes in the chunk table offset and in the compressed stream.
  std::vector<char> bad = good;
  LasHeader h;
  {
    LasReader r(root + "/simple.laz");
    h = r.Header();
  }
  for (int k = 0; k < 8; ++k) bad[h.offset_to_point_data + k] = char(0x7F);
  EXPECT_EQ(attempt(bad), "refused");
  for (size_t step = 0; step < 200; ++step) {
    std::vector<char> flip = good;
    flip[h.offset_to_point_data + 8 + 40 + step * 37 % (good.size() - h.offset_to_point_data - 60)] ^= char(0x5A);
    attempt(flip);  // either outcome is fine; a crash or a hang is not
  }
}

}  // namespace
}  // namespace dimkit::io
