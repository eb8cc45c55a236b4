#include "io/pcd.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/error.h"
#include "io/cloud_header.h"

namespace dimkit::io {
namespace {

// One value of a field, from its bytes (little-endian, as PCL writes).
double Value(const uint8_t* p, const PcdHeader::Field& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      { double v; std::memcpy(&v, p, 8); return v; }
    case 'I':
      switch (f.size) {
        case 1: { int8_t v; std::memcpy(&v, p, 1); return v; }
        case 2: { int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { int32_t v; std::memcpy(&v, p, 4); return v; }
        default: { int64_t v; std::memcpy(&v, p, 8); return double(v); }
      }
    default:
      switch (f.size) {
        case 1: return *p;
        case 2: { uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { uint32_t v; std::memcpy(&v, p, 4); return v; }
        default: { uint64_t v; std::memcpy(&v, p, 8); return double(v); }
      }
  }
}

const PcdHeader::Field* Find(const PcdHeader& h, const char* name) {
  for (const auto& f : h.fields)
    if (f.name == name) return &f;
  return nullptr;
}

void Push(PointCloud* cloud, double x, double y, double z, double intensity) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return;
  const double i = std::isfinite(intensity) ? std::clamp(intensity, 0.0, 65535.0) : 0.0;
  cloud->PushBack(x, y, z, 0, 1, 1, static_cast<uint16_t>(i));
}

std::vector<uint8_t> ReadBytes(std::ifstream& in, uint64_t n, const std::string& path) {
  std::vector<uint8_t> b(n);
  in.read(reinterpret_cast<char*>(b.data()), std::streamsize(n));
  DIMKIT_REQUIRE(uint64_t(in.gcount()) == n, path, ": the data ends after ", in.gcount(), " of ", n, " bytes");
  return b;
}

}  // namespace

bool LzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_size;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    size_t ctrl = *ip++;
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      ++ctrl;
      if (size_t(out_end - op) < ctrl || size_t(in_end - ip) < ctrl) return false;
      std::memcpy(op, ip, ctrl);
      op += ctrl;
      ip += ctrl;
    } else {  // a back reference: length (3 bits, extended by a byte), offset (13 bits)
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return false;
        len += *ip++;
      }
      if (ip >= in_end) return false;
      const size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (size_t(op - out) < back || size_t(out_end - op) < len) return false;
      const uint8_t* ref = op - back;
      for (size_t k = 0; k < len; ++k) *op++ = *ref++;  // byte by byte: runs may overlap
    }
  }
  return op == out_end;
}

PointCloud ReadPcd(const std::string& path) {
  const PcdHeader h = ReadPcdHeader(path);
  const PcdHeader::Field *fx = Find(h, "x"), *fy = Find(h, "y"), *fz = Find(h, "z"), *fi = Find(h, "intensity");
  DIMKIT_REQUIRE(fx && fy && fz, path, ": the cloud has no 'x', 'y', 'z' fields");
  std::ifstream in(path, std::ios::binary);
  DIMKIT_REQUIRE(in.good(), path, ": cannot open");
  in.seekg(std::streamoff(h.data_offset));
  PointCloud cloud;
  cloud.Reserve(h.points);
  if (h.data == "ascii") {
    // The index of each field's first value in a line's values.
    auto index = [&](const PcdHeader::Field* f) {
      size_t k = 0;
      for (const auto& g : h.fields) {
        if (&g == f) return k;
        k += size_t(g.count);
      }
      return k;
    };
    const size_t ix = index(fx), iy = index(fy), iz = index(fz), ii = fi ? index(fi) : 0;
    std::vector<double> v(h.values);
    std::string line;
    uint64_t line_no = 0;
    for (uint64_t p = 0; p < h.points; ++p) {
      do {
        DIMKIT_REQUIRE(std::getline(in, line), path, ": the data ends at point ", p + 1, " of ", h.points);
        ++line_no;
      } while (line.find_first_not_of(" \t\r") == std::string::npos);
      const char* c = line.c_str();
      for (uint64_t k = 0; k < h.values; ++k) {
        char* end = nullptr;
        v[k] = std::strtod(c, &end);
        DIMKIT_REQUIRE(end != c, path, ": data line ", line_no, " (point ", p + 1, ") has ", k, " values, the header says ",
                       h.values);
        c = end;
      }
      Push(&cloud, v[ix], v[iy], v[iz], fi ? v[ii] : 0.0);
    }
  } else if (h.data == "binary") {
    const std::vector<uint8_t> b = ReadBytes(in, h.points * h.point_bytes, path);
    for (uint64_t p = 0; p < h.points; ++p) {
      const uint8_t* q = b.data() + p * h.point_bytes;
      Push(&cloud, Value(q + fx->offset, *fx), Value(q + fy->offset, *fy), Value(q + fz->offset, *fz),
           fi ? Value(q + fi->offset, *fi) : 0.0);
    }
  } else {  // binary_compressed: two sizes, then LZF of the fields one after the other
    uint32_t sizes[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sizes), sizeof(sizes));
    const std::vector<uint8_t> packed = ReadBytes(in, sizes[0], path);
    std::vector<uint8_t> b(h.points * h.point_bytes);
    DIMKIT_REQUIRE(LzfDecompress(packed.data(), packed.size(), b.data(), b.size()), path,
                   ": the compressed data is corrupt (its LZF stream does not give ", b.size(), " bytes)");
    // Field f of point p: after every earlier field's column, at p times its bytes per point.
    auto column = [&](const PcdHeader::Field* f) {
      uint64_t start = 0;
      for (const auto& g : h.fields) {
        if (&g == f) break;
        start += h.points * uint64_t(g.size) * uint64_t(g.count);
      }
      return start;
    };
    const uint64_t cx = column(fx), cy = column(fy), cz = column(fz), ci = fi ? column(fi) : 0;
    auto at = [&](uint64_t col, const PcdHeader::Field* f, uint64_t p) {
      return Value(b.data() + col + p * uint64_t(f->size) * uint64_t(f->count), *f);
    };
    for (uint64_t p = 0; p < h.points; ++p)
      Push(&cloud, at(cx, fx, p), at(cy, fy, p), at(cz, fz, p), fi ? at(ci, fi, p) : 0.0);
  }
  return cloud;
}

}  // namespace dimkit::io
