// The real rectified pairs of ../shared/data/stereo-train (36 scenes) and ../shared/data/
// middlebury (tsukuba, venus), decoded as their README states (disparity per stored value,
// unknown values), and the split issue #26 asks for: the scenes dimkit-small trains on and the
// ones it is evaluated on, never both. Left (x, y) matches right (x - d, y) everywhere.
//
// Used by bench/real_stereo_bench (evaluation) and tools/train/stereo_train_export (training
// tiles in export-pairs' layout).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/raster.h"
#include "io/grey_io.h"
#include "io/raster_io.h"

namespace dimkit::bench {

struct RealPair {
  std::string dataset, scene;
  RasterF left, right;   // grey, 0-255 (dimkit's radiometry rule)
  RasterF disparity;     // left view, NaN = unknown
  RasterF disparity_right;  // right view where the dataset has it (else empty): occlusion by LR
  int dmin = 0, dmax = 0;   // the truth's range, +- 4 px
};

struct RealScene {
  std::string dataset, scene;
  bool held_out;  // evaluation only, never trained on
};

// Held out: 6 of Middlebury 2006, 2 of 2001, the 2014 scene, KITTI 2015, 3 of the 6 WorldView-3
// tiles, and ../shared/data/middlebury's tsukuba and venus (the pairs dimkit's docs quote).
inline std::vector<RealScene> RealScenes() {
  std::vector<RealScene> s;
  const char* m2006[] = {"Aloe", "Baby1", "Baby2", "Baby3", "Bowling1", "Bowling2", "Cloth1",
                         "Cloth2", "Cloth3", "Cloth4", "Flowerpots", "Lampshade1", "Lampshade2", "Midd1",
                         "Midd2", "Monopoly", "Plastic", "Rocks1", "Rocks2", "Wood1", "Wood2"};
  const std::vector<std::string> m2006_held = {"Aloe", "Bowling1", "Cloth3", "Lampshade1", "Rocks1", "Wood1"};
  for (const char* n : m2006)
    s.push_back({"middlebury2006", n, std::find(m2006_held.begin(), m2006_held.end(), n) != m2006_held.end()});
  for (const char* n : {"barn1", "barn2", "bull", "map", "poster", "sawtooth"})
    s.push_back({"middlebury2001", n, std::string(n) == "bull" || std::string(n) == "sawtooth"});
  s.push_back({"middlebury2014", "Motorcycle", true});
  s.push_back({"kitti2012", "000070", false});
  s.push_back({"kitti2015", "000046", true});
  for (const char* n : {"JAX_072_011_022", "JAX_079_006_007", "JAX_122_019_005"}) s.push_back({"us3d_dfc2019", n, false});
  for (const char* n : {"JAX_264_014_007", "JAX_280_021_020", "JAX_559_022_002"}) s.push_back({"us3d_dfc2019", n, true});
  s.push_back({"middlebury", "tsukuba", true});
  s.push_back({"middlebury", "venus", true});
  return s;
}

// ../shared/data (DIMKIT_SHARED/data when set); empty when absent.
inline std::string SharedData(const std::string& source_dir) {
  const char* root = std::getenv("DIMKIT_SHARED");
  const std::filesystem::path p = std::filesystem::path(root ? root : source_dir + "/../shared") / "data";
  return std::filesystem::exists(p / "stereo-train") ? p.string() : std::string();
}

inline RealPair LoadRealPair(const std::string& data, const RealScene& s) {
  namespace fs = std::filesystem;
  RealPair p;
  p.dataset = s.dataset;
  p.scene = s.scene;
  const std::string dir = (fs::path(data) / (s.dataset == "middlebury" ? "middlebury" : "stereo-train/" + s.dataset) /
                           s.scene).string() + "/";
  io::GreyImages grey;
  // Decodes a stored map: value * scale, `unknown` (or non-finite) -> NaN.
  auto decode = [](RasterF d, double scale, bool zero_unknown, double unknown_below) {
    for (float& v : d.Vector()) {
      if (!std::isfinite(v) || (zero_unknown && v == 0) || v <= unknown_below) v = NAN;
      else v = float(v * scale);
    }
    return d;
  };
  const double none = -1e30;
  if (s.dataset == "middlebury2006") {
    p.left = grey.Read(dir + "view1.png");
    p.right = grey.Read(dir + "view5.png");
    p.disparity = decode(io::ReadFloatRaster(dir + "disp1.png"), 1 / 3.0, true, none);
    p.disparity_right = decode(io::ReadFloatRaster(dir + "disp5.png"), 1 / 3.0, true, none);
  } else if (s.dataset == "middlebury2001") {
    const bool map = s.scene == "map";
    p.left = grey.Read(dir + (map ? "im0.pgm" : "im2.ppm"));
    p.right = grey.Read(dir + (map ? "im1.pgm" : "im6.ppm"));
    p.disparity = decode(io::ReadFloatRaster(dir + (map ? "disp0.pgm" : "disp2.pgm")), 1 / 8.0, false, none);
    p.disparity_right = decode(io::ReadFloatRaster(dir + (map ? "disp1.pgm" : "disp6.pgm")), 1 / 8.0, false, none);
  } else if (s.dataset == "middlebury2014") {
    p.left = grey.Read(dir + "im0.png");
    p.right = grey.Read(dir + "im1.png");
    p.disparity = decode(io::ReadPfm(dir + "disp0GT.pfm"), 1, false, none);
    p.disparity_right = decode(io::ReadPfm(dir + "disp1GT.pfm"), 1, false, none);
  } else if (s.dataset == "kitti2012") {
    p.left = grey.Read(dir + "image_0/000070_10.png");
    p.right = grey.Read(dir + "image_1/000070_10.png");
    p.disparity = decode(io::ReadFloatRaster(dir + "disp_noc/000070_10.png"), 1 / 256.0, true, none);
  } else if (s.dataset == "kitti2015") {
    p.left = grey.Read(dir + "image_2/000046_10.png");
    p.right = grey.Read(dir + "image_3/000046_10.png");
    p.disparity = decode(io::ReadFloatRaster(dir + "disp_occ_0/000046_10.png"), 1 / 256.0, true, none);
  } else if (s.dataset == "us3d_dfc2019") {
    const std::string b = dir + s.scene;
    p.left = grey.Read(b + "_LEFT_RGB.tif");
    p.right = grey.Read(b + "_RIGHT_RGB.tif");
    p.disparity = decode(io::ReadFloatRaster(b + "_LEFT_DSP.tif"), 1, false, -999);
  } else if (s.dataset == "middlebury") {
    // ../shared/data/middlebury: groundtruth.png at 16 (tsukuba) or 8 (venus) per pixel, 0 unknown;
    // nonocc.png is the non-occluded mask the Middlebury tables score.
    const bool tsukuba = s.scene == "tsukuba";
    p.left = grey.Read(dir + (tsukuba ? "im3.png" : "im2.ppm"));
    p.right = grey.Read(dir + (tsukuba ? "im4.png" : "im6.ppm"));
    p.disparity = decode(io::ReadFloatRaster(dir + "groundtruth.png"), tsukuba ? 1 / 16.0 : 1 / 8.0, true, none);
    const RasterF nonocc = io::ReadFloatRaster(dir + "nonocc.png");
    for (size_t i = 0; i < nonocc.Size(); ++i)
      if (nonocc.Data()[i] < 255) p.disparity.Data()[i] = NAN;
  } else {
    DIMKIT_CHECK(false);
  }
  DIMKIT_REQUIRE(p.disparity.Width() == p.left.Width() && p.disparity.Height() == p.left.Height(), dir,
                 ": truth and image differ in size");
  double lo = 1e9, hi = -1e9;
  for (float v : p.disparity.Vector())
    if (std::isfinite(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  p.dmin = int(std::floor(lo)) - 4;
  p.dmax = int(std::ceil(hi)) + 4;
  return p;
}

}  // namespace dimkit::bench
