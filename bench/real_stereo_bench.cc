// Learned similarities against NCC on real rectified pairs no one here made (issue #26's
// goal): ../shared/data/stereo-train and ../shared/data/middlebury, the held-out scenes of
// bench/stereo_train.h by default. Per scene and similarity: bad > 1 px and > 3 px over the
// pixels with truth that both views see (Middlebury's nonocc mask, or a left-right check of the
// two truth maps where the dataset has both; KITTI noc / US3D: every pixel with truth), holes
// counting as bad; then means per dataset group. dimkit stereo's defaults throughout.
//
//   build/bench/real_stereo_bench [--model model.json]... [--train] [--all] [--sims ncc,cosine,mlp]
//                                 [--scenes A,B] [--p1 P1] [--p2 P2] [--learned-from N]
//                                 [--learned-window N] [--learned-window-gamma G]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>

#include <tbb/global_control.h>

#include "pipelines/scene_files.h"
#include "bench/bench_util.h"
#include "bench/stereo_train.h"
#include "matching/pyramid.h"

using namespace dimkit;

namespace {

struct Score {
  double bad1 = 0, bad3 = 0, seconds = 0;
};

// The pixels to score: truth known, and (where the right truth exists) consistent with it.
Mask Scored(const bench::RealPair& p) {
  Mask m(p.left.Width(), p.left.Height(), 0);
  for (int y = 0; y < p.left.Height(); ++y)
    for (int x = 0; x < p.left.Width(); ++x) {
      const float d = p.disparity.At(x, y);
      if (!std::isfinite(d)) continue;
      if (!p.disparity_right.Empty()) {
        const int xr = int(std::lround(x - d));
        if (xr < 0 || xr >= p.left.Width()) continue;
        const float dr = p.disparity_right.At(xr, y);
        if (!std::isfinite(dr) || std::abs(dr - d) > 1) continue;
      }
      m.At(x, y) = 255;
    }
  return m;
}

std::string Group(const std::string& dataset) {
  if (dataset.rfind("middlebury", 0) == 0) return "Middlebury";
  if (dataset.rfind("kitti", 0) == 0) return "KITTI";
  return "WorldView-3";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> models;
  std::vector<std::string> sims = {"ncc", "cosine", "mlp"};
  bool train = false, all = false;
  std::string only;  // --scenes A,B: only these
  int learned_from = matching::SimilarityOptions().learned_from_scale;
  matching::MatchOptions options;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--model") && i + 1 < argc) models.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--train")) train = true;
    else if (!std::strcmp(argv[i], "--all")) all = true;
    else if (!std::strcmp(argv[i], "--scenes") && i + 1 < argc) only = std::string(",") + argv[++i] + ",";
    else if (!std::strcmp(argv[i], "--p1") && i + 1 < argc) options.sgm.p1 = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--learned-from") && i + 1 < argc) learned_from = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--p2") && i + 1 < argc) options.sgm.p2 = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--sims") && i + 1 < argc) sims = bench::SplitList(argv[++i]);
    else if (!std::strcmp(argv[i], "--learned-window") && i + 1 < argc) options.learned_filter.radius = std::atoi(argv[++i]) / 2;
    else if (!std::strcmp(argv[i], "--learned-window-gamma") && i + 1 < argc) options.learned_filter.gamma = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: real_stereo_bench [--model model.json]... [--train] [--all] [--sims ncc,cosine,mlp] [--scenes A,B] [--p1 X] [--p2 X] [--learned-window N] [--learned-window-gamma G]\n");
      return 2;
    }
  }
  const std::string data = bench::SharedData(DIMKIT_SOURCE_DIR);
  if (data.empty()) {
    std::printf("skipped: no ../shared/data/stereo-train (set DIMKIT_SHARED)\n");
    return 0;
  }
  if (models.empty()) models.push_back(DIMKIT_SOURCE_DIR "/data-samples/models/dimkit-small/model.json");
  tbb::global_control tc(tbb::global_control::max_allowed_parallelism, 2);
  // The methods: NCC once, then each learned similarity of each model.
  struct Method {
    std::string name;
    std::optional<matching::LearnedSetup> setup;
  };
  std::vector<Method> methods;
  for (const std::string& s : sims) {
    if (s == "ncc") {
      methods.push_back({"ncc", std::nullopt});
      continue;
    }
    for (const std::string& m : models) {
      matching::SimilarityOptions o;
      o.kind = s == "mlp" ? matching::SimilarityKind::kMlp : matching::SimilarityKind::kCosine;
      o.model = m;
      o.learned_from_scale = learned_from;
      nlohmann::json mj;
      auto setup = pipelines::LoadSimilarity(o, matching::MatchOptions().ncc, &mj);
      setup->progress = false;
      const std::string tag = std::filesystem::path(m).parent_path().filename().string();
      methods.push_back({s + ":" + tag, setup});
    }
  }
  std::printf("%-16s %-18s %6s", "dataset", "scene", "pixels");
  for (const Method& m : methods) std::printf(" | %-26s", (m.name + " >1 >3 s").c_str());
  std::printf("\n");
  std::map<std::string, std::vector<std::vector<Score>>> groups;  // group -> scenes -> methods
  for (const bench::RealScene& s : bench::RealScenes()) {
    if (!all && s.held_out == train) continue;
    if (!only.empty() && only.find("," + s.scene + ",") == std::string::npos) continue;
    const bench::RealPair p = bench::LoadRealPair(data, s);
    const Mask scored = Scored(p);
    int64_t n = 0;
    for (uint8_t v : scored.Vector()) n += v != 0;
    std::printf("%-16s %-18s %6lld", s.dataset.c_str(), s.scene.c_str(), (long long)n);
    std::vector<Score> row;
    for (const Method& m : methods) {
      std::shared_ptr<const matching::LearnedStats> stats;
      const matching::SimilarityFactory factory = pipelines::MakeFactory(m.setup, &stats);
      const auto t0 = std::chrono::steady_clock::now();
      const RasterF d = matching::MatchStereo(p.left, p.right, p.dmin, p.dmax, options, factory).value;
      Score sc;
      sc.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      int64_t b1 = 0, b3 = 0;
      for (size_t i = 0; i < d.Size(); ++i) {
        if (!scored.Data()[i]) continue;
        const double e = std::isfinite(d.Data()[i]) ? std::abs(d.Data()[i] - p.disparity.Data()[i]) : 1e9;
        b1 += e > 1;
        b3 += e > 3;
      }
      sc.bad1 = 100.0 * b1 / n;
      sc.bad3 = 100.0 * b3 / n;
      row.push_back(sc);
      std::printf(" | %7.2f %7.2f %8.2f  ", sc.bad1, sc.bad3, sc.seconds);
      std::fflush(stdout);
    }
    std::printf("\n");
    groups[Group(s.dataset)].push_back(row);
    groups["all"].push_back(row);
  }
  std::printf("\nmeans over scenes (bad > 1 px, bad > 3 px, seconds)\n");
  for (const auto& [g, rows] : groups) {
    std::printf("%-16s %-18s %6zu", g.c_str(), "", rows.size());
    for (size_t k = 0; k < methods.size(); ++k) {
      Score m;
      for (const auto& r : rows) m.bad1 += r[k].bad1 / rows.size(), m.bad3 += r[k].bad3 / rows.size(), m.seconds += r[k].seconds;
      std::printf(" | %7.2f %7.2f %8.1f  ", m.bad1, m.bad3, m.seconds);
    }
    std::printf("\n");
  }
  return 0;
}
