// Middlebury tsukuba and venus: dimkit's stereo matcher against OpenCV's StereoSGBM (MODE_HH,
// block 5, P1 8*25, P2 32*25, same range) in the same run: bad > 1 px and > 2 px on nonocc, all
// and disc (holes counted as bad), and the median time of several runs of each.
//
//   build/bench/stereo_bench [runs] [dimkit flags: p2=0.5 subpixel=0 fill=1 levels=1 threads=N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include <opencv2/calib3d.hpp>
#include <tbb/global_control.h>

#include "eval/metrics.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "matching/pyramid.h"
#include "matching/sgm.h"
#include "bench/bench_util.h"

using namespace dimkit;

namespace {

using dimkit::bench::Median;

// Bad > t px over a mask, holes (NaN) counted as bad.
double Bad(const RasterF& pred, const RasterF& gt, const Mask& mask, double t) {
  int64_t n = 0, bad = 0;
  for (size_t i = 0; i < gt.Size(); ++i) {
    if (!mask.Data()[i] || !IsValid(gt.Data()[i])) continue;
    ++n;
    const float p = pred.Data()[i];
    bad += !IsValid(p) || std::fabs(p - gt.Data()[i]) > t;
  }
  return 100.0 * bad / n;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  std::map<std::string, std::string> flags = dimkit::bench::ParseFlags(argc, argv, 2);
  matching::MatchOptions o;
  o.pyramid.levels = 1;
  o.fill_holes = true;
  if (flags.count("p1")) o.sgm.p1 = std::atof(flags["p1"].c_str());
  if (flags.count("p2")) o.sgm.p2 = std::atof(flags["p2"].c_str());
  if (flags.count("subpixel")) o.sgm.subpixel = flags["subpixel"] == "1";
  if (flags.count("fill")) o.fill_holes = flags["fill"] == "1";
  if (flags.count("levels")) o.pyramid.levels = std::atoi(flags["levels"].c_str());
  if (flags.count("window")) o.ncc.radius = std::atoi(flags["window"].c_str()) / 2;
  if (flags.count("paths")) o.sgm.paths = std::atoi(flags["paths"].c_str());
  if (flags.count("gamma")) o.sgm.p2_gamma = std::atof(flags["gamma"].c_str());
  const int threads = flags.count("threads") ? std::atoi(flags["threads"].c_str()) : 2;
  tbb::global_control tc(tbb::global_control::max_allowed_parallelism, threads);
  {
    // Kernels alone on a fixed random full volume (434 x 383 x 64, one thread): SGM path-cells/s.
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    matching::CostVolume c(matching::Envelope::Full(434, 383, 64));
    uint32_t z = 1;
    for (int64_t i = 0; i < c.Cells(); ++i) c.Data()[i] = uint16_t((z = z * 1664525u + 1013904223u) >> 22);
    RasterF guide(434, 383);
    for (float& g : guide.Vector()) g = float((z = z * 1664525u + 1013904223u) >> 24);
    std::vector<double> t;
    for (int k = 0; k < std::max(3, runs); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      matching::AggregateSgm(c, &guide, o.sgm);
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("kernel   SGM %d paths, 434x383x64, 1 thread: %.4f s, %.0f M path-cells/s\n", o.sgm.paths,
                Median(t), c.Cells() * double(o.sgm.paths) / Median(t) / 1e6);
  }
  const char* root = std::getenv("DIMKIT_SHARED");
  const std::string shared = root ? root : std::string(DIMKIT_SOURCE_DIR) + "/../shared";
  struct Scene { const char* name; const char* l; const char* r; int dmax; double scale; };
  const Scene scenes[] = {{"tsukuba", "im3.png", "im4.png", 15, 16}, {"venus", "im2.ppm", "im6.ppm", 19, 8}};
  std::printf("dimkit: NCC %dx%d, SGM %d paths P1 %.3f P2 %.3f adaptive %d, subpixel %d, fill %d, levels %d, %d threads\n",
              2 * o.ncc.radius + 1, 2 * o.ncc.radius + 1, o.sgm.paths, o.sgm.p1, o.sgm.p2,
              int(o.sgm.adaptive_p2), int(o.sgm.subpixel), int(o.fill_holes), o.pyramid.levels, threads);
  std::printf("%-8s %-7s | %7s %7s | %7s %7s | %7s %7s | %9s\n", "scene", "method", "nonocc1",
              "nonocc2", "all1", "all2", "disc1", "disc2", "median s");
  for (const Scene& s : scenes) {
    const std::string dir = shared + "/data/middlebury/" + s.name + "/";
    io::GreyImages grey;
    const RasterF left = grey.Read(dir + s.l), right = grey.Read(dir + s.r);
    RasterF gt = io::ReadFloatRaster(dir + "groundtruth.png");
    for (float& v : gt.Vector()) v = v == 0 ? kInvalidDepth : float(v / s.scale);
    const Mask nonocc = io::ReadMask(dir + "nonocc.png", 255), all = io::ReadMask(dir + "all.png", 255),
               disc = io::ReadMask(dir + "disc.png", 255);
    auto row = [&](const char* method, const RasterF& d, double sec) {
      std::printf("%-8s %-7s | %7.2f %7.2f | %7.2f %7.2f | %7.2f %7.2f | %9.4f\n", s.name, method,
                  Bad(d, gt, nonocc, 1), Bad(d, gt, nonocc, 2), Bad(d, gt, all, 1), Bad(d, gt, all, 2),
                  Bad(d, gt, disc, 1), Bad(d, gt, disc, 2), sec);
    };
    // The published PatchMatch result shipped beside the data.
    RasterF pm = io::ReadFloatRaster(dir + "alg117.png");
    for (float& v : pm.Vector()) v = v == 0 ? kInvalidDepth : float(v / s.scale);
    row("pm-pub", pm, 0);
    std::vector<double> td, ts, tsweep, tsgm;
    RasterF ours;
    for (int k = 0; k < runs; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      matching::MatchResult m = matching::MatchStereo(left, right, 0, s.dmax, o);
      td.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      double sw = 0, sg = 0;
      for (const auto& l : m.levels) { sw += l.sweep_seconds; sg += l.sgm_seconds; }
      tsweep.push_back(sw);
      tsgm.push_back(sg);
      ours = std::move(m.value);
    }
    row("dimkit", ours, Median(td));
    std::printf("%-8s dimkit stages: sweep %.4f s, SGM + winners %.4f s, rest %.4f s\n", s.name,
                Median(tsweep), Median(tsgm), Median(td) - Median(tsweep) - Median(tsgm));
    cv::Mat l8(left.Height(), left.Width(), CV_8U), r8(left.Height(), left.Width(), CV_8U);
    for (int y = 0; y < left.Height(); ++y)
      for (int x = 0; x < left.Width(); ++x) {
        l8.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(left.At(x, y));
        r8.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(right.At(x, y));
      }
    const int nd = ((s.dmax + 1 + 15) / 16) * 16;
    cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, nd, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2,
                                                          cv::StereoSGBM::MODE_HH);
    cv::Mat disp;
    for (int k = 0; k < runs; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      sgbm->compute(l8, r8, disp);
      ts.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    RasterF theirs(left.Width(), left.Height(), kInvalidDepth);
    for (int y = 0; y < disp.rows; ++y)
      for (int x = 0; x < disp.cols; ++x) {
        const int16_t v = disp.at<int16_t>(y, x);
        if (v >= 0) theirs.At(x, y) = v / 16.f;
      }
    row("sgbm", theirs, Median(ts));
    std::printf("%-8s time ratio dimkit / sgbm: %.2f\n", s.name, Median(td) / Median(ts));
    if (std::string(s.name) != "venus") continue;
    // The speed case: a ~450 x 375 pair with 64 disparities (venus, 434 x 383, 0..63).
    std::vector<double> t64d, t64s, t64p;
    matching::MatchOptions pyr;  // the matcher's defaults: coarse-to-fine
    pyr.fill_holes = o.fill_holes;
    cv::Ptr<cv::StereoSGBM> sgbm64 = cv::StereoSGBM::create(0, 64, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2,
                                                            cv::StereoSGBM::MODE_HH);
    for (int k = 0; k < runs; ++k) {
      auto t0 = std::chrono::steady_clock::now();
      matching::MatchStereo(left, right, 0, 63, o);
      t64d.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      t0 = std::chrono::steady_clock::now();
      matching::MatchStereo(left, right, 0, 63, pyr);
      t64p.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      t0 = std::chrono::steady_clock::now();
      sgbm64->compute(l8, r8, disp);
      t64s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("speed    venus 434x383, 64 disparities: sgbm %.4f s; dimkit as above %.4f s (ratio %.2f); "
                "dimkit default pyramid (%d levels) %.4f s (ratio %.2f)\n",
                Median(t64s), Median(t64d), Median(t64d) / Median(t64s),
                matching::EffectiveLevels(left.Width(), left.Height(), pyr.pyramid), Median(t64p),
                Median(t64p) / Median(t64s));
  }
  return 0;
}
