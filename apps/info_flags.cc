// dimkit info PATH [--json]: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddInfoFlags(CLI::App* sub, InfoArgs* a) {
  sub->add_option("PATH", a->paths,
                  "scene manifest, point cloud (.las .laz .ply .pcd .xyz), raster or camera JSON; a folder "
                  "of point clouds or several of them: the tiles' header bounds")
      ->required();
  sub->add_flag("--json", a->json, "print one JSON object instead of text");
  sub->footer(
      "Examples:\n"
      "  dimkit info scene.json                # validates: every image, camera, Lidar and GCP file\n"
      "  dimkit info lidar/tile_0.las --json   # points and bounds computed from the points\n"
      "  dimkit info gt/a/depth.tif --json     # size, type, valid count, min, max\n"
      "  dimkit info lidar/                    # every tile's header bounds and count, and their union");
}

}  // namespace dimkit::apps
