// libdimkit_pcl.so (io/pcl_module.h): PLY and PCD through PCL's generic PCLPointCloud2, which
// keeps each field's stored type: PCL's typed clouds (PointXYZ) are float and would lose
// centimetres at projected coordinates.
#include <cstring>
#include <new>
#include <stdexcept>

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include "core/error.h"
#include "io/cloud_io.h"
#include "io/pcl_module.h"

namespace dimkit::io {
namespace {

double ReadAs(const uint8_t* p, uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: { int8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::UINT8: return *p;
    case pcl::PCLPointField::INT16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::INT32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::UINT32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

int DatatypeBytes(uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: case pcl::PCLPointField::UINT8: return 1;
    case pcl::PCLPointField::INT16: case pcl::PCLPointField::UINT16: return 2;
    case pcl::PCLPointField::INT32: case pcl::PCLPointField::UINT32: case pcl::PCLPointField::FLOAT32: return 4;
    case pcl::PCLPointField::FLOAT64: return 8;
    default: return 0;
  }
}

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

PointCloud ReadWithPcl(const std::string& path, CloudFormat format) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int status = -1;
  try {
    if (format == CloudFormat::kPly) {
      pcl::PLYReader reader;
      int version = 0;
      status = reader.read(path, blob, origin, orientation, version, 0);
    } else {
      pcl::PCDReader reader;
      int version = 0;
      status = reader.read(path, blob, origin, orientation, version, 0);
    }
  } catch (const std::bad_alloc&) {
    throw;  // the caller says "out of memory"
  } catch (const std::exception& e) {
    // PCL's parsers index their token lists unchecked-then-.at() on malformed headers (a second
    // DATA line threw std::out_of_range): whatever it throws, the file is what is wrong.
    throw InputError(StrCat(path, ": PCL cannot parse the file (", e.what(), ")"));
  }
  DIMKIT_REQUIRE(status >= 0, path, ": PCL could not read the file (status ", status, ")");
  const pcl::PCLPointField* fx = FindField(blob, "x");
  const pcl::PCLPointField* fy = FindField(blob, "y");
  const pcl::PCLPointField* fz = FindField(blob, "z");
  DIMKIT_REQUIRE(fx && fy && fz, path, ": the cloud has no 'x', 'y', 'z' fields");
  const pcl::PCLPointField* fi = FindField(blob, "intensity");
  const size_t n = static_cast<size_t>(blob.width) * blob.height;
  // What PCL parsed out of a malformed header is not to be trusted either: every field read
  // must lie inside a point, every point inside the data.
  for (const pcl::PCLPointField* f : {fx, fy, fz, fi}) {
    if (!f) continue;
    const int bytes = DatatypeBytes(f->datatype);
    DIMKIT_REQUIRE(bytes > 0 && uint64_t(f->offset) + bytes <= blob.point_step, path, ": field '", f->name,
                   "' does not lie inside a point of ", blob.point_step, " bytes (a malformed header)");
  }
  DIMKIT_REQUIRE(uint64_t(n) * blob.point_step <= blob.data.size(), path, ": ", n, " points of ", blob.point_step,
                 " bytes, but PCL read ", blob.data.size(), " bytes (a malformed header)");
  PointCloud cloud;
  cloud.Reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = blob.data.data() + i * blob.point_step;
    const double x = ReadAs(p + fx->offset, fx->datatype);
    const double y = ReadAs(p + fy->offset, fy->datatype);
    const double z = ReadAs(p + fz->offset, fz->datatype);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;  // PCL's NaN = none
    const double inten = fi ? ReadAs(p + fi->offset, fi->datatype) : 0;
    cloud.PushBack(x, y, z, 0, 1, 1,
                   static_cast<uint16_t>(std::clamp(inten, 0.0, 65535.0)));
  }
  return cloud;
}

void WriteWithPcl(const std::string& path, const PointCloud& cloud, CloudFormat format) {
  pcl::PCLPointCloud2 blob;
  blob.height = 1;
  blob.width = static_cast<uint32_t>(cloud.Size());
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    pcl::PCLPointField f;
    f.name = names[k];
    f.offset = 8 * k;
    f.datatype = pcl::PCLPointField::FLOAT64;
    f.count = 1;
    blob.fields.push_back(f);
  }
  blob.point_step = 24;
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = true;
  blob.data.resize(static_cast<size_t>(blob.row_step));
  for (size_t i = 0; i < cloud.Size(); ++i) {
    const double xyz[3] = {cloud.x[i], cloud.y[i], cloud.z[i]};
    std::memcpy(blob.data.data() + i * 24, xyz, 24);
  }
  int status;
  if (format == CloudFormat::kPly) {
    pcl::PLYWriter writer;
    status = writer.writeBinary(path, blob);
  } else {
    pcl::PCDWriter writer;
    status = writer.writeBinary(path, blob);
  }
  if (status < 0) throw Error(StrCat(path, ": PCL could not write the file"));
}

// Exceptions stay on this side: an exit-style code and the message.
template <typename F>
int Guard(F&& f, std::string* error) {
  try {
    f();
    return 0;
  } catch (const InputError& e) {
    *error = e.what();
    return 2;
  } catch (const std::exception& e) {
    *error = e.what();
    return 1;
  }
}

CloudFormat FormatOf(int format) { return format == 0 ? CloudFormat::kPly : CloudFormat::kPcd; }

int Read(const char* path, int format, PointCloud* cloud, std::string* error) {
  return Guard([&] { *cloud = ReadWithPcl(path, FormatOf(format)); }, error);
}

int Write(const char* path, const PointCloud* cloud, int format, std::string* error) {
  return Guard([&] { WriteWithPcl(path, *cloud, FormatOf(format)); }, error);
}

}  // namespace
}  // namespace dimkit::io

extern "C" __attribute__((visibility("default"))) const dimkit::io::PclModuleApi* dimkit_pcl_module() {
  static const dimkit::io::PclModuleApi api = {&dimkit::io::Read, &dimkit::io::Write};
  return &api;
}
