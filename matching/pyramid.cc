#include "matching/pyramid.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/progress.h"
#include "matching/cost_filter.h"
#include "matching/sgm.h"
#include "matching/sweep.h"

namespace dimkit::matching {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One pyramid level being solved: where it sits in the pyramid, its size and hypotheses, and
// the report it fills.
struct LevelContext {
  int l = 0;           // 0 = finest; the level runs at scale 2^l
  int levels = 1;
  int width = 0, height = 0;
  Hypotheses hyps;
  bool progress = false;
  Clock::time_point start = Clock::now();
  LevelReport report;

  LevelContext(int level, int level_count, int w, int h, const Hypotheses& hypotheses, bool show)
      : l(level), levels(level_count), width(w), height(h), hyps(hypotheses), progress(show) {
    report.scale = 1 << l;
    report.width = w;
    report.height = h;
    report.hypotheses = hyps.count;
  }
  int Index() const { return levels - 1 - l; }  // 0 = coarsest, as the progress lines count
};

// One level's sweep + SGM + winners; the caller turns indices into values.
struct LevelOutput {
  Winners winners;
  CostVolume aggregated;
};

LevelOutput SolveLevel(LevelContext* level, const RasterF& guide, const std::vector<SweepQuery>& queries,
                       Envelope env, const MatchOptions& options) {
  const int W = level->width, H = level->height, T = options.sweep.tile;
  LevelReport* report = &level->report;
  Progress bar(StrCat("level ", level->Index() + 1, "/", level->levels, " sweep"),
               int64_t((W + T - 1) / T) * ((H + T - 1) / T), level->progress);
  SweepStats stats;
  report->mean_envelope = double(env.Cells()) / (double(W) * H);
  CostVolume cost = PlaneSweep(W, H, queries, level->hyps, std::move(env), options.sweep, &stats, &bar);
  bar.Done();
  report->cost_cells = stats.cost_cells;
  report->volume_cells = stats.volume_cells;
  report->sweep_seconds = stats.seconds;
  const auto t = Clock::now();
  if (options.learned_filter.radius > 0 && !queries.empty() && queries[0].similarity->PointWise())
    cost = FilterCosts(cost, &guide, options.learned_filter);
  CostVolume agg = AggregateSgm(cost, options.sgm.adaptive_p2 ? &guide : nullptr, options.sgm);
  cost = CostVolume();  // release before the winners
  Winners w = SelectWinners(agg, options.sgm.paths, options.sgm);
  report->sgm_seconds = Since(t);
  return {std::move(w), std::move(agg)};
}

int64_t CountValid(const RasterF& r) {
  int64_t n = 0;
  for (float v : r.Vector()) n += IsValid(v);
  return n;
}

RasterF ValuesOf(const RasterF& index, const Hypotheses& hyps) {
  RasterF value(index.Width(), index.Height(), kInvalidDepth);
  for (size_t i = 0; i < value.Size(); ++i) {
    const float idx = index.Data()[i];
    if (IsValid(idx)) value.Data()[i] = static_cast<float>(hyps.Value(idx));
  }
  return value;
}

// Records the level's report; the finest level's values are the result, a coarser level's feed
// the next envelope.
void FinishLevel(LevelContext* level, RasterF value, RasterF confidence, const LevelCallback& on_level,
                 MatchResult* result, RasterF* coarse_value) {
  LevelReport& rep = level->report;
  rep.valid = CountValid(value);
  rep.seconds = Since(level->start);
  result->levels.push_back(rep);
  if (on_level) on_level(level->Index(), level->levels, rep);
  if (level->l == 0) {
    result->value = std::move(value);
    result->confidence = std::move(confidence);
    result->hypotheses = level->hyps;
  } else {
    *coarse_value = std::move(value);
  }
}

// "v02@1/4": what a factory caches an image by.
std::string LevelKey(const std::string& view, int scale) { return StrCat(view, "@1/", scale); }

}  // namespace

nlohmann::json LevelReport::ToJson() const {
  return {{"scale", scale}, {"width", width}, {"height", height}, {"hypotheses", hypotheses},
          {"mean_envelope", mean_envelope}, {"cost_cells", cost_cells},
          {"volume_cells", volume_cells}, {"valid_pixels", valid}, {"lr_rejected", lr_rejected},
          {"sweep_seconds", sweep_seconds}, {"sgm_seconds", sgm_seconds}, {"seconds", seconds}};
}

SimilarityFactory NccFactory(const NccOptions& options) {
  // The reference's window sums are made once per reference image and level, and shared by its
  // queries.
  struct Cache {
    std::string key;
    std::shared_ptr<const NccReference> stats;
  };
  auto cache = std::make_shared<Cache>();
  return [options, cache](int, const LevelImage& ref, const LevelImage& query, int) {
    if (cache->key != ref.key || !cache->stats) {
      cache->stats = std::make_shared<NccReference>(ref.pixels, options);
      cache->key = ref.key;
    }
    return std::make_unique<NccSimilarity>(ref.pixels, cache->stats, query.pixels, options);
  };
}

RasterF DownsampleHalf(const RasterF& in) {
  const int W = in.Width(), H = in.Height(), w = (W + 1) / 2, h = (H + 1) / 2;
  RasterF out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int x0 = 2 * x, y0 = 2 * y, x1 = std::min(W - 1, x0 + 1), y1 = std::min(H - 1, y0 + 1);
      out.At(x, y) = 0.25f * (in.At(x0, y0) + in.At(x1, y0) + in.At(x0, y1) + in.At(x1, y1));
    }
  return out;
}

int EffectiveLevels(int width, int height, const PyramidOptions& options) {
  int levels = options.levels;
  while (levels > 1 && LevelSize(std::min(width, height), 1 << (levels - 1)) < options.min_side)
    --levels;
  return levels;
}

Envelope EnvelopeFromCoarse(const RasterF& coarse, const Hypotheses& fine, int fw, int fh,
                            const PyramidOptions& options) {
  const int cw = coarse.Width(), ch = coarse.Height(), D = fine.count;
  // Fine indices of the coarse values, then min / max over growing neighbourhoods.
  RasterF lo(cw, ch, kInvalidDepth), hi(cw, ch, kInvalidDepth);
  for (size_t i = 0; i < coarse.Size(); ++i)
    if (IsValid(coarse.Data()[i])) lo.Data()[i] = hi.Data()[i] = float(fine.Index(coarse.Data()[i]));
  auto window_minmax = [&](int r, RasterF* mn, RasterF* mx) {
    // Separable NaN-ignoring min / max with clipped windows.
    RasterF tmn(cw, ch, kInvalidDepth), tmx(cw, ch, kInvalidDepth);
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) {
        float a = INFINITY, b = -INFINITY;
        for (int k = std::max(0, x - r); k <= std::min(cw - 1, x + r); ++k)
          if (IsValid(lo.At(k, y))) { a = std::min(a, lo.At(k, y)); b = std::max(b, hi.At(k, y)); }
        if (a <= b) { tmn.At(x, y) = a; tmx.At(x, y) = b; }
      }
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) {
        float a = INFINITY, b = -INFINITY;
        for (int k = std::max(0, y - r); k <= std::min(ch - 1, y + r); ++k)
          if (IsValid(tmn.At(x, k))) { a = std::min(a, tmn.At(x, k)); b = std::max(b, tmx.At(x, k)); }
        if (a <= b) { mn->At(x, y) = a; mx->At(x, y) = b; }
      }
  };
  RasterF mn(cw, ch, kInvalidDepth), mx(cw, ch, kInvalidDepth);
  window_minmax(options.envelope_radius, &mn, &mx);
  for (int r = std::max(1, 2 * options.envelope_radius); r <= 64; r *= 2) {
    bool missing = false;
    for (float v : mn.Vector()) missing = missing || !IsValid(v);
    if (!missing) break;
    RasterF mn2(cw, ch, kInvalidDepth), mx2(cw, ch, kInvalidDepth);
    window_minmax(r, &mn2, &mx2);
    for (size_t i = 0; i < mn.Size(); ++i)
      if (!IsValid(mn.Data()[i])) { mn.Data()[i] = mn2.Data()[i]; mx.Data()[i] = mx2.Data()[i]; }
  }
  Envelope e;
  e.width = fw;
  e.height = fh;
  e.depth = D;
  e.begin = Raster<int32_t>(fw, fh);
  e.count = Raster<int32_t>(fw, fh);
  const int a = options.envelope_steps;
  for (int y = 0; y < fh; ++y)
    for (int x = 0; x < fw; ++x) {
      const int cx = std::min(cw - 1, x / 2), cy = std::min(ch - 1, y / 2);
      int b = 0, end = D - 1;
      if (IsValid(mn.At(cx, cy))) {
        b = std::clamp(static_cast<int>(std::floor(mn.At(cx, cy))) - a, 0, D - 1);
        end = std::clamp(static_cast<int>(std::ceil(mx.At(cx, cy))) + a, 0, D - 1);
        if (end < b) std::swap(b, end);
      }
      e.begin.At(x, y) = b;
      e.count.At(x, y) = end - b + 1;
    }
  return e;
}

MatchResult MatchMultiView(const View& reference, const std::vector<View>& queries, double vmin,
                           double vmax, const MatchOptions& options,
                           const SimilarityFactory& factory_in, const LevelCallback& on_level,
                           bool progress) {
  options.Check();
  DIMKIT_REQUIRE(!queries.empty(), "match: no query view");
  const SimilarityFactory factory = factory_in ? factory_in : NccFactory(options.ncc);
  const Camera& extent = reference.whole ? *reference.whole : *reference.camera;
  const int levels = EffectiveLevels(extent.Width(), extent.Height(), options.pyramid);
  const int nq = static_cast<int>(queries.size());
  // What each image is, for the similarities' caches: given, else its place in this call.
  std::vector<std::string> keys{reference.key.empty() ? "reference" : reference.key};
  for (int q = 0; q < nq; ++q) keys.push_back(queries[q].key.empty() ? StrCat("query ", q) : queries[q].key);
  for (size_t a = 0; a < keys.size(); ++a)
    for (size_t b = a + 1; b < keys.size(); ++b) DIMKIT_CHECK_MSG(keys[a] != keys[b], "two views keyed '", keys[a], "'");
  // Image pyramids, coarsest last.
  std::vector<std::vector<RasterF>> pyr(nq + 1);
  pyr[0].push_back(*reference.image);
  for (int q = 0; q < nq; ++q) pyr[q + 1].push_back(*queries[q].image);
  for (int l = 1; l < levels; ++l)
    for (auto& p : pyr) p.push_back(DownsampleHalf(p.back()));
  MatchResult result;
  RasterF coarse_value;
  for (int l = levels - 1; l >= 0; --l) {
    const auto t0 = Clock::now();
    const int s = 1 << l;
    const RasterF& ref_img = pyr[0][l];
    const int w = ref_img.Width(), h = ref_img.Height();
    std::unique_ptr<Camera> ref_cam = ScaleCamera(*reference.camera, s);
    std::vector<std::unique_ptr<Camera>> qcams;
    std::vector<const Camera*> qptr;
    for (const View& q : queries) {
      qcams.push_back(ScaleCamera(*q.camera, s));
      qptr.push_back(qcams.back().get());
    }
    LevelContext level(l, levels, w, h,
                       MakeHypotheses(reference.whole ? *ScaleCamera(extent, s) : *ref_cam, qptr, vmin, vmax,
                                      options.hypotheses),
                       progress);
    level.start = t0;
    const Hypotheses& hyps = level.hyps;
    Envelope env = coarse_value.Empty() ? Envelope::Full(w, h, hyps.count)
                                        : EnvelopeFromCoarse(coarse_value, hyps, w, h, options.pyramid);
    std::vector<std::unique_ptr<PairSimilarity>> sims;
    std::vector<PairWarp> warps;
    warps.reserve(nq);
    std::vector<SweepQuery> sq;
    // A tile warps through the whole image's camera from its origin: the same arithmetic, so the
    // same numbers, as the untiled run.
    const std::unique_ptr<Camera> whole_cam = reference.whole ? ScaleCamera(*reference.whole, s) : nullptr;
    for (int q = 0; q < nq; ++q) {
      sims.push_back(factory(s, {ref_img, LevelKey(keys[0], s)}, {pyr[q + 1][l], LevelKey(keys[size_t(q) + 1], s)}, q));
      if (whole_cam)
        warps.emplace_back(whole_cam.get(), qcams[q].get(), options.sweep.grid_step, reference.origin_x / s,
                           reference.origin_y / s);
      else
        warps.emplace_back(ref_cam.get(), qcams[q].get(), options.sweep.grid_step);
    }
    for (int q = 0; q < nq; ++q) sq.push_back({sims[q].get(), &warps[q]});
    LevelOutput out = SolveLevel(&level, ref_img, sq, std::move(env), options);
    RasterF value = ValuesOf(out.winners.index, hyps);
    FinishLevel(&level, std::move(value), std::move(out.winners.confidence), on_level, &result, &coarse_value);
  }
  return result;
}

MatchResult MatchStereo(const RasterF& left, const RasterF& right, int dmin, int dmax,
                        const MatchOptions& options, const SimilarityFactory& factory_in,
                        const LevelCallback& on_level, bool progress, const std::string& key) {
  options.Check();
  DIMKIT_REQUIRE(dmin <= dmax, "the disparity range ", dmin, "..", dmax, " is empty");
  DIMKIT_REQUIRE(SameSize(left, right), "left and right images differ in size: ", left.Width(),
                 "x", left.Height(), " and ", right.Width(), "x", right.Height());
  const SimilarityFactory factory = factory_in ? factory_in : NccFactory(options.ncc);
  const int levels = EffectiveLevels(left.Width(), left.Height(), options.pyramid);
  std::vector<RasterF> pl{left}, pr{right};
  for (int l = 1; l < levels; ++l) {
    pl.push_back(DownsampleHalf(pl.back()));
    pr.push_back(DownsampleHalf(pr.back()));
  }
  const PairWarp shift = PairWarp::Shift();
  MatchResult result;
  RasterF coarse_value;  // disparity in the coarser level's pixels
  for (int l = levels - 1; l >= 0; --l) {
    const auto t0 = Clock::now();
    const int s = 1 << l;
    const RasterF& L = pl[l];
    const int w = L.Width(), h = L.Height();
    Hypotheses hyps;
    hyps.kind = Hypotheses::Kind::kDisparity;
    hyps.first = std::floor(double(dmin) / s);
    hyps.step = 1;
    hyps.count = static_cast<int>(std::ceil(double(dmax) / s) - hyps.first) + 1;
    Envelope env;
    if (coarse_value.Empty()) {
      env = Envelope::Full(w, h, hyps.count);
    } else {
      RasterF scaled = coarse_value;  // coarser pixels -> this level's pixels
      for (float& v : scaled.Vector()) v *= 2;
      env = EnvelopeFromCoarse(scaled, hyps, w, h, options.pyramid);
    }
    std::unique_ptr<PairSimilarity> sim =
        factory(s, {L, LevelKey(key + "/left", s)}, {pr[l], LevelKey(key + "/right", s)}, 0);
    LevelContext level(l, levels, w, h, hyps, progress);
    level.start = t0;
    LevelOutput out = SolveLevel(&level, L, {{sim.get(), &shift}}, std::move(env), options);
    const int first = static_cast<int>(hyps.first);
    if (options.lr_tolerance >= 0)
      level.report.lr_rejected =
          LeftRightCheck(&out.winners, RightWinners(out.aggregated, first), first, options.lr_tolerance);
    RasterF value = ValuesOf(out.winners.index, hyps);
    if (l == 0 && options.fill_holes) FillHolesFromBackground(&value);
    FinishLevel(&level, std::move(value), std::move(out.winners.confidence), on_level, &result, &coarse_value);
  }
  return result;
}

void FillHolesFromBackground(RasterF* d) {
  const int W = d->Width(), H = d->Height();
  for (int y = 0; y < H; ++y) {
    float* row = d->Row(y);
    int x = 0;
    while (x < W) {
      if (IsValid(row[x])) { ++x; continue; }
      int e = x;
      while (e < W && !IsValid(row[e])) ++e;
      const float a = x > 0 ? row[x - 1] : kInvalidDepth, b = e < W ? row[e] : kInvalidDepth;
      const float fill = IsValid(a) && IsValid(b) ? std::min(a, b) : (IsValid(a) ? a : b);
      if (IsValid(fill)) std::fill(row + x, row + e, fill);
      x = e;
    }
  }
}

int64_t EstimateMatchBytes(int width, int height, int queries, int finest_hypotheses,
                           const MatchOptions& options) {
  const int64_t px = int64_t(width) * height;
  const int levels = EffectiveLevels(width, height, options.pyramid);
  const int64_t per_pixel_hyps =
      levels == 1 ? finest_hypotheses
                  : std::min<int64_t>(finest_hypotheses, 4 * options.pyramid.envelope_steps + 4);
  const int64_t images = px * 4 * (queries + 1) * 4 / 3;       // pyramids
  const int64_t similarity = px * 4 * (queries + 3);           // query copies, reference sums
  const int64_t volumes = px * per_pixel_hyps * 2 * 2;          // cost + aggregated
  const int64_t per_pixel = px * (8 + 8 + 4 * 6);               // offsets, envelope, winners, maps
  return images + similarity + volumes + per_pixel;
}

}  // namespace dimkit::matching
