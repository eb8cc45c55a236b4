#include "pipelines/convert.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {

void ConvertOptions::Check() const {
  DIMKIT_REQUIRE(!in.empty() && !out.empty(), "convert: expected IN and OUT");
  DIMKIT_REQUIRE(io::LowerExtension(out) != ".laz", out,
                 ": dimkit decodes LAZ but does not encode it; write .las (or compress with 'laszip')");
}

std::string ConvertResult::Brief() const {
  std::ostringstream s;
  if (las14) {
    s << "wrote " << out << ": " << points << " points, LAS 1.4 point format " << point_format << ", " << vlrs_kept
      << " VLR(s) kept";
    for (const std::string& d : dropped) s << "; dropped " << d;
    s << "\n";
  } else {
    s << "wrote " << out << ": " << points << " points" << (las_out ? " (LAS 1.4 point format 6)" : "") << "\n";
  }
  return s.str();
}

nlohmann::json ConvertResult::ToJson() const {
  return {{"out", out}, {"points", points}, {"records_kept", las14}, {"point_format", point_format},
          {"vlrs_kept", vlrs_kept}, {"dropped", dropped}};
}

ConvertResult RunConvert(const ConvertOptions& a, const Log& /*log*/) {
  DIMKIT_REQUIRE(std::filesystem::exists(a.in), a.in, ": no such file");
  CheckOutputPaths({{"the input", a.in}}, {{"the output", a.out}});
  a.Check();
  const std::string in_ext = io::LowerExtension(a.in);
  const std::string out_ext = io::LowerExtension(a.out);
  io::CloudFormatOf(a.in);   // refuses unknown input extensions with the list
  io::CloudFormatOf(a.out);  // and output ones
  DIMKIT_REQUIRE(std::filesystem::absolute(a.in) != std::filesystem::absolute(a.out), a.out,
                 ": is the input; write to another path");
  ConvertResult r;
  r.out = a.out;
  if ((in_ext == ".las" || in_ext == ".laz") && out_ext == ".las") {
    const io::LasConversion c = io::ConvertLasTo14(a.in, a.out, /*progress=*/true);
    r.las14 = true;
    r.points = c.points;
    r.point_format = c.point_format;
    r.vlrs_kept = c.vlrs_kept;
    r.dropped = c.dropped;
    return r;
  }
  const PointCloud cloud = io::ReadPointCloud(a.in);
  io::WritePointCloud(a.out, cloud);
  r.points = cloud.Size();
  r.las_out = out_ext == ".las";
  return r;
}

}  // namespace dimkit::pipelines
