#include "eval/dsm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/counting_sort.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/statistics.h"

namespace dimkit::eval {

CellStatistic ParseCellStatistic(const std::string& name, const std::string& flag) {
  if (name == "median") return CellStatistic::kMedian;
  if (name == "max") return CellStatistic::kMax;
  if (name == "min") return CellStatistic::kMin;
  if (name == "mean") return CellStatistic::kMean;
  throw InputError(flag + ": expected median, max, min or mean, got '" + name + "'");
}

const char* CellStatisticName(CellStatistic s) {
  switch (s) {
    case CellStatistic::kMedian: return "median";
    case CellStatistic::kMax: return "max";
    case CellStatistic::kMin: return "min";
    case CellStatistic::kMean: return "mean";
  }
  return "?";
}

DsmRasterizer::DsmRasterizer(const MapGrid& grid, CellStatistic statistic) : grid_(grid), statistic_(statistic) {
  DIMKIT_REQUIRE(grid.width > 0 && grid.height > 0, "DSM grid: empty (", grid.width, " x ", grid.height, ")");
  DIMKIT_REQUIRE(grid.Cells() < std::numeric_limits<uint32_t>::max(), "DSM grid: ", grid.Cells(),
                 " cells is more than 2^32 - 1: cut the area into tiles");
  if (statistic_ != CellStatistic::kMedian) {
    const size_t n = static_cast<size_t>(grid.Cells());
    const float init = statistic_ == CellStatistic::kMax ? -std::numeric_limits<float>::infinity()
                                                         : std::numeric_limits<float>::infinity();
    ResizeHuge(&acc_, n, Cell{init, 0.f, 0.f, 0});  // transparent huge pages: fewer TLB misses
  }
}

inline void DsmRasterizer::AddOne(int64_t cell, double z) {
  ++inside_;
  if (statistic_ == CellStatistic::kMedian) {
    cells_.push_back(static_cast<uint32_t>(cell));
    values_.push_back(static_cast<float>(z));
    return;
  }
  const float v = static_cast<float>(z);
  Cell& c = acc_[cell];
  if (statistic_ == CellStatistic::kMax) c.best = std::max(c.best, v);
  else if (statistic_ == CellStatistic::kMin) c.best = std::min(c.best, v);
  // Welford: the spread of a cell whose heights are ~1e3 m stays exact to ~1e-4 m in float.
  const uint32_t k = ++c.n;
  const float d = v - c.mean;
  c.mean += d / static_cast<float>(k);
  c.m2 += d * (v - c.mean);
}

size_t DsmRasterizer::Add(const double* x, const double* y, const double* z, size_t n) {
  return AddPoints(n, [&](size_t i, double* px, double* py, double* pz) { *px = x[i], *py = y[i], *pz = z[i]; });
}

size_t DsmRasterizer::AddInterleaved(const double* xyz, size_t n) {
  return AddPoints(n, [&](size_t i, double* px, double* py, double* pz) {
    *px = xyz[3 * i], *py = xyz[3 * i + 1], *pz = xyz[3 * i + 2];
  });
}

template <class Get>
size_t DsmRasterizer::AddPoints(size_t n, Get get) {
  const uint64_t before = inside_;
  seen_ += n;
  // Cells of a block of points first, then the updates with the record a dozen points ahead
  // prefetched: points reach a cell in no order (tiles, scan lines across a large grid), and a
  // cache miss per point was two thirds of `dsm --lidar`'s time.
  constexpr size_t kBlock = 4096, kAhead = 12;
  int64_t cells[kBlock];
  double zs[kBlock];
  for (size_t b = 0; b < n; b += kBlock) {
    const size_t m = std::min(kBlock, n - b);
    for (size_t i = 0; i < m; ++i) {
      double px, py, pz;
      get(b + i, &px, &py, &pz);
      zs[i] = pz;
      cells[i] = std::isfinite(pz) ? grid_.CellOf(px, py) : -1;
    }
    if (statistic_ == CellStatistic::kMedian) {
      for (size_t i = 0; i < m; ++i)
        if (cells[i] >= 0) AddOne(cells[i], zs[i]);
      continue;
    }
    for (size_t i = 0; i < m; ++i) {
      if (i + kAhead < m && cells[i + kAhead] >= 0) __builtin_prefetch(&acc_[cells[i + kAhead]], 1);
      if (cells[i] >= 0) AddOne(cells[i], zs[i]);
    }
  }
  return static_cast<size_t>(inside_ - before);
}

DsmRasters DsmRasterizer::Finish() {
  DsmRasters out;
  out.grid = grid_;
  const int w = grid_.width, h = grid_.height;
  out.height = RasterF(w, h, kInvalidDepth);
  out.count = RasterF(w, h, 0.f);
  out.spread = RasterF(w, h, kInvalidDepth);
  const GeoReference geo = grid_.Geo();
  out.height.SetGeo(geo);
  out.count.SetGeo(geo);
  out.spread.SetGeo(geo);
  const size_t ncells = static_cast<size_t>(grid_.Cells());
  if (statistic_ == CellStatistic::kMedian) {
    std::vector<uint32_t> order;
    std::vector<size_t> start;
    StableCountingSort(cells_.size(), static_cast<uint32_t>(ncells), [&](size_t i) { return cells_[i]; }, &order,
                       &start);
    std::vector<uint32_t>().swap(cells_);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ncells, 4096), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<float> v;
      for (size_t c = r.begin(); c < r.end(); ++c) {
        const size_t a = start[c], b = start[c + 1];
        if (a == b) continue;
        v.clear();
        double sum = 0;
        for (size_t k = a; k < b; ++k) {
          v.push_back(values_[order[k]]);
          sum += v.back();
        }
        const size_t n = v.size();
        const double mean = sum / n;
        double ss = 0;
        for (float x : v) ss += (x - mean) * (x - mean);
        out.height.Data()[c] = static_cast<float>(MedianInPlace(&v));
        out.count.Data()[c] = static_cast<float>(n);
        out.spread.Data()[c] = static_cast<float>(std::sqrt(ss / n));
      }
    });
    std::vector<float>().swap(values_);
  } else {
    tbb::parallel_for(size_t{0}, ncells, [&](size_t i) {
      const Cell& c = acc_[i];
      if (c.n == 0) return;
      out.height.Data()[i] = statistic_ == CellStatistic::kMean ? c.mean : c.best;
      out.count.Data()[i] = static_cast<float>(c.n);
      out.spread.Data()[i] = std::sqrt(std::max(0.f, c.m2) / c.n);
    });
    std::vector<Cell>().swap(acc_);
  }
  inside_ = seen_ = 0;
  return out;
}

DsmRasters RasterizeNaive(const MapGrid& grid, CellStatistic statistic, const std::vector<double>& x,
                          const std::vector<double>& y, const std::vector<double>& z) {
  std::map<std::pair<int, int>, std::vector<double>> cells;
  for (size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(z[k]) || !std::isfinite(x[k]) || !std::isfinite(y[k])) continue;
    // Cell (i, j) covers [x0 + i r, x0 + (i + 1) r) x (y0 - (j + 1) r, y0 - j r].
    const int i = static_cast<int>(std::floor((x[k] - grid.x0) / grid.resolution));
    const int j = static_cast<int>(std::floor((grid.y0 - y[k]) / grid.resolution));
    if (i < 0 || j < 0 || i >= grid.width || j >= grid.height) continue;
    cells[{i, j}].push_back(static_cast<float>(z[k]));
  }
  DsmRasters out;
  out.grid = grid;
  out.height = RasterF(grid.width, grid.height, kInvalidDepth);
  out.count = RasterF(grid.width, grid.height, 0.f);
  out.spread = RasterF(grid.width, grid.height, kInvalidDepth);
  for (auto& [ij, v] : cells) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    double value = 0, mean = 0, ss = 0;
    for (double a : v) mean += a / n;
    for (double a : v) ss += (a - mean) * (a - mean);
    switch (statistic) {
      case CellStatistic::kMedian: value = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]); break;
      case CellStatistic::kMax: value = v.back(); break;
      case CellStatistic::kMin: value = v.front(); break;
      case CellStatistic::kMean: value = mean; break;
    }
    out.height.At(ij.first, ij.second) = static_cast<float>(value);
    out.count.At(ij.first, ij.second) = static_cast<float>(n);
    out.spread.At(ij.first, ij.second) = static_cast<float>(std::sqrt(ss / n));
  }
  return out;
}

PointFilter::Return PointFilter::ParseReturn(const std::string& s, const std::string& flag) {
  if (s == "any") return Return::kAny;
  if (s == "first") return Return::kFirst;
  if (s == "last") return Return::kLast;
  throw InputError(flag + ": expected any, first or last, got '" + s + "'");
}

bool PointFilter::Keep(uint8_t cls, uint8_t ret, uint8_t nret) const {
  if (!classes.empty()) {
    if (std::find(classes.begin(), classes.end(), static_cast<int>(cls)) == classes.end()) return false;
  } else if (drop_noise && (cls == 7 || cls == 18)) {
    return false;
  }
  // Unknown return numbers (0) pass: formats without them (PLY, XYZ) hold one return a pulse.
  if (returns == Return::kFirst && ret > 1) return false;
  if (returns == Return::kLast && ret != 0 && nret != 0 && ret != nret) return false;
  return true;
}

size_t FilterChunk(const PointFilter& f, PointChunk* c) {
  if (f.classes.empty() && !f.drop_noise && f.returns == PointFilter::Return::kAny) return c->Size();
  const size_t n = c->Size();
  const bool has_cls = c->classification.size() == n, has_ret = c->return_number.size() == n,
             has_nret = c->number_of_returns.size() == n, has_int = c->intensity.size() == n;
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!f.Keep(has_cls ? c->classification[i] : 0, has_ret ? c->return_number[i] : 0,
                has_nret ? c->number_of_returns[i] : 0))
      continue;
    c->x[k] = c->x[i];
    c->y[k] = c->y[i];
    c->z[k] = c->z[i];
    if (has_cls) c->classification[k] = c->classification[i];
    if (has_ret) c->return_number[k] = c->return_number[i];
    if (has_nret) c->number_of_returns[k] = c->number_of_returns[i];
    if (has_int) c->intensity[k] = c->intensity[i];
    ++k;
  }
  c->x.resize(k);
  c->y.resize(k);
  c->z.resize(k);
  if (has_cls) c->classification.resize(k);
  if (has_ret) c->return_number.resize(k);
  if (has_nret) c->number_of_returns.resize(k);
  if (has_int) c->intensity.resize(k);
  return k;
}

double PointSpacing(double points, double area) {
  return points > 0 && area > 0 ? std::sqrt(area / points) : 0;
}

double DsmCellSize(double gsd, double spacing) { return std::max(2 * gsd, 1.5 * spacing); }

int64_t FillSmallHoles(RasterF* height, int max_gap) {
  DIMKIT_REQUIRE(max_gap >= 0, "--fill: expected a gap of 0 or more cells, got ", max_gap);
  if (max_gap == 0) return 0;
  const int w = height->Width(), h = height->Height();
  std::vector<int32_t> label(static_cast<size_t>(w) * h, -1);
  std::vector<size_t> stack, members;
  int64_t filled = 0;
  RasterF& H = *height;
  std::vector<std::pair<size_t, float>> fills;
  for (size_t seed = 0; seed < label.size(); ++seed) {
    if (IsValid(H.Data()[seed]) || label[seed] >= 0) continue;
    // One 4-connected hole: its extent and whether it reaches the border.
    members.clear();
    stack.assign(1, seed);
    label[seed] = 1;
    int min_i = w, max_i = -1, min_j = h, max_j = -1;
    bool border = false;
    while (!stack.empty()) {
      const size_t p = stack.back();
      stack.pop_back();
      members.push_back(p);
      const int i = static_cast<int>(p % w), j = static_cast<int>(p / w);
      min_i = std::min(min_i, i), max_i = std::max(max_i, i), min_j = std::min(min_j, j), max_j = std::max(max_j, j);
      if (i == 0 || j == 0 || i == w - 1 || j == h - 1) border = true;
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int a = i + di[k], b = j + dj[k];
        if (a < 0 || b < 0 || a >= w || b >= h) continue;
        const size_t q = static_cast<size_t>(b) * w + a;
        if (label[q] < 0 && !IsValid(H.Data()[q])) {
          label[q] = 1;
          stack.push_back(q);
        }
      }
    }
    if (border || max_i - min_i + 1 > max_gap || max_j - min_j + 1 > max_gap) continue;
    fills.clear();
    for (size_t p : members) {
      const int i = static_cast<int>(p % w), j = static_cast<int>(p / w);
      // The first valid cell each way along a line: steps and value, or 0 steps when none.
      auto first = [&](int di, int dj, float* v) {
        for (int s = 1; s <= max_gap + 1; ++s) {
          const int a = i + s * di, b = j + s * dj;
          if (a < 0 || b < 0 || a >= w || b >= h) return 0;
          if (IsValid(H.At(a, b))) {
            *v = H.At(a, b);
            return s;
          }
        }
        return 0;
      };
      // Along the row, the column and both diagonals: linear between the two sides (exact on a
      // plane), the lines weighted by 1 / span^2.
      double sw = 0, sv = 0;
      const int lines[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
      for (const auto& l : lines) {
        float v1 = 0, v2 = 0;
        const int s1 = first(l[0], l[1], &v1), s2 = first(-l[0], -l[1], &v2);
        if (!s1 || !s2) continue;
        const double span = (s1 + s2) * std::hypot(l[0], l[1]);
        sw += 1 / (span * span);
        sv += (v1 * s2 + v2 * s1) / static_cast<double>(s1 + s2) / (span * span);
      }
      if (sw > 0) fills.emplace_back(p, static_cast<float>(sv / sw));
    }
    // Written after the whole hole is read, so a filled cell never feeds its neighbours.
    for (auto& [p, v] : fills) H.Data()[p] = v;
    filled += static_cast<int64_t>(fills.size());
  }
  return filled;
}

size_t LiftDepthMap(const Camera& camera, const RasterF& values, std::vector<double>* xyz) {
  DIMKIT_REQUIRE(values.Width() == camera.Width() && values.Height() == camera.Height(), "the map is ",
                 values.Width(), " x ", values.Height(), " but its camera's image is ", camera.Width(), " x ",
                 camera.Height());
  const int w = values.Width(), h = values.Height();
  std::vector<size_t> row_start(h + 1, 0);
  for (int v = 0; v < h; ++v) {
    size_t n = 0;
    const float* r = values.Row(v);
    for (int u = 0; u < w; ++u) n += IsValid(r[u]);
    row_start[v + 1] = row_start[v] + n;
  }
  const size_t base = xyz->size(), total = row_start[h];
  xyz->resize(base + 3 * total);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& rows) {
    std::vector<double> uvd;
    for (int v = rows.begin(); v < rows.end(); ++v) {
      uvd.clear();
      const float* r = values.Row(v);
      for (int u = 0; u < w; ++u)
        if (IsValid(r[u])) uvd.insert(uvd.end(), {static_cast<double>(u), static_cast<double>(v), double{r[u]}});
      if (!uvd.empty()) camera.UnprojectBatch(uvd.data(), uvd.size() / 3, xyz->data() + base + 3 * row_start[v]);
    }
  });
  return total;
}

void SlopeAspect(const RasterF& z, double res, RasterF* slope_deg, RasterF* aspect_rad) {
  const int w = z.Width(), h = z.Height();
  *slope_deg = RasterF(w, h, kInvalidDepth);
  *aspect_rad = RasterF(w, h, kInvalidDepth);
  tbb::parallel_for(1, std::max(1, h - 1), [&](int j) {
    for (int i = 1; i < w - 1; ++i) {
      const float a = z.At(i - 1, j - 1), b = z.At(i, j - 1), c = z.At(i + 1, j - 1);
      const float d = z.At(i - 1, j), f = z.At(i + 1, j);
      const float g = z.At(i - 1, j + 1), hh = z.At(i, j + 1), k = z.At(i + 1, j + 1);
      if (!(IsValid(a) && IsValid(b) && IsValid(c) && IsValid(d) && IsValid(z.At(i, j)) && IsValid(f) &&
            IsValid(g) && IsValid(hh) && IsValid(k)))
        continue;
      // Horn (1981): east and north gradients (rows go south, so north is j - 1).
      const double dzdx = ((c + 2.0 * f + k) - (a + 2.0 * d + g)) / (8 * res);
      const double dzdy = ((a + 2.0 * b + c) - (g + 2.0 * hh + k)) / (8 * res);
      const double grad = std::hypot(dzdx, dzdy);
      slope_deg->At(i, j) = static_cast<float>(std::atan(grad) * 180 / M_PI);
      // Downhill is -gradient; its bearing clockwise from north is atan2(east, north).
      double asp = std::atan2(-dzdx, -dzdy);
      if (asp < 0) asp += 2 * M_PI;
      aspect_rad->At(i, j) = static_cast<float>(asp);
    }
  });
}

}  // namespace dimkit::eval
