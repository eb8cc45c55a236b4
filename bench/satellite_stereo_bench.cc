// WorldView-3 epipolar tiles with Lidar-derived disparity (US3D / DFC2019 track 2, the six tiles
// of ../shared/data/stereo-train/us3d_dfc2019): dimkit's stereo with its defaults, dimkit with
// the flags given, and OpenCV's StereoSGBM (MODE_HH, block 5, P1 8*25, P2 32*25) in the same
// run. Bad > 3 px and > 1 px over the pixels with truth (holes count as bad), and the median
// time of `runs` runs. The disparity range of each tile is its truth's, +- 4 px, for all three.
//
//   build/bench/satellite_stereo_bench [runs] [window=7 p1=.. p2=.. gamma=.. levels=.. threads=N]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include <opencv2/calib3d.hpp>
#include <tbb/global_control.h>

#include "bench/bench_util.h"
#include "bench/stereo_train.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "matching/pyramid.h"

using namespace dimkit;
using dimkit::bench::Median;

namespace {

struct Scores { double bad3 = 0, bad1 = 0; };

Scores Score(const RasterF& pred, const RasterF& gt) {
  int64_t n = 0, b3 = 0, b1 = 0;
  for (size_t i = 0; i < gt.Size(); ++i) {
    const float g = gt.Data()[i];
    if (!IsValid(g)) continue;  // unknown (US3D -999) is NaN once decoded
    ++n;
    const float p = pred.Data()[i];
    const double e = IsValid(p) ? std::fabs(p - g) : 1e9;
    b3 += e > 3;
    b1 += e > 1;
  }
  return {100.0 * b3 / n, 100.0 * b1 / n};
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  std::map<std::string, std::string> flags = dimkit::bench::ParseFlags(argc, argv, 2);
  const int threads = flags.count("threads") ? std::atoi(flags["threads"].c_str()) : 2;
  tbb::global_control tc(tbb::global_control::max_allowed_parallelism, threads);
  const matching::MatchOptions defaults;
  matching::MatchOptions tuned;
  if (flags.count("window")) tuned.ncc.radius = std::atoi(flags["window"].c_str()) / 2;
  if (flags.count("p1")) tuned.sgm.p1 = std::atof(flags["p1"].c_str());
  if (flags.count("p2")) tuned.sgm.p2 = std::atof(flags["p2"].c_str());
  if (flags.count("gamma")) tuned.sgm.p2_gamma = std::atof(flags["gamma"].c_str());
  if (flags.count("levels")) tuned.pyramid.levels = std::atoi(flags["levels"].c_str());
  if (flags.count("min_std")) tuned.ncc.min_std = std::atof(flags["min_std"].c_str());
  const std::string data = dimkit::bench::SharedData(DIMKIT_SOURCE_DIR);
  if (data.empty()) {
    std::printf("skipped: no ../shared/data/stereo-train (set DIMKIT_SHARED)\n");
    return 0;
  }
  const char* tiles[] = {"JAX_072_011_022", "JAX_079_006_007", "JAX_122_019_005",
                         "JAX_264_014_007", "JAX_280_021_020", "JAX_559_022_002"};
  std::printf("flags: window %d p1 %.3f p2 %.3f gamma %.1f levels %d min_std %.2f, %d threads\n",
              2 * tuned.ncc.radius + 1, tuned.sgm.p1, tuned.sgm.p2, tuned.sgm.p2_gamma, tuned.pyramid.levels,
              tuned.ncc.min_std, threads);
  std::printf("%-16s %9s | %-15s | %-15s | %-15s\n", "tile", "range", "defaults >3 >1 s", "flags >3 >1 s",
              "sgbm >3 >1 s");
  double sum[3][3] = {};
  for (const char* t : tiles) {
    // Images and truth decoded as the dataset's README states (bench/stereo_train.h).
    const dimkit::bench::RealPair pair = dimkit::bench::LoadRealPair(data, {"us3d_dfc2019", t, false});
    const RasterF &left = pair.left, &right = pair.right, &gt = pair.disparity;
    const int dmin = pair.dmin, dmax = pair.dmax;
    Scores s[3];
    double sec[3];
    int k = 0;
    const matching::MatchOptions* configs[] = {&defaults, &tuned};
    for (const matching::MatchOptions* o : configs) {
      std::vector<double> times;
      RasterF d;
      for (int r = 0; r < runs; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        d = matching::MatchStereo(left, right, dmin, dmax, *o).value;
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      s[k] = Score(d, gt);
      sec[k++] = Median(times);
    }
    cv::Mat l8(left.Height(), left.Width(), CV_8U), r8(left.Height(), left.Width(), CV_8U);
    for (int y = 0; y < left.Height(); ++y)
      for (int x = 0; x < left.Width(); ++x) {
        l8.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(left.At(x, y));
        r8.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(right.At(x, y));
      }
    const int nd = ((dmax - dmin + 1 + 15) / 16) * 16;
    cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(dmin, nd, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2,
                                                          cv::StereoSGBM::MODE_HH);
    cv::Mat disp;
    std::vector<double> ts;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      sgbm->compute(l8, r8, disp);
      ts.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    RasterF theirs(left.Width(), left.Height(), kInvalidDepth);
    for (int y = 0; y < disp.rows; ++y)
      for (int x = 0; x < disp.cols; ++x) {
        const int16_t v = disp.at<int16_t>(y, x);
        if (v >= dmin * 16) theirs.At(x, y) = v / 16.f;
      }
    s[2] = Score(theirs, gt);
    sec[2] = Median(ts);
    std::printf("%-16s %4d..%-4d | %5.1f %5.1f %4.1f | %5.1f %5.1f %4.1f | %5.1f %5.1f %4.1f\n", t, dmin, dmax,
                s[0].bad3, s[0].bad1, sec[0], s[1].bad3, s[1].bad1, sec[1], s[2].bad3, s[2].bad1, sec[2]);
    for (int m = 0; m < 3; ++m) { sum[m][0] += s[m].bad3; sum[m][1] += s[m].bad1; sum[m][2] += sec[m]; }
  }
  std::printf("%-16s %9s | %5.1f %5.1f %4.1f | %5.1f %5.1f %4.1f | %5.1f %5.1f %4.1f\n", "mean", "", sum[0][0] / 6,
              sum[0][1] / 6, sum[0][2] / 6, sum[1][0] / 6, sum[1][1] / 6, sum[1][2] / 6, sum[2][0] / 6, sum[2][1] / 6,
              sum[2][2] / 6);
  return 0;
}
