#include "core/point_cloud.h"

#include <algorithm>
#include <limits>

namespace dimkit {

void PointChunk::Clear() { Resize(0); }

void PointChunk::Resize(size_t n) {
  x.resize(n); y.resize(n); z.resize(n);
  intensity.resize(n); classification.resize(n);
  return_number.resize(n); number_of_returns.resize(n);
}

void PointChunk::Reserve(size_t n) {
  x.reserve(n); y.reserve(n); z.reserve(n);
  intensity.reserve(n); classification.reserve(n);
  return_number.reserve(n); number_of_returns.reserve(n);
}

void PointChunk::Append(const PointChunk& o) {
  auto cat = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  cat(x, o.x); cat(y, o.y); cat(z, o.z);
  cat(intensity, o.intensity); cat(classification, o.classification);
  cat(return_number, o.return_number); cat(number_of_returns, o.number_of_returns);
}

void PointChunk::PushBack(double px, double py, double pz, uint8_t cls, uint8_t ret,
                          uint8_t nret, uint16_t inten) {
  x.push_back(px); y.push_back(py); z.push_back(pz);
  classification.push_back(cls); return_number.push_back(ret);
  number_of_returns.push_back(nret); intensity.push_back(inten);
}

bool MemoryPointStream::Next(size_t max_points, PointChunk* chunk) {
  const size_t n = std::min(max_points, cloud_->Size() - position_);
  chunk->Resize(n);
  if (n == 0) return false;
  auto copy = [&](auto& dst, const auto& src) {
    std::copy(src.begin() + position_, src.begin() + position_ + n, dst.begin());
  };
  copy(chunk->x, cloud_->x); copy(chunk->y, cloud_->y); copy(chunk->z, cloud_->z);
  copy(chunk->intensity, cloud_->intensity);
  copy(chunk->classification, cloud_->classification);
  copy(chunk->return_number, cloud_->return_number);
  copy(chunk->number_of_returns, cloud_->number_of_returns);
  position_ += n;
  return true;
}

CloudSummary Summarise(PointStream* stream, size_t chunk_points) {
  CloudSummary s;
  for (int k = 0; k < 3; ++k) {
    s.min[k] = std::numeric_limits<double>::infinity();
    s.max[k] = -std::numeric_limits<double>::infinity();
  }
  PointChunk chunk;
  while (stream->Next(chunk_points, &chunk)) {
    const std::vector<double>* axes[3] = {&chunk.x, &chunk.y, &chunk.z};
    for (int k = 0; k < 3; ++k) {
      const auto [lo, hi] = std::minmax_element(axes[k]->begin(), axes[k]->end());
      s.min[k] = std::min(s.min[k], *lo);
      s.max[k] = std::max(s.max[k], *hi);
    }
    s.points += chunk.Size();
  }
  if (s.points == 0)
    for (int k = 0; k < 3; ++k) s.min[k] = s.max[k] = 0;
  return s;
}

}  // namespace dimkit
