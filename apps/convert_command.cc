// dimkit convert IN OUT: any point cloud dimkit reads, written as LAS 1.4 (or PLY, PCD, XYZ by
// OUT's extension). LAS and LAZ input keep their point format and every record byte for byte,
// so this is also how users decompress LAZ.
#include <filesystem>
#include <ostream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/las.h"

namespace dimkit::apps {

void SetupConvert(CLI::App* sub, std::ostream* out, std::ostream* /*err*/) {
  struct Args {
    std::string in, out;
  };
  auto args = std::make_shared<Args>();
  sub->add_option("IN", args->in, "point cloud: .las, .laz, .ply, .pcd, .xyz")->required();
  sub->add_option("OUT", args->out, "output: .las (LAS 1.4), .ply, .pcd or .xyz")->required();
  sub->footer(
      "LAS and LAZ input keep their point format, every record byte for byte (extra bytes too) and\n"
      "every VLR and EVLR except the laszip and COPC ones, which describe the compressed layout;\n"
      "bounds and return counts are recomputed from the points. Other inputs and outputs carry what\n"
      "dimkit's point model holds: x, y, z, intensity, returns and class.\n"
      "Examples:\n"
      "  dimkit convert tile.laz tile.las          # decompress\n"
      "  dimkit convert cloud.ply cloud.las\n"
      "  dimkit convert tile.laz tile.ply          # whole cloud in memory (PCL writes PLY)");
  sub->callback([args, out] {
    const std::string& in = args->in;
    DIMKIT_REQUIRE(std::filesystem::exists(in), in, ": no such file");
    const std::string in_ext = io::LowerExtension(in);
    const std::string out_ext = io::LowerExtension(args->out);
    DIMKIT_REQUIRE(out_ext != ".laz", args->out,
                   ": dimkit decodes LAZ but does not encode it; write .las (or compress with 'laszip')");
    io::CloudFormatOf(in);          // refuses unknown input extensions with the list
    io::CloudFormatOf(args->out);   // and output ones
    DIMKIT_REQUIRE(std::filesystem::absolute(in) != std::filesystem::absolute(args->out), args->out,
                   ": is the input; write to another path");
    if ((in_ext == ".las" || in_ext == ".laz") && out_ext == ".las") {
      const io::LasConversion r = io::ConvertLasTo14(in, args->out, /*progress=*/true);
      *out << "wrote " << args->out << ": " << r.points << " points, LAS 1.4 point format " << r.point_format
           << ", " << r.vlrs_kept << " VLR(s) kept";
      for (const std::string& d : r.dropped) *out << "; dropped " << d;
      *out << "\n";
      return;
    }
    const PointCloud cloud = io::ReadPointCloud(in);
    io::WritePointCloud(args->out, cloud);
    *out << "wrote " << args->out << ": " << cloud.Size() << " points"
         << (out_ext == ".las" ? " (LAS 1.4 point format 6)" : "") << "\n";
  });
}

}  // namespace dimkit::apps
