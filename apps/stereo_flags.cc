// dimkit stereo --left L --right R --out DISP.tif --disparities MIN,MAX: the flags.
#include <cmath>

#include <CLI/CLI.hpp>

#include "apps/args.h"
#include "apps/flag_util.h"
#include "core/error.h"

namespace dimkit::apps {

void AddStereoFlags(CLI::App* sub, StereoArgs* a) {
  sub->add_option("--left", a->left, "left image of a rectified pair (any GDAL format: PNG, PPM, PGM, TIFF)")->required();
  sub->add_option("--right", a->right, "right image, same size")->required();
  sub->add_option("--out", a->out, "left-image disparities, float32 .tif or .pfm, NaN = none")->required();
  AddRadiometryFlags(sub, &a->radiometry);
  sub->add_option_function<std::string>(
         "--disparities",
         [a](const std::string& s) {
           const auto [lo, hi] = ParseMinMax(s, "--disparities");
           DIMKIT_REQUIRE(lo == std::floor(lo) && hi == std::floor(hi) && std::fabs(lo) < 1e6 && std::fabs(hi) < 1e6,
                          "--disparities: expected MIN,MAX integers, got '", s, "'");
           DIMKIT_REQUIRE(lo <= hi, "--disparities: empty or inverted range ", lo, ",", hi);
           a->disparities = {static_cast<int>(lo), static_cast<int>(hi)};
         },
         "left (u, v) matches right (u - d, v)")
      ->type_name("MIN,MAX")
      ->required();
  AddSimilarityFlags(sub, &a->similarity);
  sub->add_option("--confidence", a->confidence, "also write the SGM confidence raster here");
  sub->add_option("--sidecar", a->sidecar, "JSON sidecar (default: --out with .json)");
  sub->add_option("--lr-tolerance", a->options.lr_tolerance, "left-right check, pixels (< 0 = off)")->capture_default_str();
  sub->add_flag("--fill-holes", a->options.fill_holes, "fill rejected pixels from the background side");
  sub->add_option("--max-memory", a->memory.max_gb, "GB; refuse a pair estimated above (0 = 80 % of RAM)")->capture_default_str();
  AddMatcherFlags(sub, &a->options);
  sub->footer(
      "Example:\n"
      "  dimkit stereo --left im2.ppm --right im6.ppm --disparities 0,31 --out disp.tif\n"
      "  dimkit eval --pred disp.tif --gt disp2.pgm --gt-scale 8 --zero-invalid --gsd 1 --threshold 1000");
}

}  // namespace dimkit::apps
