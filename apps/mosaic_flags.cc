// dimkit mosaic TILE.tif... --out DEPTH.tif [--blend core|feather]: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddMosaicFlags(CLI::App* sub, MosaicArgs* a) {
  sub->add_option("TILES", a->tiles, "depth rasters of dimkit match --tile, each with its sidecar (.json)")->required();
  sub->add_option("--out", a->out, "the whole reference's raster, .tif or .pfm")->required();
  sub->add_option_function<std::string>(
         "--blend", [a](const std::string& s) { a->options.blend = matching::ParseBlend(s); },
         "core: each pixel from the tile that owns it; feather: valid values weighted by their "
         "distance into each tile's region, over its margin")
      ->type_name("TEXT")
      ->default_str(matching::ToString(a->options.blend));
  sub->footer(
      "Example (a 2 x 2 split of a 6000 x 4000 reference):\n"
      "  for t in 0,0,3000,2000 3000,0,3000,2000 0,2000,3000,2000 3000,2000,3000,2000; do\n"
      "    dimkit match scene.json --ref a --tile $t --out tiles/a_${t//,/_}.tif; done\n"
      "  dimkit mosaic tiles/a_*.tif --out a_depth.tif");
}

}  // namespace dimkit::apps
