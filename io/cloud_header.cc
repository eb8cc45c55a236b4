#include "io/cloud_header.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace dimkit::io {
namespace {

// A count from a header: a non-negative integer, whole token.
uint64_t Count(const std::string& token, const std::string& path, const std::string& line) {
  DIMKIT_REQUIRE(!token.empty() && token.find_first_not_of("0123456789") == std::string::npos && token.size() <= 15,
                 path, ": header line '", line, "': expected a non-negative count, got '", token, "'");
  return std::stoull(token);
}

int PlyTypeSize(const std::string& t) {
  static const std::map<std::string, int> sizes = {
      {"char", 1},  {"int8", 1},   {"uchar", 1},  {"uint8", 1},  {"short", 2},   {"int16", 2},  {"ushort", 2},
      {"uint16", 2}, {"int", 4},   {"int32", 4},  {"uint", 4},   {"uint32", 4},  {"float", 4},  {"float32", 4},
      {"double", 8}, {"float64", 8}};
  auto it = sizes.find(t);
  return it == sizes.end() ? 0 : it->second;
}

}  // namespace

void CheckPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  DIMKIT_REQUIRE(in.good(), path, ": cannot open");
  const uint64_t size = std::filesystem::file_size(path);
  std::string line;
  DIMKIT_REQUIRE(std::getline(in, line), path, ": not a PLY file (empty)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  // Exactly "ply": PCL splits lines at carriage returns too, so "ply\r...\robj_info..." read as
  // one line here hid header lines from this check (and crashed PCL).
  DIMKIT_REQUIRE(line == "ply", path, ": not a PLY file (its first line is not 'ply')");
  std::string format;
  struct Element {
    std::string line;
    uint64_t count = 0;
    uint64_t min_bytes = 0;  // per item: fixed sizes, list counts
    uint64_t values = 0;     // per item: scalar properties and lists (ASCII: at least 2 chars each)
  };
  std::vector<Element> elements;
  bool ended = false;
  for (int lines = 0; lines < 10000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // PCL's PLY parser splits a line one way to find its keyword and another to read it (a form
    // feed before obj_info failed an assertion inside PCL): every line must be plain text that
    // starts with a known keyword; comments may hold any text (UTF-8 names).
    std::istringstream s(line);
    std::string word;
    s >> word;
    DIMKIT_REQUIRE(!line.empty() && line[0] != ' ' && line[0] != '\t', path, ": PLY header line ", lines + 2,
                   line.empty() ? " is empty" : " starts with a blank");
    DIMKIT_REQUIRE(word == "format" || word == "comment" || word == "obj_info" || word == "element" ||
                       word == "property" || word == "end_header",
                   path, ": PLY header line ", lines + 2, ": '", word.substr(0, 40), "' is not a header keyword "
                   "(format, comment, obj_info, element, property, end_header): no 'end_header' before the data?");
    for (const char c : line)
      DIMKIT_REQUIRE(c == ' ' || c == '\t' || (c > ' ' && c < 127) || (word == "comment" && c < 0), path,
                     ": PLY header line ", lines + 2, " holds a byte that is not printable text");
    if (word == "end_header") {
      ended = true;
      break;
    }
    if (word == "format") {
      s >> format;
      DIMKIT_REQUIRE(format == "ascii" || format == "binary_little_endian" || format == "binary_big_endian", path,
                     ": header line '", line, "': unknown PLY format '", format, "'");
    } else if (word == "element") {
      Element e;
      std::string name, count;
      s >> name >> count;
      e.line = line;
      e.count = Count(count, path, line);
      elements.push_back(e);
    } else if (word == "property") {
      DIMKIT_REQUIRE(!elements.empty(), path, ": header line '", line, "': a property before any element");
      std::string type;
      s >> type;
      Element& e = elements.back();
      if (type == "list") {
        std::string count_type, item_type;
        s >> count_type >> item_type;
        DIMKIT_REQUIRE(PlyTypeSize(count_type) > 0 && PlyTypeSize(item_type) > 0, path, ": header line '", line,
                       "': unknown list types");
        e.min_bytes += uint64_t(PlyTypeSize(count_type));
      } else {
        DIMKIT_REQUIRE(PlyTypeSize(type) > 0, path, ": header line '", line, "': unknown property type '", type, "'");
        e.min_bytes += uint64_t(PlyTypeSize(type));
      }
      ++e.values;
    }
  }
  DIMKIT_REQUIRE(ended, path, ": no 'end_header' line in the PLY header");
  DIMKIT_REQUIRE(!format.empty(), path, ": no 'format' line in the PLY header");
  const uint64_t header = uint64_t(in.tellg());
  const uint64_t body = size > header ? size - header : 0;
  long double need = 0;
  for (const Element& e : elements) {
    // ASCII: every value takes a digit and a separator at least.
    const uint64_t per = format == "ascii" ? 2 * e.values : e.min_bytes;
    need += static_cast<long double>(e.count) * per;
    DIMKIT_REQUIRE(need <= static_cast<long double>(body) + 1, path, ": header line '", e.line, "' promises ", e.count,
                   " items of at least ", per, " bytes each, but the file has ", body, " bytes after its header");
  }
}

PcdHeader ReadPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  DIMKIT_REQUIRE(in.good(), path, ": cannot open");
  const uint64_t size = std::filesystem::file_size(path);
  std::map<std::string, std::vector<std::string>> h;
  std::map<std::string, std::string> lines;
  std::string line;
  // PCL takes a line as a key by its first letters ("COUNTxyz..." is COUNT) and trusts what follows
  // (a garbled COUNT line crashed PCL's reader): every header line must be one known key spelt
  // exactly, once, in printable ASCII.
  static const char* const kKeys[] = {"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT",
                                      "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  for (int n = 0; n < 100 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    for (const char c : line)
      DIMKIT_REQUIRE(c == ' ' || c == '\t' || (c > ' ' && c < 127), path, ": PCD header line ", n + 1,
                     " holds a byte that is not printable text");
    std::istringstream s(line);
    std::string key, v;
    s >> key;
    DIMKIT_REQUIRE(std::find(std::begin(kKeys), std::end(kKeys), key) != std::end(kKeys), path, ": PCD header line ",
                   n + 1, ": unknown key '", key.substr(0, 40), "'");
    if (key == "COLUMNS") key = "FIELDS";  // PCL's older name
    DIMKIT_REQUIRE(!h.count(key), path, ": PCD header: ", key, " given twice");
    while (s >> v) h[key].push_back(v);
    lines[key] = line;
    if (key == "DATA") break;
  }
  DIMKIT_REQUIRE(h.count("DATA") && !h["DATA"].empty(), path, ": no DATA line in the PCD header");
  for (const char* k : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT"})
    DIMKIT_REQUIRE(h.count(k) && !h[k].empty(), path, ": no ", k, " line in the PCD header");
  const size_t fields = h["FIELDS"].size();
  DIMKIT_REQUIRE(h["SIZE"].size() == fields && h["TYPE"].size() == fields &&
                     (!h.count("COUNT") || h["COUNT"].size() == fields),
                 path, ": header: FIELDS, SIZE, TYPE and COUNT list different numbers of fields");
  const uint64_t width = Count(h["WIDTH"][0], path, lines["WIDTH"]), height = Count(h["HEIGHT"][0], path, lines["HEIGHT"]);
  const uint64_t points = h.count("POINTS") ? Count(h["POINTS"][0], path, lines["POINTS"]) : width * height;
  DIMKIT_REQUIRE(static_cast<long double>(width) * height == points, path, ": header: POINTS ", points,
                 " is not WIDTH x HEIGHT (", width, " x ", height, ")");
  PcdHeader out;
  out.points = points;
  uint64_t point_bytes = 0, values = 0;
  for (size_t i = 0; i < fields; ++i) {
    const uint64_t s = Count(h["SIZE"][i], path, lines["SIZE"]);
    const uint64_t c = h.count("COUNT") ? Count(h["COUNT"][i], path, lines["COUNT"]) : 1;
    DIMKIT_REQUIRE(s == 1 || s == 2 || s == 4 || s == 8, path, ": header line '", lines["SIZE"], "': field sizes are 1, 2, 4 or 8");
    const std::string& t = h["TYPE"][i];
    DIMKIT_REQUIRE(t == "I" || t == "U" || (t == "F" && (s == 4 || s == 8)), path, ": header line '", lines["TYPE"],
                   "': field ", i + 1, " of type '", t, "' and size ", s, " (expected I or U, or F of size 4 or 8)");
    DIMKIT_REQUIRE(c >= 1 && c <= 1000000, path, ": header line '", lines["COUNT"], "': counts must be 1 to 1e6");
    out.fields.push_back({h["FIELDS"][i], int(s), t[0], int(c), point_bytes});
    point_bytes += s * c;
    values += c;
  }
  out.point_bytes = point_bytes;
  out.values = values;
  const uint64_t header = uint64_t(in.tellg());
  const uint64_t body = size > header ? size - header : 0;
  {
    // PCL reads the line after DATA as one more header line when it starts with FIELDS (or
    // COLUMNS), and crashed on a garbled one (fuzzing, ASan): refuse such data.
    char head[8] = {0};
    in.read(head, 7);
    const std::string start(head, size_t(in.gcount()));
    DIMKIT_REQUIRE(start.rfind("FIELDS", 0) != 0 && start.rfind("COLUMNS", 0) != 0, path,
                   ": the data after the DATA line begins with a ", start.substr(0, 6) == "FIELDS" ? "FIELDS" : "COLUMNS",
                   " header line (a second header?)");
    in.clear();
    in.seekg(std::streamoff(header));
  }
  const std::string data = h["DATA"][0];
  out.data = data;
  out.data_offset = header;
  if (data == "ascii") {
    DIMKIT_REQUIRE(static_cast<long double>(points) * 2 * values <= static_cast<long double>(body) + 1, path,
                   ": header says ", points, " points of ", values, " values, more than the ", body,
                   " bytes after its header can hold");
  } else if (data == "binary") {
    DIMKIT_REQUIRE(static_cast<long double>(points) * point_bytes <= static_cast<long double>(body), path,
                   ": header says ", points, " points of ", point_bytes, " bytes, but the file has ", body,
                   " bytes after its header");
  } else if (data == "binary_compressed") {
    uint32_t sizes[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sizes), sizeof(sizes));
    DIMKIT_REQUIRE(in.good(), path, ": binary_compressed data without its two size words");
    DIMKIT_REQUIRE(sizes[0] + uint64_t(8) <= body, path, ": compressed size ", sizes[0], " is more than the ", body,
                   " bytes after the header");
    DIMKIT_REQUIRE(uint64_t(sizes[1]) == points * point_bytes, path, ": uncompressed size ", sizes[1], " is not ",
                   points, " points x ", point_bytes, " bytes");
  } else {
    throw InputError(StrCat(path, ": header line '", lines["DATA"], "': unknown DATA '", data, "'"));
  }
  return out;
}

void CheckPcdHeader(const std::string& path) { (void)ReadPcdHeader(path); }

}  // namespace dimkit::io
