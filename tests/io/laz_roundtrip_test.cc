// The LAZ decoder on files encoded here (tests/io/laz_encoder.h): needs no ../shared, so a fresh
// clone tests the arithmetic decoder, the integer decompressor, POINT10 v2, the chunk table and
// the chunked reader. tests/io/laz_test.cc checks the same decoder against PDAL's files.
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "io/las.h"
#include "io/laz.h"
#include "tests/io/laz_encoder.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

// Records of point format 0 as a scanner writes them: x, y walking in steps that vary, z over a
// terrain with roofs, several returns per pulse, intensity, class and scan angle changing now
// and then, two flight lines (point source ids).
std::vector<uint8_t> MakeRecords(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> out(20 * n, 0);
  int32_t x = 100000, y = -50000, z = 1500;
  uint8_t ret = 1, nret = 1, cls = 2, angle = 10;
  uint16_t intensity = 300, source = 7;
  for (size_t i = 0; i < n; ++i) {
    uint8_t* r = out.data() + 20 * i;
    if (ret >= nret) {  // a new pulse
      nret = uint8_t(1 + rng() % 4);
      ret = 1;
      x += int32_t(rng() % 40) + 10;
      y += int32_t(rng() % 7) - 3;
      z = 1500 + int32_t(rng() % 50) + ((x / 2000) % 3 == 0 ? 900 : 0);
    } else {
      ++ret;
      z -= int32_t(rng() % 300);
    }
    if (rng() % 3 == 0) intensity = uint16_t(rng() % 4096);
    if (rng() % 20 == 0) cls = uint8_t(rng() % 2 ? 2 : 6);
    if (rng() % 50 == 0) angle = uint8_t(int8_t(rng() % 60) - 30);
    if (i == n / 2) source = 8;
    PutLe<int32_t>(r, x);
    PutLe<int32_t>(r + 4, y);
    PutLe<int32_t>(r + 8, z);
    PutLe<uint16_t>(r + 12, intensity);
    r[14] = uint8_t(ret | (nret << 3) | ((i / 1000) % 2 ? 0x40 : 0));  // + scan direction
    r[15] = cls;
    r[16] = angle;
    r[17] = uint8_t(i % 5 == 0 ? i : 0);  // user data
    PutLe<uint16_t>(r + 18, source);
  }
  return out;
}

LazInfo Point10Info(uint32_t chunk_size) {
  LazInfo info;
  info.compressor = 2;
  info.chunk_size = chunk_size;
  info.items = {{6, 20, 2}};
  return info;
}

TEST(LazRoundTrip, Point10ChunkDecodesToTheRecordsEncoded) {
  for (size_t n : {size_t(1), size_t(2), size_t(5000)}) {
    SCOPED_TRACE(n);
    const std::vector<uint8_t> records = MakeRecords(n, uint32_t(n));
    const std::vector<uint8_t> chunk = laz::testing::EncodePoint10Chunk(records.data(), n);
    std::vector<uint8_t> decoded(records.size(), 0xAB);
    DecodeLazChunk(Point10Info(50000), chunk.data(), chunk.size(), n, decoded.data(), "chunk");
    EXPECT_EQ(decoded, records);
    if (n > 1000) EXPECT_LT(chunk.size(), records.size() / 2) << "a compression worth the name";
  }
}

TEST(LazRoundTrip, ChunkTablesOfFixedAndVariableChunks) {
  const std::vector<uint32_t> bytes = {51234, 49876, 3, 120000, 0, 77};
  const std::vector<uint32_t> points = {50000, 49000, 1, 50000, 0, 12};
  std::vector<uint8_t> t = laz::testing::EncodeChunkTable(bytes, nullptr);
  LazChunkTable fixed = DecodeLazChunkTable(t.data(), t.size(), false, "table");
  EXPECT_EQ(fixed.bytes, std::vector<uint64_t>(bytes.begin(), bytes.end()));
  EXPECT_TRUE(fixed.points.empty());
  t = laz::testing::EncodeChunkTable(bytes, &points);
  const LazChunkTable variable = DecodeLazChunkTable(t.data(), t.size(), true, "table");
  EXPECT_EQ(variable.bytes, std::vector<uint64_t>(bytes.begin(), bytes.end()));
  EXPECT_EQ(variable.points, std::vector<uint64_t>(points.begin(), points.end()));
}

TEST(LazRoundTrip, ChunkedFileReadsAsItsLasTwinWithOneAndTwoThreads) {
  const testing::ScratchDir dir;
  const size_t n = 3500;
  const std::vector<uint8_t> records = MakeRecords(n, 42);
  LasHeader h;
  h.point_format = 0;
  h.record_length = 20;
  h.point_count = n;
  h.header_size = 227;
  h.offset_to_point_data = 227;
  h.scale = {0.01, 0.01, 0.01};
  h.offset = {600000, 6800000, 0};
  h.min = {-1e9, -1e9, -1e9};
  h.max = {1e9, 1e9, 1e9};
  const std::vector<uint8_t> header = EncodeLasHeader(h);
  ASSERT_EQ(header.size(), 227u);
  auto write = [&](const std::string& name, const std::vector<uint8_t>& bytes) {
    const std::string path = dir.Path(name);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return path;
  };
  std::vector<uint8_t> las = header;
  las.insert(las.end(), records.begin(), records.end());
  const std::string las_path = write("twin.las", las);
  const std::string laz_path = write("twin.laz", laz::testing::EncodeLazFormat0(records, 1000, header));
  auto read = [](const std::string& path, int threads) {
    LasReader r(path, threads);
    PointCloud all;
    PointChunk c;
    while (r.Next(777, &c)) all.Append(c);
    return all;
  };
  const PointCloud want = read(las_path, 1);
  ASSERT_EQ(want.Size(), n);
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const PointCloud got = read(laz_path, threads);
    ASSERT_EQ(got.Size(), n);
    EXPECT_EQ(got.x, want.x);
    EXPECT_EQ(got.y, want.y);
    EXPECT_EQ(got.z, want.z);
    EXPECT_EQ(got.intensity, want.intensity);
    EXPECT_EQ(got.classification, want.classification);
    EXPECT_EQ(got.return_number, want.return_number);
    EXPECT_EQ(got.number_of_returns, want.number_of_returns);
  }
}

TEST(LazRoundTrip, CorruptChunksAreInputErrorsNotCrashes) {
  const size_t n = 2000;
  const std::vector<uint8_t> records = MakeRecords(n, 3);
  std::vector<uint8_t> chunk = laz::testing::EncodePoint10Chunk(records.data(), n);
  std::vector<uint8_t> decoded(records.size());
  // Cut short: the decoder runs out of bytes.
  EXPECT_INPUT_ERROR(DecodeLazChunk(Point10Info(50000), chunk.data(), chunk.size() / 2, n, decoded.data(), "cut"),
                     "cut");
  // Bytes flipped in the middle decode to other records (LAZ has no checksum), never to a crash.
  for (size_t i = chunk.size() / 3; i < chunk.size() / 3 + 64; ++i) chunk[i] ^= 0x5A;
  try {
    DecodeLazChunk(Point10Info(50000), chunk.data(), chunk.size(), n, decoded.data(), "flipped");
    EXPECT_NE(decoded, records);
  } catch (const InputError&) {
  }
}

}  // namespace
}  // namespace dimkit::io
