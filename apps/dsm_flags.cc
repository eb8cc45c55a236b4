// dimkit dsm MAP... | --lidar FILE... --out DSM.tif (--resolution R [--bounds ...] | --like FILE):
// the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddDsmFlags(CLI::App* sub, DsmArgs* a) {
  sub->add_option("MAPS", a->maps,
                  "depth (pinhole) or height (RPC) maps of match / fuse / mosaic, each found with its "
                  "camera through its sidecar (MAP.json), or through --scene and --ref");
  sub->add_option("--lidar", a->lidar, "point clouds (LAS, LAZ, PLY, PCD, XYZ) or folders of tiles, instead of maps")
      ->expected(1, -1);
  sub->add_option("--out", a->out, "the DSM: float32 GeoTIFF, NaN = no data; OUT.json beside it says how it was made")
      ->required();
  sub->add_option("--resolution", a->resolution, "cell side in the CRS's units (metres)");
  sub->add_option("--bounds", a->bounds, "min_x,min_y,max_x,max_y of the grid (default: the data's extent)")
      ->delimiter(',')
      ->expected(4);
  sub->add_option("--like", a->like, "take the grid (CRS, cells, extent) of this raster");
  sub->add_option("--crs", a->crs,
                  "CRS of the grid, e.g. EPSG:32631 (default: --like's, else the scene's, else the Lidar's "
                  "--lidar-crs)");
  sub->add_option("--lidar-crs", a->lidar_crs, "CRS of the Lidar's coordinates (default: the grid's)");
  sub->add_option("--scene", a->scene, "scene of the maps, when they have no sidecar");
  sub->add_option("--ref", a->ref, "image id of the maps, when they have no sidecar (one map)");
  sub->add_option("--statistic", a->statistic,
                  "per cell: median, max, min or mean of the contributions (default: median for maps, "
                  "max, i.e. the highest return, for the Lidar)");
  sub->add_option("--class", a->classes, "ASPRS classes of the Lidar kept, comma separated (default: all but noise)")
      ->delimiter(',');
  sub->add_option("--returns", a->returns, "Lidar returns kept: any, first or last")->capture_default_str();
  sub->add_flag("--keep-noise", a->keep_noise, "keep classes 7 and 18 (noise) when --class is not given");
  sub->add_option("--fill", a->fill,
                  "fill holes enclosed by data and at most N x N cells by linear interpolation across them "
                  "(0 = none)")
      ->capture_default_str();
  sub->add_option("--count", a->count_out, "also write the contributions per cell (float32 GeoTIFF)");
  sub->add_option("--spread", a->spread_out, "also write the standard deviation of the contributions per cell");
  sub->footer(
      "Grid: north-up, square cells; the geotransform's origin is the outer corner of the top-left\n"
      "cell, a point belongs to the cell that contains it, a value stands for its cell's centre.\n"
      "Examples:\n"
      "  dimkit dsm run/a.tif run/b.tif --out dsm_match.tif --resolution 0.5\n"
      "  dimkit dsm --lidar tiles/ --out dsm_lidar.tif --like dsm_match.tif --fill 3\n"
      "  dimkit eval --dsm --pred dsm_match.tif --gt dsm_lidar.tif --json match_vs_lidar.json");
}

}  // namespace dimkit::apps
