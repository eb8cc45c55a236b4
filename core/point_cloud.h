// Point clouds in memory and as streams.
//
// A PointStream hands out chunks of points so that a billion-point Lidar file goes through the
// GT pipeline in bounded memory; io/ implements it for LAS/PLY/PCD/XYZ, MemoryPointStream serves
// clouds already in memory (synthetic scenes, tests). Coordinates are world metres in double:
// projected CRS coordinates reach 1e6-1e7 m and float would lose centimetres.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dimkit {

// Structure of arrays; every vector has Size() entries.
struct PointChunk {
  std::vector<double> x, y, z;
  std::vector<uint16_t> intensity;
  std::vector<uint8_t> classification;    // ASPRS class (LAS 1.4 numbering); 0 when unknown
  std::vector<uint8_t> return_number;     // 1-based; 0 when unknown
  std::vector<uint8_t> number_of_returns;

  size_t Size() const { return x.size(); }
  void Clear();
  void Resize(size_t n);
  void Reserve(size_t n);
  void Append(const PointChunk& other);
  void PushBack(double px, double py, double pz, uint8_t cls = 0, uint8_t ret = 1,
                uint8_t nret = 1, uint16_t inten = 0);
};

using PointCloud = PointChunk;

class PointStream {
 public:
  virtual ~PointStream() = default;
  // Fills *chunk with up to max_points points (replacing its content). Returns false, with an
  // empty chunk, when the stream is exhausted.
  virtual bool Next(size_t max_points, PointChunk* chunk) = 0;
  // Number of points the stream will deliver in total, when known (LAS header), else -1.
  virtual int64_t ExpectedCount() const { return -1; }
  // Name for messages (usually the file path).
  virtual std::string Name() const = 0;
};

class MemoryPointStream : public PointStream {
 public:
  explicit MemoryPointStream(const PointCloud* cloud, std::string name = "memory")
      : cloud_(cloud), name_(std::move(name)) {}
  bool Next(size_t max_points, PointChunk* chunk) override;
  int64_t ExpectedCount() const override { return static_cast<int64_t>(cloud_->Size()); }
  std::string Name() const override { return name_; }

 private:
  const PointCloud* cloud_;
  std::string name_;
  size_t position_ = 0;
};

// Bounds of a stream, computed from the points themselves.
struct CloudSummary {
  uint64_t points = 0;
  double min[3] = {0, 0, 0};
  double max[3] = {0, 0, 0};
};
CloudSummary Summarise(PointStream* stream, size_t chunk_points = 1 << 20);

}  // namespace dimkit
