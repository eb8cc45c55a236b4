#include "io/las.h"

#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::io {
namespace {

struct TestPoint {
  int32_t X, Y, Z;
  uint16_t intensity;
  uint8_t ret, nret, cls;
};

// Hand-built LAS bytes, written from the ASPRS specification field by field, independent of
// the writer under test. `extra` bytes are appended to every record (LAS "extra bytes").
class LasBytes {
 public:
  LasBytes(int minor, int format, int extra = 0) : minor_(minor), format_(format), extra_(extra) {
    header_size_ = minor <= 2 ? 227 : minor == 3 ? 235 : 375;
    bytes_.assign(header_size_, 0);
    std::memcpy(bytes_.data(), "LASF", 4);
    bytes_[24] = 1;
    bytes_[25] = static_cast<uint8_t>(minor);
    Put<uint16_t>(94, header_size_);
    Put<uint32_t>(96, header_size_);
    bytes_[104] = static_cast<uint8_t>(format);
    Put<uint16_t>(105, static_cast<uint16_t>(RecordLength()));
    for (int k = 0; k < 3; ++k) {
      Put<double>(131 + 8 * k, 0.01);           // scale
      Put<double>(155 + 8 * k, 1000.0 * (k + 1));  // offset
    }
  }
  int RecordLength() const {
    static const int kBase[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
    return kBase[format_] + extra_;
  }
  template <typename T>
  void Put(size_t at, T v) { std::memcpy(bytes_.data() + at, &v, sizeof(T)); }

  void Add(const TestPoint& p) {
    std::vector<uint8_t> r(RecordLength(), 0xEE);  // junk in fields the reader must skip
    std::memcpy(r.data(), &p.X, 4);
    std::memcpy(r.data() + 4, &p.Y, 4);
    std::memcpy(r.data() + 8, &p.Z, 4);
    std::memcpy(r.data() + 12, &p.intensity, 2);
    if (format_ <= 5) {
      r[14] = static_cast<uint8_t>(p.ret | (p.nret << 3) | 0x40);  // + scan direction bit
      r[15] = static_cast<uint8_t>(p.cls | 0x80);                   // + withheld flag bit
    } else {
      r[14] = static_cast<uint8_t>(p.ret | (p.nret << 4));
      r[15] = 0x3F;  // classification flags, channel, direction, edge
      r[16] = p.cls;
    }
    points_.insert(points_.end(), r.begin(), r.end());
    ++count_;
  }
  std::vector<uint8_t> Finish() {
    if (minor_ >= 4) {
      Put<uint32_t>(107, 0);  // legacy count may be 0 in 1.4
      Put<uint64_t>(247, count_);
    } else {
      Put<uint32_t>(107, static_cast<uint32_t>(count_));
    }
    std::vector<uint8_t> all = bytes_;
    all.insert(all.end(), points_.begin(), points_.end());
    return all;
  }

 private:
  int minor_, format_, extra_;
  uint16_t header_size_;
  std::vector<uint8_t> bytes_, points_;
  uint64_t count_ = 0;
};

std::string WriteBytes(const testing::ScratchDir& dir, const std::string& name,
                       const std::vector<uint8_t>& bytes) {
  const std::string path = dir.Path(name);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
  return path;
}

PointCloud ReadAll(LasReader* r, size_t chunk) {
  PointCloud all;
  PointChunk c;
  while (r->Next(chunk, &c)) all.Append(c);
  return all;
}

class LasFormats : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(LasFormats, DecodesHandBuiltRecords) {
  const auto [minor, format] = GetParam();
  if (format >= 6 && minor < 4) GTEST_SKIP() << "formats 6-10 exist only in LAS 1.4";
  testing::ScratchDir dir;
  LasBytes las(minor, format, /*extra=*/3);
  const std::vector<TestPoint> pts = {
      {123456, -654321, 7777, 100, 1, 2, 2},
      {-1, 0, 1, 65535, 2, 2, 6},
      {2147483647, -2147483647, 0, 0, 1, 1, static_cast<uint8_t>(format >= 6 ? 18 : 31)},
  };
  for (int rep = 0; rep < 5; ++rep)
    for (const auto& p : pts) las.Add(p);
  const std::string path = WriteBytes(dir, "f.las", las.Finish());
  LasReader reader(path);
  EXPECT_EQ(reader.Header().point_format, format);
  EXPECT_EQ(reader.Header().version_minor, minor);
  EXPECT_EQ(reader.ExpectedCount(), 15);
  const PointCloud got = ReadAll(&reader, 4);  // chunks that do not divide the count
  ASSERT_EQ(got.Size(), 15u);
  for (size_t i = 0; i < got.Size(); ++i) {
    const TestPoint& p = pts[i % 3];
    EXPECT_DOUBLE_EQ(got.x[i], p.X * 0.01 + 1000);
    EXPECT_DOUBLE_EQ(got.y[i], p.Y * 0.01 + 2000);
    EXPECT_DOUBLE_EQ(got.z[i], p.Z * 0.01 + 3000);
    EXPECT_EQ(got.intensity[i], p.intensity);
    EXPECT_EQ(got.return_number[i], p.ret);
    EXPECT_EQ(got.number_of_returns[i], p.nret);
    EXPECT_EQ(got.classification[i], p.cls);
  }
}

INSTANTIATE_TEST_SUITE_P(AllVersionsAndFormats, LasFormats,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3, 4),
                                            ::testing::Range(0, 11)));

TEST(LasReader, Reads64BitCountOf14) {
  testing::ScratchDir dir;
  LasBytes las(4, 6);
  las.Add({1, 2, 3, 4, 1, 1, 2});
  std::vector<uint8_t> b = las.Finish();
  // A legacy count that disagrees with the 64-bit one is an error ...
  std::memcpy(b.data() + 107, "\x05\x00\x00\x00", 4);
  EXPECT_INPUT_ERROR(LasReader(WriteBytes(dir, "a.las", b)), "a.las",
                     "legacy_number_of_point_records");
  // ... a zero legacy count is what 1.4 allows.
  std::memcpy(b.data() + 107, "\x00\x00\x00\x00", 4);
  EXPECT_EQ(LasReader(WriteBytes(dir, "b.las", b)).ExpectedCount(), 1);
}

TEST(LasReader, BadInputsNameFileAndField) {
  testing::ScratchDir dir;
  LasBytes good(2, 3);
  for (int i = 0; i < 10; ++i) good.Add({i, i, i, 0, 1, 1, 2});
  const std::vector<uint8_t> ok = good.Finish();
  auto with = [&](auto mutate) {
    std::vector<uint8_t> b = ok;
    mutate(b);
    return WriteBytes(dir, "bad.las", b);
  };
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[0] = 'X'; })), "bad.las", "file_signature");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b.resize(100); })), "bad.las",
                     "truncated header");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[104] = 0x83; })), "bad.las", "LAZ",
                     "no laszip VLR");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[24] = 2; })), "bad.las", "version");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[25] = 5; })), "version", "1.0 to 1.4");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[104] = 11; })), "point_data_format");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[104] = 6; })), "point_data_format",
                     "needs LAS 1.4");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[94] = 200; b[95] = 0; })), "header_size");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { std::memcpy(b.data() + 96, "\xff\xff\x00\x00", 4); })),
                     "offset_to_point_data");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[105] = 20; b[106] = 0; })),
                     "point_data_record_length", "34");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b[107] = 11; })), "number_of_point_records",
                     "truncated");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { b.resize(b.size() - 5); })),
                     "number_of_point_records");
  EXPECT_INPUT_ERROR(LasReader(with([](auto& b) { std::memset(b.data() + 139, 0, 8); })),
                     "y_scale_factor");
  EXPECT_INPUT_ERROR(LasReader(dir.Path("missing.las")), "missing.las");
}

TEST(LasWriter, RoundTripBothVersionsWithLargeCoordinates) {
  testing::ScratchDir dir;
  PointCloud cloud;
  for (int i = 0; i < 2500; ++i)
    cloud.PushBack(612345.678 + i * 0.013, 6812345.432 - i * 0.021, 150.25 + 0.001 * i,
                   static_cast<uint8_t>(i % 20), static_cast<uint8_t>(1 + i % 3), 3,
                   static_cast<uint16_t>(i));
  for (int minor : {2, 4}) {
    LasWriterOptions opt;
    opt.version_minor = minor;
    opt.crs_wkt = minor == 4 ? "PROJCS[\"test\"]" : "";  // exercises VLR skipping
    const std::string path = dir.Path(StrCat("rt", minor, ".las"));
    WriteLas(path, cloud, opt);
    LasReader reader(path);
    EXPECT_EQ(reader.Header().version_minor, minor);
    EXPECT_EQ(reader.Header().point_format, minor == 4 ? 6 : 3);
    EXPECT_EQ(reader.Header().number_of_vlrs, minor == 4 ? 1u : 0u);
    const PointCloud got = ReadAll(&reader, 1000);
    ASSERT_EQ(got.Size(), cloud.Size());
    for (size_t i = 0; i < got.Size(); ++i) {
      EXPECT_NEAR(got.x[i], cloud.x[i], 0.0005 + 1e-9);
      EXPECT_NEAR(got.y[i], cloud.y[i], 0.0005 + 1e-9);
      EXPECT_NEAR(got.z[i], cloud.z[i], 0.0005 + 1e-9);
      EXPECT_EQ(got.intensity[i], cloud.intensity[i]);
      EXPECT_EQ(got.return_number[i], cloud.return_number[i]);
      EXPECT_EQ(got.classification[i], cloud.classification[i]);
    }
    // Header bounds = bounds of the stored points.
    const LasHeader& h = reader.Header();
    EXPECT_NEAR(h.min[0], 612345.678, 0.0006);
    EXPECT_NEAR(h.max[1], 6812345.432, 0.0006);
    EXPECT_EQ(h.points_by_return[0], 834u);
  }
}

TEST(LasWriter, NothingAppearsWithoutClose) {
  testing::ScratchDir dir;
  const std::string path = dir.Path("never.las");
  {
    LasWriter w(path, {});
    PointCloud c;
    c.PushBack(1, 2, 3);
    w.Write(c);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir.Root()));  // and no temporary left behind
}

TEST(LasReader, RealFilesAgreeWithTheirHeaders) {
  const std::string root = testing::SharedPath("data/lidar");
  DIMKIT_SKIP_WITHOUT(root, "data/lidar");
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".las") continue;
    SCOPED_TRACE(entry.path().string());
    LasReader reader(entry.path().string());
    const LasHeader h = reader.Header();
    const CloudSummary s = Summarise(&reader, 777);
    EXPECT_EQ(s.points, h.point_count);
    for (int k = 0; k < 3; ++k) {
      // Headers store bounds of the scaled values; allow half a quantum for writers that round.
      EXPECT_NEAR(s.min[k], h.min[k], h.scale[k] * 0.5 + 1e-9);
      EXPECT_NEAR(s.max[k], h.max[k], h.scale[k] * 0.5 + 1e-9);
    }
    ++files;
  }
  EXPECT_GE(files, 13);
}

}  // namespace
}  // namespace dimkit::io
