// Sweep throughput per similarity, in one run (issue #26's baseline): the default scene's size
// (768 x 576 reference, 4 queries over an exact plane, distorted pinholes, ~160 hypotheses at
// the finest level), matched by MatchMultiView with NCC, with the cosine of unit C-d features
// and with a decision MLP of the shape of dimkit-small's (2C -> 128 -> 128 -> 1). The features are
// deterministic pseudo-random vectors (throughput does not depend on their values). Prints, per
// similarity and path (plain: sampled planes; fast: ComputeWarped), the finest level's sweep
// cells/s (median of `runs`) and its ratio to NCC measured in the same run, and the whole
// match's seconds (features excluded: they are made once and cached). cosine-fast-w5 adds the
// 5 x 5 guided window over the learned costs (--learned-window 5), timed with the finest level's
// SGM (the filter runs just before it).
//
//   build/bench/similarity_bench [runs=3] [channels=64] [width=768 height=576] [mlp hidden=128]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>

#include "bench/bench_util.h"
#include "matching/learned.h"
#include "matching/pyramid.h"
#include "sim/plane_scene.h"

using namespace dimkit;
using dimkit::bench::Median;

namespace {

// Unit C-d vectors that change from pixel to pixel (a hash of the position and the image).
std::shared_ptr<const matching::PlanarImage> Features(const RasterF& img, int channels, uint32_t seed) {
  auto f = std::make_shared<matching::PlanarImage>();
  f->width = img.Width();
  f->height = img.Height();
  f->channels = channels;
  f->data.resize(size_t(channels) * img.Size());
  for (size_t i = 0; i < img.Size(); ++i)
    for (int c = 0; c < channels; ++c) {
      uint32_t h = uint32_t(i) * 2654435761u ^ uint32_t(c) * 40503u ^ seed;
      h ^= h >> 15;
      h *= 2246822519u;
      h ^= h >> 13;
      f->data[size_t(c) * img.Size() + i] = float(h & 0xffff) / 65535.f - 0.5f + img.Data()[i] / 255.f;
    }
  matching::NormalizeFeatures(f.get());
  return f;
}

std::shared_ptr<const matching::DecisionMlp> RandomMlp(int channels, int hidden) {
  std::vector<matching::DecisionMlp::Layer> layers;
  int in = 2 * channels;
  uint32_t s = 12345;
  for (int out : {hidden, hidden, 1}) {  // dimkit-small's shape: 2C -> hidden -> hidden -> 1
    matching::DecisionMlp::Layer l;
    l.in = in;
    l.out = out;
    for (int k = 0; k < in * out; ++k) {
      s = s * 1664525u + 1013904223u;
      l.w.push_back((float(s >> 8) / 16777216.f - 0.5f) / std::sqrt(float(in)));
    }
    l.b.assign(size_t(out), 0.01f);
    layers.push_back(l);
    in = out;
  }
  return std::make_shared<matching::DecisionMlp>(layers, channels);
}

// A factory of learned similarities over per-image features, made once per image and level.
matching::SimilarityFactory LearnedFactory(int channels, std::shared_ptr<const matching::DecisionMlp> mlp) {
  auto cache = std::make_shared<std::map<std::string, std::shared_ptr<const matching::PlanarImage>>>();
  auto mutex = std::make_shared<std::mutex>();
  return [=](int scale, const matching::LevelImage& r, const matching::LevelImage& q,
             int) -> std::unique_ptr<matching::PairSimilarity> {
    auto get = [&](const matching::LevelImage& l) {
      const std::string key = l.key + "@" + std::to_string(scale);
      std::lock_guard<std::mutex> lock(*mutex);
      auto& slot = (*cache)[key];
      if (!slot) slot = Features(l.pixels, channels, uint32_t(std::hash<std::string>()(key)));
      return slot;
    };
    const auto fr = get(r), fq = get(q);
    if (mlp) return std::make_unique<matching::MlpSimilarity>(mlp, fr, fq);
    return std::make_unique<matching::CosineSimilarity>(fr, fq);
  };
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  const int channels = argc > 2 ? std::atoi(argv[2]) : 64;
  const int W = argc > 4 ? std::atoi(argv[3]) : 768, H = argc > 4 ? std::atoi(argv[4]) : 576;
  const int hidden = argc > 5 ? std::atoi(argv[5]) : 128;
  // The default scene's geometry, roughly: 100 m above the plane, f = 1.3 W, queries 20-40 m away.
  const double height = 100, f = W * 1.3;
  const PinholeCamera ref = sim::NadirPinhole(W, H, f, 0, height, -0.05);
  std::vector<PinholeCamera> qc;
  for (double x : {-40.0, -20.0, 20.0, 40.0}) qc.push_back(sim::NadirPinhole(W, H, f, x, height, -0.05));
  const double cell = 1.5 * height / f;
  const RasterF ir = sim::RenderPinholePlane(ref, cell, 1);
  std::vector<RasterF> qi;
  for (const auto& c : qc) qi.push_back(sim::RenderPinholePlane(c, cell, 1));
  std::vector<matching::View> qs;
  for (size_t k = 0; k < qc.size(); ++k) qs.push_back({&qi[k], &qc[k]});
  std::vector<const Camera*> qp;
  for (const auto& c : qc) qp.push_back(&c);
  matching::MatchOptions o;
  const double zmin = 75, zmax = 130;
  const matching::Hypotheses finest = matching::MakeHypotheses(ref, qp, zmin, zmax, o.hypotheses);
  std::printf("scene: %dx%d reference, %zu queries, %d hypotheses at the finest level, features %d-d, MLP hidden %d\n", W,
              H, qc.size(), finest.count, channels, hidden);
  // Each learned similarity on its plain path (sampled planes, fast_paths off) and its fast
  // one (ComputeWarped), NCC beside them in the same run.
  struct Kind {
    const char* name;
    matching::SimilarityFactory factory;
    bool fast;
    int window = 1;  // --learned-window
  };
  const auto mlp = RandomMlp(channels, hidden);
  const std::vector<Kind> kinds = {{"ncc", nullptr, true},
                                   {"cosine-plain", LearnedFactory(channels, nullptr), false},
                                   {"cosine-fast", LearnedFactory(channels, nullptr), true},
                                   {"mlp-plain", LearnedFactory(channels, mlp), false},
                                   {"mlp-fast", LearnedFactory(channels, mlp), true},
                                   {"cosine-fast-w5", LearnedFactory(channels, nullptr), true, 5}};
  // Cells: evaluated = pixels x the tile's hypothesis range x queries (what LevelReport counts);
  // stored = the envelope's cells x queries (the learned paths skip the others).
  std::map<std::string, std::vector<double>> rate, stored, total, sgm;
  for (int run = 0; run < runs; ++run)
    for (const Kind& k : kinds) {
      matching::MatchOptions ok = o;
      ok.sweep.fast_paths = k.fast;
      ok.learned_filter = {k.window / 2, k.window > 1 ? 20.0 : 0.0};
      const auto t0 = std::chrono::steady_clock::now();
      const matching::MatchResult r = matching::MatchMultiView({&ir, &ref}, qs, zmin, zmax, ok, k.factory);
      total[k.name].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      const auto& l = r.levels.back();
      rate[k.name].push_back(l.cost_cells / l.sweep_seconds);
      stored[k.name].push_back(double(l.volume_cells) * qs.size() / l.sweep_seconds);
      sgm[k.name].push_back(l.sgm_seconds);
    }
  const double ncc = Median(rate["ncc"]), ncc_stored = Median(stored["ncc"]);
  std::printf("%-15s %14s %8s %14s %8s %10s %14s\n", "similarity", "eval. Mcell/s", "vs NCC", "stored Mcell/s", "vs NCC",
              "match s", "finest SGM s");
  for (const Kind& k : kinds)
    std::printf("%-15s %14.2f %8.4f %14.2f %8.4f %10.2f %14.3f\n", k.name, Median(rate[k.name]) / 1e6,
                Median(rate[k.name]) / ncc, Median(stored[k.name]) / 1e6, Median(stored[k.name]) / ncc_stored,
                Median(total[k.name]), Median(sgm[k.name]));
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("peak RSS %.2f GB (features cached for every level and image)\n", ru.ru_maxrss / 1e6);
  return 0;
}
