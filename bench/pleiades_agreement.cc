// Learned similarities against NCC on the real Pléiades crops of ../shared/data/real/pleiades
// (Ventoux, Gizeh; issue #26's goal). There is no truth finer than SRTM there (90 m, ~10 m
// error), so the measure is the agreement of the pair's two directions: heights matched with
// image a as reference and with b as reference (after coregister --tie-points), and for every
// 2nd pixel of a's map, its ground point projected into b where b's height is read (bilinear
// over valid neighbours). Printed per pair and method: the share of a's pixels with a height,
// and of those whose two heights agree within 1 m and 3 m (Pléiades GSD ~0.5 m), and the share
// of a's overlap that is both matched and consistent within 1 m. Learned similarities take the
// homography prior (the epipolar one needs pinhole pairs).
//
//   build/bench/pleiades_agreement [--model model.json]... [--sims ncc,cosine,mlp] [--learned-args "FLAGS"]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "bench/bench_util.h"
#include "core/error.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

using namespace dimkit;
namespace fs = std::filesystem;

namespace {

int Run(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"dimkit"};
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int rc = apps::RunDimkit(int(argv.size()), argv.data(), out, err);
  if (rc != 0) std::fprintf(stderr, "dimkit %s: exit %d: %s\n", args[0].c_str(), rc, err.str().c_str());
  return rc;
}

struct Agreement {
  double matched = 0, within1 = 0, within3 = 0, consistent_share = 0;
  int64_t overlap = 0;
};

// a's heights against b's through the cameras.
Agreement Compare(const Scene& scene, const std::string& ha_path, const std::string& hb_path) {
  const RasterF ha = io::ReadFloatRaster(ha_path), hb = io::ReadFloatRaster(hb_path);
  const auto ca = io::ReadImageCamera(scene.images[0], scene.crs), cb = io::ReadImageCamera(scene.images[1], scene.crs);
  std::vector<float> hs;
  for (float v : ha.Vector())
    if (std::isfinite(v)) hs.push_back(v);
  DIMKIT_REQUIRE(!hs.empty(), ha_path, ": no height at all");
  std::nth_element(hs.begin(), hs.begin() + hs.size() / 2, hs.end());
  const double median = hs[hs.size() / 2];
  Agreement g;
  int64_t valid = 0, both = 0, w1 = 0, w3 = 0;
  for (int y = 0; y < ha.Height(); y += 2)
    for (int x = 0; x < ha.Width(); x += 2) {
      // The overlap: a's pixel, at its height (or the map's median where it has none), lands in b.
      Eigen::Vector3d uvd;
      const float h = ha.At(x, y);
      const Eigen::Vector3d X = ca->Unproject(x, y, std::isfinite(h) ? h : median);
      if (!cb->Project(X, &uvd) || uvd[0] < 0 || uvd[1] < 0 || uvd[0] > hb.Width() - 1 || uvd[1] > hb.Height() - 1)
        continue;
      ++g.overlap;
      if (!std::isfinite(h)) continue;
      ++valid;
      const int ix = std::min(int(uvd[0]), hb.Width() - 2), iy = std::min(int(uvd[1]), hb.Height() - 2);
      const double fx = uvd[0] - ix, fy = uvd[1] - iy;
      double s = 0, wsum = 0;
      for (int k = 0; k < 4; ++k) {
        const int dx = k & 1, dy = k >> 1;
        const float v = hb.At(ix + dx, iy + dy);
        const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
        if (std::isfinite(v) && w > 0) s += w * v, wsum += w;
      }
      if (wsum < 0.5) continue;
      ++both;
      const double e = std::abs(s / wsum - h);
      w1 += e <= 1;
      w3 += e <= 3;
    }
  g.matched = 100.0 * valid / std::max<int64_t>(1, g.overlap);
  g.within1 = 100.0 * w1 / std::max<int64_t>(1, both);
  g.within3 = 100.0 * w3 / std::max<int64_t>(1, both);
  g.consistent_share = 100.0 * w1 / std::max<int64_t>(1, g.overlap);
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> models, sims = {"ncc", "cosine", "mlp"}, learned_args;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--model") && i + 1 < argc) models.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--sims") && i + 1 < argc) sims = bench::SplitList(argv[++i]);
    else if (!std::strcmp(argv[i], "--learned-args") && i + 1 < argc) {
      // More `match` flags for the learned methods ("--learned-window 5"), split on spaces.
      std::istringstream words(argv[++i]);
      for (std::string w; words >> w;) learned_args.push_back(w);
    } else {
      std::fprintf(stderr, "usage: pleiades_agreement [--model model.json]... [--sims ncc,cosine,mlp] [--learned-args \"FLAGS\"]\n");
      return 2;
    }
  }
  const char* root_env = std::getenv("DIMKIT_SHARED");
  const fs::path root = fs::path(root_env ? root_env : DIMKIT_SOURCE_DIR "/../shared") / "data/real/pleiades/crops_with_rpc";
  if (!fs::exists(root)) {
    std::printf("skipped: no ../shared/data/real/pleiades\n");
    return 0;
  }
  if (models.empty()) models.push_back(DIMKIT_SOURCE_DIR "/data-samples/models/dimkit-small/model.json");
  const fs::path work = fs::temp_directory_path() / "dimkit_pleiades_agreement";
  fs::remove_all(work);
  struct Pair {
    std::string name, crs, a, b;
    int wa, ha, wb, hb;
  };
  const Pair pairs[] = {{"ventoux", "EPSG:32631", "ventoux_left_rpc.tif", "ventoux_right_rpc.tif", 500, 500, 498, 495},
                        {"gizeh", "EPSG:32636", "gizeh_img1_rpc.tif", "gizeh_img2_rpc.tif", 800, 801, 795, 801}};
  std::printf("%-8s %-22s %9s %9s %9s %12s %8s\n", "pair", "method", "matched%", "<=1m %", "<=3m %", "consistent%",
              "seconds");
  for (const Pair& p : pairs) {
    const fs::path d = work / p.name;
    fs::create_directories(d / "cams");
    const std::string a = (root / p.a).string(), b = (root / p.b).string();
    io::WriteTextFile((d / "cams/a.json").string(), StrCat(R"({"model": "rpc", "width": )", p.wa, R"(, "height": )", p.ha,
                                                           R"(, "rpc": ")", a, "\"}"));
    io::WriteTextFile((d / "cams/b.json").string(), StrCat(R"({"model": "rpc", "width": )", p.wb, R"(, "height": )", p.hb,
                                                           R"(, "rpc": ")", b, "\"}"));
    io::WriteTextFile((d / "scene.json").string(),
                      StrCat(R"({"name": ")", p.name, R"(", "crs": ")", p.crs, R"(", "images": [{"id": "a", "image": ")", a,
                             R"(", "camera": "cams/a.json"}, {"id": "b", "image": ")", b, R"(", "camera": "cams/b.json"}]})"));
    const std::string corrected = (d / "c/scene.json").string();
    if (Run({"coregister", (d / "scene.json").string(), "--tie-points", "--quiet", "--out", corrected}) != 0) return 1;
    const Scene scene = io::ReadScene(corrected);
    std::vector<std::pair<std::string, std::vector<std::string>>> methods;
    for (const std::string& s : sims) {
      if (s == "ncc") {
        methods.push_back({"ncc", {}});
        continue;
      }
      for (const std::string& m : models) {
        std::vector<std::string> flags = {"--similarity", s, "--model", m, "--prior", "homography"};
        flags.insert(flags.end(), learned_args.begin(), learned_args.end());
        methods.push_back({s + ":" + fs::path(m).parent_path().filename().string(), flags});
      }
    }
    for (const auto& [name, flags] : methods) {
      const std::string tag = name.substr(0, name.find(':')) + std::to_string(std::hash<std::string>()(name) % 100000);
      double seconds = 0;
      for (const char* ref : {"a", "b"}) {
        std::vector<std::string> args = {"match", corrected, "--ref", ref, "--quiet", "--out",
                                         (d / (tag + "_" + ref + ".tif")).string()};
        args.insert(args.end(), flags.begin(), flags.end());
        const auto t0 = std::chrono::steady_clock::now();
        if (Run(args) != 0) return 1;
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      const Agreement g = Compare(scene, (d / (tag + "_a.tif")).string(), (d / (tag + "_b.tif")).string());
      std::printf("%-8s %-22s %9.1f %9.1f %9.1f %12.1f %8.1f\n", p.name.c_str(), name.c_str(), g.matched, g.within1,
                  g.within3, g.consistent_share, seconds);
      std::fflush(stdout);
    }
  }
  fs::remove_all(work);
  return 0;
}
