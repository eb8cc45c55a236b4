#include "eval/metrics.h"

#include <sys/mman.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <tbb/parallel_for.h>

#include "core/statistics.h"

#include "core/error.h"
#include "core/memory.h"

namespace dimkit::eval {

void CleanRaster(RasterF* raster, double scale, bool zero_invalid) {
  for (float& v : raster->Vector()) v = CleanValue(v, scale, zero_invalid);
}

namespace {

// Running sums for one mask.
struct Accumulator {
  int64_t n_e = 0, n_pred = 0;
  std::vector<int64_t> within;      // per multiplier
  std::vector<int64_t> histogram;
  double sum_abs = 0, sum = 0, sum2 = 0;
  // e over I, for the two medians. float32: half the fresh memory of double (page faults are
  // what a 1e8-pixel evaluation spends its time on); the rounding moves a median by at most
  // half a float ulp (~3e-8 relative). All sums are taken in double from the exact e.
  std::vector<float> errors;

  void Init(const EvalOptions& o, size_t bins) {
    within.assign(o.multipliers.size(), 0);
    histogram.assign(bins, 0);
  }
};

Metrics Finish(Accumulator& a, double bin_width) {
  Metrics m;
  m.n_evaluated = a.n_e;
  m.n_predicted = a.n_pred;
  m.n_inliers = static_cast<int64_t>(a.errors.size());
  m.bin_width = bin_width;
  m.histogram = a.histogram;
  const double ne = static_cast<double>(a.n_e);
  for (int64_t w : a.within) m.d.push_back(100.0 * w / ne);
  m.completeness = 100.0 * m.n_inliers / ne;
  m.coverage = 100.0 * a.n_pred / ne;
  int64_t running = 0;
  for (int64_t c : a.histogram) {
    running += c;
    m.cumulative.push_back(100.0 * running / ne);
  }
  if (m.n_inliers > 0) {
    const double ni = static_cast<double>(m.n_inliers);
    m.mae = a.sum_abs / ni;
    m.bias = a.sum / ni;
    m.rmse = std::sqrt(a.sum2 / ni);
    // Population variances from the double sums; |e| < t keeps the cancellation negligible
    // (relative error ~ 1e-16 (t / sigma)^2).
    m.sigma = std::sqrt(std::max(0.0, a.sum2 / ni - *m.bias * *m.bias));
    m.sigma_abs = std::sqrt(std::max(0.0, a.sum2 / ni - *m.mae * *m.mae));
    std::vector<float>& e = a.errors;
    const double med = MedianInPlace(&e);
    m.median = med;
    for (float& x : e) x = static_cast<float>(std::abs(x - med));
    m.nmad = 1.4826 * MedianInPlace(&e);
    std::vector<float>().swap(e);
  }
  return m;
}

size_t BinCount(const EvalOptions& o) {
  const double w = o.gsd / 4;
  return static_cast<size_t>(std::ceil(o.threshold / w - 1e-9));
}

}  // namespace

void EvalOptions::Check() const {
  DIMKIT_REQUIRE(gsd > 0 && std::isfinite(gsd), "--gsd: expected a positive number, got ", gsd);
  DIMKIT_REQUIRE(threshold > 0 && std::isfinite(threshold),
                 "--threshold: expected a positive number, got ", threshold);
  DIMKIT_REQUIRE(!multipliers.empty(), "--multipliers: expected at least one value");
  for (double x : multipliers)
    DIMKIT_REQUIRE(x > 0 && std::isfinite(x), "--multipliers: expected positive numbers, got ", x);
  DIMKIT_REQUIRE(gt_scale > 0 && pred_scale > 0, "--gt-scale/--pred-scale: expected positive numbers");
  DIMKIT_REQUIRE(threshold / (gsd / 4) <= 4e6, "--threshold ", threshold, " over bins of gsd/4 = ",
                 gsd / 4, " gives more than 4 million histogram bins; check --gsd");
  DIMKIT_REQUIRE(block_rows > 0, "block_rows must be positive");
}

std::string MultiplierKey(double x) {
  // Shortest decimal form that reads back as x ("1", "1.5", "0.25", "10").
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);
  return std::string(buf, r.ptr);
}

EvalResult Evaluate(RasterSource& pred, RasterSource& gt, const std::vector<NamedMask>& masks_in,
                    const EvalOptions& o) {
  o.Check();
  DIMKIT_REQUIRE(pred.Width() == gt.Width() && pred.Height() == gt.Height(), pred.Name(), " is ",
                 pred.Width(), "x", pred.Height(), " but ", gt.Name(), " is ", gt.Width(), "x",
                 gt.Height(), ": sizes must match");
  std::vector<NamedMask> masks = masks_in;
  if (masks.empty()) masks.push_back({"all", nullptr});
  for (const NamedMask& m : masks)
    if (m.source)
      DIMKIT_REQUIRE(m.source->Width() == gt.Width() && m.source->Height() == gt.Height(), "mask '",
                     m.name, "' (", m.source->Name(), ") is ", m.source->Width(), "x",
                     m.source->Height(), " but ", gt.Name(), " is ", gt.Width(), "x", gt.Height());
  const int w = gt.Width(), h = gt.Height();
  const size_t bins = BinCount(o);
  const double bin_width = o.gsd / 4;
  std::vector<Accumulator> acc(masks.size());
  for (auto& a : acc) a.Init(o, bins);
  std::vector<double> limits;
  for (double x : o.multipliers) limits.push_back(x * o.gsd);

  // Each block is split into a fixed number of parts processed in parallel, each with its own
  // partial sums, merged in part order: the result is bit-identical whatever the core count.
  constexpr int kParts = 8;
  const int block = std::min(std::max(o.block_rows, kParts), h);
  const size_t total = static_cast<size_t>(w) * h;
  // Capacity for every pixel up front: appends never reallocate, and untouched capacity costs
  // no memory (pages are only mapped when written).
  for (auto& a : acc) {
    a.errors.reserve(total);
    AdviseHugePages(a.errors.data(), total * sizeof(float));
  }
  std::vector<float> p(static_cast<size_t>(block) * w), g(p.size());
  std::vector<std::vector<float>> mk(masks.size());
  for (size_t k = 0; k < masks.size(); ++k)
    if (masks[k].source) mk[k].resize(p.size());
  std::vector<std::vector<Accumulator>> part(kParts, std::vector<Accumulator>(masks.size()));
  for (int row = 0; row < h; row += block) {
    const int rows = std::min(block, h - row);
    pred.ReadRows(row, rows, p.data());
    gt.ReadRows(row, rows, g.data());
    for (size_t k = 0; k < masks.size(); ++k)
      if (masks[k].source) masks[k].source->ReadRows(row, rows, mk[k].data());
    const size_t n = static_cast<size_t>(rows) * w;
    tbb::parallel_for(0, kParts, [&](int q) {
      const size_t begin = n * q / kParts, end = n * (q + 1) / kParts;
      for (size_t i = begin; i < end; ++i) {
        p[i] = CleanValue(p[i], o.pred_scale, o.zero_invalid);
        g[i] = CleanValue(g[i], o.gt_scale, o.zero_invalid);
      }
      for (size_t k = 0; k < masks.size(); ++k) {
        Accumulator& a = part[q][k];
        a.Init(o, bins);
        a.n_e = a.n_pred = 0;
        a.sum_abs = a.sum = a.sum2 = 0;
        a.errors.clear();
        const float* m = masks[k].source ? mk[k].data() : nullptr;
        for (size_t i = begin; i < end; ++i) {
          if (!std::isfinite(g[i])) continue;
          if (m && !(m[i] >= o.mask_min)) continue;  // NaN mask values are not used
          ++a.n_e;
          if (!std::isfinite(p[i])) continue;
          ++a.n_pred;
          const double e = static_cast<double>(p[i]) - static_cast<double>(g[i]);
          const double ae = std::abs(e);
          for (size_t x = 0; x < limits.size(); ++x) a.within[x] += ae <= limits[x];
          if (ae < o.threshold) {
            a.sum_abs += ae;
            a.sum += e;
            a.sum2 += e * e;
            a.errors.push_back(static_cast<float>(e));
            ++a.histogram[std::min(bins - 1, static_cast<size_t>(ae / bin_width))];
          }
        }
      }
    });
    for (int q = 0; q < kParts; ++q)
      for (size_t k = 0; k < masks.size(); ++k) {
        Accumulator& a = acc[k];
        const Accumulator& b = part[q][k];
        a.n_e += b.n_e;
        a.n_pred += b.n_pred;
        a.sum_abs += b.sum_abs;
        a.sum += b.sum;
        a.sum2 += b.sum2;
        for (size_t x = 0; x < a.within.size(); ++x) a.within[x] += b.within[x];
        for (size_t x = 0; x < bins; ++x) a.histogram[x] += b.histogram[x];
        a.errors.insert(a.errors.end(), b.errors.begin(), b.errors.end());
      }
  }
  EvalResult result;
  for (size_t k = 0; k < masks.size(); ++k) {
    DIMKIT_REQUIRE(acc[k].n_e > 0, "no evaluated pixel",
                   masks[k].source ? StrCat(" in mask '", masks[k].name, "' (", masks[k].source->Name(), ")") : "",
                   ": the ground truth ", gt.Name(), " has no valid pixel there");
    result.by_mask.emplace_back(masks[k].name, Finish(acc[k], bin_width));
  }
  return result;
}

Metrics EvaluateNaive(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>* mask, const EvalOptions& o) {
  // Straight from the definitions: E, e, I; sorted copies for the medians.
  std::vector<double> errors;
  int64_t ne = 0, npred = 0;
  std::vector<int64_t> within(o.multipliers.size(), 0);
  for (size_t i = 0; i < gt.size(); ++i) {
    const float g = CleanValue(gt[i], o.gt_scale, o.zero_invalid);
    const float p = CleanValue(pred[i], o.pred_scale, o.zero_invalid);
    if (!std::isfinite(g) || (mask && !((*mask)[i] >= o.mask_min))) continue;
    ++ne;
    if (!std::isfinite(p)) continue;
    ++npred;
    const double e = static_cast<double>(p) - g;
    for (size_t x = 0; x < o.multipliers.size(); ++x) within[x] += std::abs(e) <= o.multipliers[x] * o.gsd;
    if (std::abs(e) < o.threshold) errors.push_back(e);
  }
  Metrics m;
  m.n_evaluated = ne;
  m.n_predicted = npred;
  m.n_inliers = static_cast<int64_t>(errors.size());
  if (ne == 0) return m;
  for (int64_t c : within) m.d.push_back(100.0 * c / ne);
  m.completeness = 100.0 * m.n_inliers / ne;
  m.coverage = 100.0 * npred / ne;
  const double n = static_cast<double>(errors.size());
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t k = v.size();
    return k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
  };
  if (!errors.empty()) {
    double s = 0, sa = 0;
    for (double e : errors) { s += e; sa += std::abs(e); }
    m.bias = s / n;
    m.mae = sa / n;
    double v = 0, va = 0, q = 0;
    for (double e : errors) {
      v += (e - *m.bias) * (e - *m.bias);
      va += (std::abs(e) - *m.mae) * (std::abs(e) - *m.mae);
      q += e * e;
    }
    m.sigma = std::sqrt(v / n);
    m.sigma_abs = std::sqrt(va / n);
    m.rmse = std::sqrt(q / n);
    m.median = median(errors);
    std::vector<double> dev;
    for (double e : errors) dev.push_back(std::abs(e - *m.median));
    m.nmad = 1.4826 * median(dev);
  }
  return m;
}

nlohmann::json Metrics::ToJson(const EvalOptions& o) const {
  using nlohmann::json;
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json j;
  j["mae"] = opt(mae);
  j["sigma"] = opt(sigma);
  j["sigma_abs"] = opt(sigma_abs);
  j["bias"] = opt(bias);
  j["median"] = opt(median);
  j["nmad"] = opt(nmad);
  j["rmse"] = opt(rmse);
  for (size_t x = 0; x < o.multipliers.size(); ++x) j["d_" + MultiplierKey(o.multipliers[x])] = d[x];
  j["completeness"] = completeness;
  j["coverage"] = coverage;
  j["n_evaluated"] = n_evaluated;
  j["n_inliers"] = n_inliers;
  j["gsd"] = o.gsd;
  j["inlier_threshold"] = o.threshold;
  return j;
}

nlohmann::json EvalResult::ToJson(const EvalOptions& o, bool named_masks) const {
  nlohmann::json j;
  j["gsd"] = o.gsd;
  j["inlier_threshold"] = o.threshold;
  j["multipliers"] = o.multipliers;
  const Metrics& head = Headline();
  j["metrics"] = head.ToJson(o);
  j["mask"] = by_mask.front().first;
  if (by_mask.size() > 1 || named_masks) {
    nlohmann::json by = nlohmann::json::object();
    for (const auto& [name, m] : by_mask) by[name] = m.ToJson(o);
    j["by_mask"] = by;
  }
  nlohmann::json counts = nlohmann::json::array();
  for (int64_t c : head.histogram) counts.push_back(c);
  j["histogram"] = {{"bin_width", head.bin_width}, {"counts", counts}, {"cumulative", head.cumulative}};
  return j;
}

std::string EvalResult::Brief(const EvalOptions& o) const {
  std::string s;
  for (const auto& [name, m] : by_mask) s += "[" + name + "] " + m.Brief(o);
  return s;
}

std::string Metrics::Brief(const EvalOptions& o) const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(4);
  auto opt = [&](const char* name, const std::optional<double>& v) {
    s << name << " ";
    if (v) s << *v; else s << "null";
    s << "  ";
  };
  opt("mae", mae); opt("sigma", sigma); opt("nmad", nmad); opt("bias", bias); opt("rmse", rmse);
  s << "\n" << std::setprecision(2);
  for (size_t x = 0; x < o.multipliers.size(); ++x)
    s << "d_" << MultiplierKey(o.multipliers[x]) << " " << d[x] << "%  ";
  s << "\ncompleteness " << completeness << "%  coverage " << coverage << "%  evaluated "
    << n_evaluated << "  inliers " << n_inliers << "\n";
  return s.str();
}

}  // namespace dimkit::eval
