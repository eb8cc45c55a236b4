// LAZ decoding against real files from PDAL's test suite (../shared/data/lidar/laz): every
// decoded record equals its LAS twin's byte for byte; the formats not decoded yet, and broken
// files, are refused with a message naming the file and what was wrong, never a crash.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <tuple>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/las.h"
#include "io/laz.h"
#include "io/little_endian.h"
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
      {"laz/simple.laz", "simple.las"},
      // LASzip 1.2's compressor 1 (one stream, no chunks) with version 1 items.
      {"laz/simple-laszip-compressor-version-1.2r0.laz", "simple.las"}};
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

// What a point is, independent of the record layout (formats 0-5 against 6-10) and of scale
// and offset: world coordinates to the micrometre, intensity, returns, class, GPS time, colour.
using PointKey = std::tuple<int64_t, int64_t, int64_t, int, int, int, int, double, int, int, int>;

std::vector<PointKey> Keys(const std::string& path) {
  LasReader r(path);
  const LasHeader h = r.Header();
  const uint8_t* p = r.ReadRecords(h.point_count);
  const int f = h.point_format;
  const bool extended = f >= 6;
  const int gps_at = extended ? 22 : (f == 1 || f >= 3) ? 20 : -1;
  const int rgb_at = f == 2 ? 20 : (f == 3 || f == 5) ? 28 : (f == 7 || f == 8 || f == 10) ? 30 : -1;
  std::vector<PointKey> keys;
  for (uint64_t i = 0; i < h.point_count; ++i, p += h.record_length) {
    int64_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::llround((GetLe<int32_t>(p + 4 * k) * h.scale[k] + h.offset[k]) * 1e6);
    const int ret = extended ? p[14] & 15 : p[14] & 7, nret = extended ? p[14] >> 4 : (p[14] >> 3) & 7;
    const int cls = extended ? p[16] : p[15] & 31;
    const double gps = gps_at < 0 ? 0.0 : GetLe<double>(p + gps_at);
    int rgb[3] = {0, 0, 0};
    if (rgb_at >= 0)
      for (int k = 0; k < 3; ++k) rgb[k] = GetLe<uint16_t>(p + rgb_at + 2 * k);
    keys.emplace_back(c[0], c[1], c[2], GetLe<uint16_t>(p + 12), ret, nret, cls, gps, rgb[0], rgb[1], rgb[2]);
  }
  return keys;
}

// COPC stores the points in octree order with the layered compressor of LAS 1.4 (format 7):
// the same points as the LAS 1.2 file it was made from, as a set.
TEST(LazReader, LayeredCopcHoldsTheSamePointsAsItsTwin) {
  const std::string root = testing::SharedPath("data/lidar");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar");
  std::vector<PointKey> a = Keys(root + "/laz/1.2-with-color.copc.laz"), b = Keys(root + "/1.2-with-color.las");
  ASSERT_EQ(a.size(), 1065u);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NE(a, b) << "the COPC file is expected in another order";
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  size_t differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  EXPECT_EQ(differ, 0u) << "of " << a.size() << " sorted points";
}

// A format 8 file (RGB, NIR and three extra bytes, several chunks) without a LAS twin: the
// header's count and bounds equal those of the decoded points, and the fields look like data.
TEST(LazReader, LayeredFormat8MatchesItsHeader) {
  const std::string path = testing::SharedPath("data/lidar/laz/las_with_several_extra_byte_bloc.laz");
  DIMKIT_SKIP_WITHOUT(path, "data/lidar/laz/las_with_several_extra_byte_bloc.laz");
  LasReader r(path);
  const LasHeader h = r.Header();
  ASSERT_EQ(h.point_format, 8);
  ASSERT_EQ(h.point_count, 697721u);
  double lo[3], hi[3];
  std::fill(lo, lo + 3, 1e300);
  std::fill(hi, hi + 3, -1e300);
  uint64_t seen = 0, bad_returns = 0;
  std::array<uint64_t, 15> by_return{};
  while (seen < h.point_count) {
    const size_t n = size_t(std::min<uint64_t>(100000, h.point_count - seen));
    const uint8_t* p = r.ReadRecords(n);
    for (size_t i = 0; i < n; ++i, p += h.record_length) {
      for (int k = 0; k < 3; ++k) {
        const double v = GetLe<int32_t>(p + 4 * k) * h.scale[k] + h.offset[k];
        lo[k] = std::min(lo[k], v);
        hi[k] = std::max(hi[k], v);
      }
      const int ret = p[14] & 15, nret = p[14] >> 4;
      bad_returns += ret < 1 || ret > nret;
      if (ret >= 1) ++by_return[size_t(ret - 1)];
    }
    seen += n;
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lo[k], h.min[k], h.scale[k] / 2) << "xyz"[k];
    EXPECT_NEAR(hi[k], h.max[k], h.scale[k] / 2) << "xyz"[k];
  }
  EXPECT_EQ(bad_returns, 0u);
  for (int i = 0; i < 15; ++i) EXPECT_EQ(by_return[size_t(i)], h.points_by_return[size_t(i)]) << "return " << i + 1;
}

TEST(LazReader, RefusesWhatItDoesNotDecodeByName) {
  // Waveform items, unknown item versions and compressors: synthetic VLR payloads.
  auto vlr = [](uint16_t compressor, std::vector<LazItem> items) {
    std::vector<uint8_t> v(34 + 6 * items.size(), 0);
    PutLe<uint16_t>(v.data(), compressor);
    PutLe<uint32_t>(v.data() + 12, 50000);
    PutLe<uint16_t>(v.data() + 32, uint16_t(items.size()));
    for (size_t i = 0; i < items.size(); ++i) {
      PutLe<uint16_t>(v.data() + 34 + 6 * i, items[i].type);
      PutLe<uint16_t>(v.data() + 36 + 6 * i, items[i].size);
      PutLe<uint16_t>(v.data() + 38 + 6 * i, items[i].version);
    }
    return v;
  };
  auto parse = [](const std::vector<uint8_t>& v) { return ParseLazVlr(v.data(), v.size(), "x.laz"); };
  EXPECT_NO_THROW(parse(vlr(2, {{6, 20, 2}, {7, 8, 2}, {8, 6, 2}, {0, 4, 2}})));
  EXPECT_NO_THROW(parse(vlr(3, {{10, 30, 3}, {12, 8, 3}, {14, 3, 3}})));
  EXPECT_INPUT_ERROR(parse(vlr(2, {{6, 20, 2}, {7, 8, 2}, {9, 29, 1}})), "x.laz", "WAVEPACKET13", "not supported");
  EXPECT_INPUT_ERROR(parse(vlr(3, {{10, 30, 3}, {13, 29, 3}})), "WAVEPACKET14", "not supported");
  EXPECT_INPUT_ERROR(parse(vlr(3, {{10, 30, 4}})), "POINT14 version 4", "not supported");
  EXPECT_INPUT_ERROR(parse(vlr(2, {{6, 20, 3}})), "POINT10 version 3");
  EXPECT_INPUT_ERROR(parse(vlr(4, {{6, 20, 2}})), "compressor 4", "unknown");
  EXPECT_INPUT_ERROR(parse(vlr(3, {{6, 20, 2}})), "POINT10 in a layered");
  EXPECT_INPUT_ERROR(parse(vlr(2, {{10, 30, 3}})), "POINT14 in a point-wise");
  EXPECT_INPUT_ERROR(parse(vlr(2, {{7, 8, 2}})), "first LAZ item is GPSTIME11");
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
