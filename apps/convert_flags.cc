// dimkit convert IN OUT: the flags.
#include <CLI/CLI.hpp>

#include "apps/args.h"

namespace dimkit::apps {

void AddConvertFlags(CLI::App* sub, ConvertArgs* a) {
  sub->add_option("IN", a->in, "point cloud: .las, .laz, .ply, .pcd, .xyz")->required();
  sub->add_option("OUT", a->out, "output: .las (LAS 1.4), .ply, .pcd or .xyz")->required();
  sub->footer(
      "LAS and LAZ input keep their point format, every record byte for byte (extra bytes too) and\n"
      "every VLR and EVLR except the laszip and COPC ones, which describe the compressed layout;\n"
      "bounds and return counts are recomputed from the points. Other inputs and outputs carry what\n"
      "dimkit's point model holds: x, y, z, intensity, returns and class.\n"
      "Examples:\n"
      "  dimkit convert tile.laz tile.las          # decompress\n"
      "  dimkit convert cloud.ply cloud.las\n"
      "  dimkit convert tile.laz tile.ply          # whole cloud in memory (PCL writes PLY)");
}

}  // namespace dimkit::apps
