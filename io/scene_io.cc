#include "io/scene_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Dense>
#include <cpl_error.h>
#include <cpl_minixml.h>
#include <gdal_priv.h>

#include "core/error.h"
#include "core/json_fields.h"
#include "core/rpc_gdal.h"
#include "io/atomic_file.h"
#include "io/raster_io.h"

namespace dimkit::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Fields = JsonFields;

std::string RelativeTo(const std::string& path, const std::string& dir) {
  if (path.empty()) return path;
  std::error_code ec;
  const fs::path rel = fs::relative(fs::absolute(path), fs::absolute(dir), ec);
  return (ec || rel.empty()) ? path : rel.generic_string();
}

Eigen::Matrix3d ParseRotation(Fields& f) {
  const json& r = f.Get("rotation");
  DIMKIT_REQUIRE(r.is_array() && r.size() == 3, f.File(),
                 ": field 'rotation': expected a 3x3 array (rows of the world-to-camera R)");
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i) {
    DIMKIT_REQUIRE(r[i].is_array() && r[i].size() == 3, f.File(), ": field 'rotation[", i,
                   "]': expected 3 numbers");
    for (int k = 0; k < 3; ++k) {
      DIMKIT_REQUIRE(r[i][k].is_number(), f.File(), ": field 'rotation[", i, "][", k,
                     "]': expected a number, got ", JsonTypeName(r[i][k]));
      R(i, k) = r[i][k].get<double>();
    }
  }
  const double ortho = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  DIMKIT_REQUIRE(ortho < 1e-6, f.File(), ": field 'rotation': not orthonormal (|R R^T - I| = ",
                 ortho, ", expected < 1e-6)");
  DIMKIT_REQUIRE(R.determinant() > 0, f.File(),
                 ": field 'rotation': determinant is -1 (a reflection, not a rotation)");
  return R;
}

// ---- CSV ------------------------------------------------------------------------------------

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  for (char c : line) {
    if (c == ',') { out.push_back(cell); cell.clear(); }
    else if (c != '\r') cell += c;
  }
  out.push_back(cell);
  for (auto& s : out) {
    const size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? "" : s.substr(b, e - b + 1);
  }
  return out;
}

struct Csv {
  std::string file;
  std::map<std::string, size_t> columns;
  std::vector<std::pair<size_t, std::vector<std::string>>> rows;  // (line number, cells)

  bool HasColumn(const std::string& name) const { return columns.count(name) > 0; }
  const std::string& Cell(size_t row, const std::string& col) const {
    return rows[row].second[columns.at(col)];
  }
  double Number(size_t row, const std::string& col) const {
    const std::string& s = Cell(row, col);
    double v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    DIMKIT_REQUIRE(!s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size() &&
                       std::isfinite(v),
                   file, ": line ", rows[row].first, ": column '", col,
                   "': expected a number, got '", s, "'");
    return v;
  }
};

Csv ReadCsv(const std::string& path, const std::vector<std::string>& required,
            const std::vector<std::string>& optional) {
  std::ifstream in(path);
  DIMKIT_REQUIRE(in.good(), path, ": cannot open (missing or unreadable)");
  Csv csv;
  csv.file = path;
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (csv.columns.empty()) {
      for (size_t i = 0; i < cells.size(); ++i) {
        const std::string& name = cells[i];
        const bool known = std::count(required.begin(), required.end(), name) ||
                           std::count(optional.begin(), optional.end(), name);
        std::string all;
        for (const auto& c : required) all += (all.empty() ? "" : ",") + c;
        for (const auto& c : optional) all += "," + c;
        DIMKIT_REQUIRE(known, path, ": line ", line_no, ": unknown column '", name,
                       "' (expected the header to name columns among: ", all, ")");
        DIMKIT_REQUIRE(!csv.columns.count(name), path, ": line ", line_no, ": column '", name,
                       "' appears twice");
        csv.columns[name] = i;
      }
      for (const auto& r : required)
        DIMKIT_REQUIRE(csv.columns.count(r), path, ": header line: required column '", r,
                       "' is missing");
      continue;
    }
    DIMKIT_REQUIRE(cells.size() == csv.columns.size(), path, ": line ", line_no, ": expected ",
                   csv.columns.size(), " comma-separated values, got ", cells.size());
    csv.rows.emplace_back(line_no, cells);
  }
  DIMKIT_REQUIRE(!csv.columns.empty(), path, ": empty file (a header line is required)");
  return csv;
}

std::string FormatDouble(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// ---- RPC ------------------------------------------------------------------------------------

// GDAL's metadata keys for the ten scalars and four coefficient lists.
const char* kRpcScalars[10] = {"LINE_OFF", "SAMP_OFF", "LAT_OFF", "LONG_OFF", "HEIGHT_OFF",
                               "LINE_SCALE", "SAMP_SCALE", "LAT_SCALE", "LONG_SCALE",
                               "HEIGHT_SCALE"};
const char* kRpcLists[4] = {"LINE_NUM_COEFF", "LINE_DEN_COEFF", "SAMP_NUM_COEFF",
                            "SAMP_DEN_COEFF"};

double* ScalarSlot(RpcCoefficients* c, int i) {
  double* slots[10] = {&c->line_off, &c->samp_off, &c->lat_off, &c->long_off, &c->height_off,
                       &c->line_scale, &c->samp_scale, &c->lat_scale, &c->long_scale,
                       &c->height_scale};
  return slots[i];
}
std::array<double, 20>* ListSlot(RpcCoefficients* c, int i) {
  std::array<double, 20>* slots[4] = {&c->line_num, &c->line_den, &c->samp_num, &c->samp_den};
  return slots[i];
}

double ParseRpcNumber(const std::string& s, const std::string& path, const std::string& key) {
  double v = 0;
  std::string t = s;
  if (!t.empty() && t[0] == '+') t.erase(0, 1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  DIMKIT_REQUIRE(!t.empty() && r.ec == std::errc() && std::isfinite(v), path, ": field '", key,
                 "': expected a number, got '", s, "'");
  return v;
}

// "KEY: value [unit]" lines (_RPC.TXT, OSSIM keyword lists): key without blanks -> first word of
// the value; lines without a colon are skipped.
std::map<std::string, std::string> ReadKeyValueLines(const std::string& path) {
  std::ifstream in(path);
  DIMKIT_REQUIRE(in.good(), path, ": cannot open (missing or unreadable)");
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(in, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon);
    key.erase(std::remove_if(key.begin(), key.end(), ::isspace), key.end());
    std::istringstream rest(line.substr(colon + 1));
    std::string value;
    rest >> value;
    kv[key] = value;
  }
  return kv;
}

// _RPC.TXT: "KEY: value [unit]" lines, coefficients as LINE_NUM_COEFF_1 ... _20.
RpcCoefficients ParseRpcTxt(const std::string& path) {
  std::map<std::string, std::string> kv = ReadKeyValueLines(path);
  RpcCoefficients c;
  for (int i = 0; i < 10; ++i) {
    DIMKIT_REQUIRE(kv.count(kRpcScalars[i]), path, ": field '", kRpcScalars[i],
                   "' is missing (expected an RPC00B _RPC.TXT file)");
    *ScalarSlot(&c, i) = ParseRpcNumber(kv[kRpcScalars[i]], path, kRpcScalars[i]);
  }
  for (int l = 0; l < 4; ++l)
    for (int k = 0; k < 20; ++k) {
      const std::string key = StrCat(kRpcLists[l], "_", k + 1);
      DIMKIT_REQUIRE(kv.count(key), path, ": field '", key, "' is missing");
      (*ListSlot(&c, l))[k] = ParseRpcNumber(kv[key], path, key);
    }
  return c;
}

// .RPB: "name = value;" and "name = ( v1, v2, ... );" inside BEGIN_GROUP = IMAGE.
RpcCoefficients ParseRpb(const std::string& path) {
  const std::string text = ReadTextFile(path);
  std::map<std::string, std::vector<std::string>> kv;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t eq = text.find('=', pos);
    if (eq == std::string::npos) break;
    const size_t semi = text.find(';', eq);
    if (semi == std::string::npos) break;
    std::string key = text.substr(pos, eq - pos);
    key.erase(std::remove_if(key.begin(), key.end(), ::isspace), key.end());
    std::string value = text.substr(eq + 1, semi - eq - 1);
    std::replace_if(value.begin(), value.end(),
                    [](char ch) { return ch == '(' || ch == ')' || ch == ',' || ch == '\n' ||
                                         ch == '\r' || ch == '\t'; }, ' ');
    std::istringstream vs(value);
    std::vector<std::string> values;
    for (std::string t; vs >> t;) values.push_back(t);
    kv[key] = values;
    pos = semi + 1;
  }
  const char* names[10] = {"lineOffset", "sampOffset", "latOffset", "longOffset", "heightOffset",
                           "lineScale", "sampScale", "latScale", "longScale", "heightScale"};
  const char* lists[4] = {"lineNumCoef", "lineDenCoef", "sampNumCoef", "sampDenCoef"};
  RpcCoefficients c;
  for (int i = 0; i < 10; ++i) {
    DIMKIT_REQUIRE(kv.count(names[i]) && kv[names[i]].size() == 1, path, ": field '", names[i],
                   "' is missing or not one number (expected an RPC00B .RPB file)");
    *ScalarSlot(&c, i) = ParseRpcNumber(kv[names[i]][0], path, names[i]);
  }
  for (int l = 0; l < 4; ++l) {
    DIMKIT_REQUIRE(kv.count(lists[l]) && kv[lists[l]].size() == 20, path, ": field '", lists[l],
                   "': expected 20 coefficients");
    for (int k = 0; k < 20; ++k)
      (*ListSlot(&c, l))[k] = ParseRpcNumber(kv[lists[l]][k], path, lists[l]);
  }
  return c;
}

// OSSIM keyword list (.geom, as CARS and shareloc write them): "key:  value" lines, RPC00B
// coefficients in polynomial_format B as line_num_coeff_00 ... _19; offsets 0-based, GDAL's
// corner-based pixels (the same numbers as a GeoTIFF RPC tag of the same camera).
RpcCoefficients ParseOssimGeom(const std::string& path) {
  std::map<std::string, std::string> kv = ReadKeyValueLines(path);
  auto need = [&](const std::string& key) -> const std::string& {
    DIMKIT_REQUIRE(kv.count(key), path, ": field '", key, "' is missing (expected an OSSIM RPC keyword list, "
                   "polynomial_format B)");
    return kv[key];
  };
  const std::string& format = need("polynomial_format");
  DIMKIT_REQUIRE(format == "B", path, ": field 'polynomial_format': expected B (RPC00B), got '", format, "'");
  RpcCoefficients c;
  for (int i = 0; i < 10; ++i) {
    std::string key = kRpcScalars[i];
    std::transform(key.begin(), key.end(), key.begin(), ::tolower);
    *ScalarSlot(&c, i) = ParseRpcNumber(need(key), path, key);
  }
  for (int l = 0; l < 4; ++l)
    for (int k = 0; k < 20; ++k) {
      std::string key = StrCat(kRpcLists[l], "_", k < 10 ? "0" : "", k);
      std::transform(key.begin(), key.end(), key.begin(), ::tolower);
      (*ListSlot(&c, l))[k] = ParseRpcNumber(need(key), path, key);
    }
  return c;
}

// DIMAP v2 RPC_*.XML (Pleiades, SPOT 6/7): the Inverse_Model (ground -> image) coefficients in
// RPC00B order, the offsets and scales in RFM_Validity. DIMAP counts pixels from 1: its
// SAMP_OFF / LINE_OFF are one more than GDAL's corner-based 0-based ones.
RpcCoefficients ParseDimapRpc(const std::string& path) {
  const std::string text = ReadTextFile(path);
  CPLPushErrorHandler(CPLQuietErrorHandler);  // dimkit names the file itself
  CPLXMLNode* root = CPLParseXMLString(text.c_str());
  CPLPopErrorHandler();
  DIMKIT_REQUIRE(root != nullptr, path, ": not XML (expected a DIMAP v2 RPC file)");
  struct Free { CPLXMLNode* n; ~Free() { CPLDestroyXMLNode(n); } } guard{root};
  const CPLXMLNode* doc = CPLSearchXMLNode(root, "=Dimap_Document");
  const CPLXMLNode* inverse = doc ? CPLGetXMLNode(doc, "Rational_Function_Model.Global_RFM.Inverse_Model") : nullptr;
  const CPLXMLNode* validity = doc ? CPLGetXMLNode(doc, "Rational_Function_Model.Global_RFM.RFM_Validity") : nullptr;
  DIMKIT_REQUIRE(inverse && validity, path, ": no Rational_Function_Model.Global_RFM.Inverse_Model and RFM_Validity "
                 "(expected a DIMAP v2 RPC file, RPC_*.XML)");
  auto value = [&](const CPLXMLNode* parent, const std::string& key) {
    const char* v = CPLGetXMLValue(parent, key.c_str(), nullptr);
    DIMKIT_REQUIRE(v != nullptr, path, ": field '", key, "' is missing");
    return ParseRpcNumber(v, path, key);
  };
  RpcCoefficients c;
  for (int i = 0; i < 10; ++i) *ScalarSlot(&c, i) = value(validity, kRpcScalars[i]);
  c.samp_off -= 1;
  c.line_off -= 1;
  for (int l = 0; l < 4; ++l)
    for (int k = 0; k < 20; ++k) (*ListSlot(&c, l))[k] = value(inverse, StrCat(kRpcLists[l], "_", k + 1));
  return c;
}

RpcCoefficients ReadRpcFromRaster(const std::string& path) {
  EnsureGdal();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  GDALDatasetH d = GDALOpen(path.c_str(), GA_ReadOnly);
  CPLPopErrorHandler();
  DIMKIT_REQUIRE(d != nullptr, path, ": cannot read RPC coefficients (not _RPC.TXT, .RPB, or a "
                 "raster GDAL opens)");
  char** md = GDALGetMetadata(d, "RPC");
  GDALRPCInfoV2 info{};
  const int ok = md ? GDALExtractRPCInfoV2(md, &info) : 0;
  GDALClose(d);
  DIMKIT_REQUIRE(ok, path, ": the raster has no RPC metadata");
  return RpcFromGdal(info);
}

std::string Upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::toupper(ch); });
  return s;
}

}  // namespace

std::string ResolvePath(const std::string& anchor_file, const std::string& relative) {
  const fs::path rel(relative);
  if (rel.is_absolute()) return rel.lexically_normal().string();
  return (fs::absolute(anchor_file).parent_path() / rel).lexically_normal().string();
}

namespace {

// "line:column" of byte `offset` of `text`.
std::string LineColumn(const std::string& text, size_t offset) {
  size_t line = 1, col = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') { ++line; col = 1; } else { ++col; }
  }
  return StrCat(line, ":", col);
}

// The first number literal of `text` that a double cannot hold (1e999), with its position.
std::string FirstOverflow(const std::string& text) {
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') { in_string = true; continue; }
    if (c == '-' || (c >= '0' && c <= '9')) {
      size_t j = i;
      while (j < text.size() && std::strchr("+-0123456789.eE", text[j])) ++j;
      const std::string token = text.substr(i, j - i);
      const double v = std::strtod(token.c_str(), nullptr);
      if (!std::isfinite(v)) return StrCat(LineColumn(text, i), ": the number ", token, " does not fit a double");
      i = j - 1;
    }
  }
  return "a number does not fit a double";
}

}  // namespace

json ReadJsonFile(const std::string& path) {
  const std::string text = ReadTextFile(path);
  // Duplicate keys would silently keep the last value: refuse them, naming the field.
  std::vector<std::set<std::string>> keys;
  std::vector<std::string> where;  // the key path of the objects open
  std::string last_key;
  auto callback = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        keys.emplace_back();
        where.push_back(last_key);
        last_key.clear();
        break;
      case json::parse_event_t::object_end:
        keys.pop_back();
        where.pop_back();
        break;
      case json::parse_event_t::key: {
        last_key = parsed.get<std::string>();
        if (!keys.back().insert(last_key).second) {
          std::string field;
          for (size_t i = 1; i < where.size(); ++i)
            if (!where[i].empty()) field += where[i] + ".";
          throw InputError(StrCat(path, ": field '", field, last_key, "' is given twice"));
        }
        break;
      }
      case json::parse_event_t::array_start:
        where.push_back(last_key);
        last_key.clear();
        break;
      case json::parse_event_t::array_end:
        where.pop_back();
        break;
      default:
        break;
    }
    return true;
  };
  try {
    return json::parse(text, callback);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into line:column for humans.
    throw InputError(StrCat(path, ":", LineColumn(text, e.byte > 0 ? e.byte - 1 : 0), ": invalid JSON"));
  } catch (const json::out_of_range&) {
    throw InputError(StrCat(path, ":", FirstOverflow(text)));
  } catch (const json::exception& e) {
    throw InputError(StrCat(path, ": invalid JSON (", e.what(), ")"));
  }
}

void WriteJsonFile(const std::string& path, const json& j) { WriteTextFile(path, j.dump(2) + "\n"); }

RpcCoefficients ReadRpcCoefficients(const std::string& path) {
  DIMKIT_REQUIRE(fs::exists(path), path, ": no such file");
  const std::string up = Upper(path);
  auto ends = [&](const std::string& s) { return up.size() >= s.size() && up.compare(up.size() - s.size(), s.size(), s) == 0; };
  const RpcCoefficients c = ends(".TXT")    ? ParseRpcTxt(path)
                            : ends(".RPB")  ? ParseRpb(path)
                            : ends(".GEOM") ? ParseOssimGeom(path)
                            : ends(".XML")  ? ParseDimapRpc(path)
                                            : ReadRpcFromRaster(path);
  // Corrupt coefficients refused here, naming the file and the coefficient: later they would
  // surface as "overlaps no other image" or "0 SIFT matches".
  const std::string problem = RpcProblem(c);
  DIMKIT_REQUIRE(problem.empty(), path, ": RPC ", problem);
  return c;
}

void WriteRpcTxt(const std::string& path, const RpcCoefficients& rpc) {
  std::ostringstream s;
  s.precision(17);
  const char* units[10] = {"pixels", "pixels", "degrees", "degrees", "meters",
                           "pixels", "pixels", "degrees", "degrees", "meters"};
  RpcCoefficients c = rpc;
  for (int i = 0; i < 10; ++i) s << kRpcScalars[i] << ": " << *ScalarSlot(&c, i) << " " << units[i] << "\n";
  for (int l = 0; l < 4; ++l)
    for (int k = 0; k < 20; ++k) s << kRpcLists[l] << "_" << k + 1 << ": " << (*ListSlot(&c, l))[k] << "\n";
  WriteTextFile(path, s.str());
}

namespace {

// "distortion" (OpenCV's coefficients, formats.md) or "lens" (any model of core/lens.h), not both.
Lens ReadLens(Fields& f, double fx) {
  const std::string& path = f.File();
  DIMKIT_REQUIRE(!(f.Has("distortion") && f.Has("lens")), path,
                 ": fields 'distortion' and 'lens' both given (one describes the lens)");
  Lens lens;
  if (f.Has("distortion")) {
    Fields fd(f.Get("distortion"), path, "distortion");
    lens.model = LensModel::kOpenCv;
    // formats.md's five; the rational k4-k6 go in "lens".
    const auto& names = LensCoefficientNames(LensModel::kOpenCv);
    for (size_t i = 0; i < 5; ++i)
      if (fd.Has(names[i])) lens.c[i] = fd.Number(names[i]);
    fd.Finish();
    return lens;
  }
  if (!f.Has("lens")) return lens;
  Fields fl(f.Get("lens"), path, "lens");
  const std::string name = fl.String("model");
  const std::optional<LensModel> model = LensModelFromName(name);
  DIMKIT_REQUIRE(model.has_value(), path, ": field 'lens.model': unknown lens model '", name,
                 "' (expected none, opencv, opencv_fisheye, fov, thin_prism_fisheye, metashape or micmac)");
  lens.model = *model;
  if (lens.model != LensModel::kMicmac) {
    const auto& names = LensCoefficientNames(lens.model);
    for (size_t i = 0; i < names.size(); ++i)
      if (fl.Has(names[i])) lens.c[i] = fl.Number(names[i]);
    DIMKIT_REQUIRE(lens.model != LensModel::kFov || fl.Has("omega"), path, ": field 'lens.omega' is missing");
    if (lens.model == LensModel::kMetashape) lens.c[8] /= fx, lens.c[9] /= fx;  // pixels -> over f
    fl.Finish();
    return lens;
  }
  const std::vector<double> frame = fl.Numbers("frame", 3);
  DIMKIT_REQUIRE(frame[0] > 0, path, ": field 'lens.frame[0]': expected a positive scale, got ", frame[0]);
  lens.frame_scale = frame[0], lens.frame_x = frame[1], lens.frame_y = frame[2];
  if (fl.Has("inverse")) {
    const json& v = fl.Get("inverse");
    DIMKIT_REQUIRE(v.is_boolean(), path, ": field 'lens.inverse': expected true or false");
    lens.inverse = v.get<bool>();
  }
  if (fl.Has("affine")) {
    const std::vector<double> a = fl.Numbers("affine", 6);
    std::copy(a.begin(), a.end(), lens.affine.begin());
    lens.has_affine = true;
  }
  const json& terms = fl.Get("terms");
  DIMKIT_REQUIRE(terms.is_array(), path, ": field 'lens.terms': expected an array");
  for (size_t i = 0; i < terms.size(); ++i) {
    Fields ft(terms[i], path, StrCat("lens.terms[", i, "]"));
    MicmacTerm t;
    const std::string kind = ft.String("kind");
    bool known = false;
    for (auto k : {MicmacTerm::Kind::kRadial, MicmacTerm::Kind::kFraser, MicmacTerm::Kind::kEbner,
                   MicmacTerm::Kind::kDcBrown})
      if (kind == MicmacTermName(k)) t.kind = k, known = true;
    DIMKIT_REQUIRE(known, path, ": field '", ft.Name("kind"), "': unknown term '", kind,
                   "' (expected radial, fraser, ebner or dcbrown)");
    const json& k = ft.Get("k");
    DIMKIT_REQUIRE(k.is_array(), path, ": field '", ft.Name("k"), "': expected an array of numbers");
    for (const json& v : k) {
      DIMKIT_REQUIRE(v.is_number() && std::isfinite(v.get<double>()), path, ": field '", ft.Name("k"),
                     "': expected finite numbers");
      t.k.push_back(v.get<double>());
    }
    const bool radial = t.kind == MicmacTerm::Kind::kRadial || t.kind == MicmacTerm::Kind::kFraser;
    if (radial) {
      const std::vector<double> c = ft.Numbers("centre", 2);
      t.cx = c[0], t.cy = c[1];
      if (ft.Has("rmax")) t.rmax = ft.Positive("rmax");
    } else {
      t.state = ft.Positive("state");
      const size_t want = t.kind == MicmacTerm::Kind::kEbner ? 12 : 14;
      DIMKIT_REQUIRE(t.k.size() == want, path, ": field '", ft.Name("k"), "': ", kind, " has ", want,
                     " parameters, got ", t.k.size());
    }
    if (t.kind == MicmacTerm::Kind::kFraser)
      for (auto [key, slot] : {std::pair{"p1", &t.p1}, {"p2", &t.p2}, {"b1", &t.b1}, {"b2", &t.b2}})
        if (ft.Has(key)) *slot = ft.Number(key);
    ft.Finish();
    lens.terms.push_back(std::move(t));
  }
  fl.Finish();
  return lens;
}

json LensToJson(const PinholeCamera& cam) {
  const Lens& lens = cam.lens();
  json j;
  j["model"] = LensModelName(lens.model);
  if (lens.model != LensModel::kMicmac) {
    const auto& names = LensCoefficientNames(lens.model);
    for (size_t i = 0; i < names.size(); ++i)
      j[names[i]] = lens.model == LensModel::kMetashape && i >= 8 ? lens.c[i] * cam.fx() : lens.c[i];
    return j;
  }
  j["frame"] = {lens.frame_scale, lens.frame_x, lens.frame_y};
  if (lens.inverse) j["inverse"] = true;
  if (lens.has_affine) j["affine"] = lens.affine;
  json terms = json::array();
  for (const MicmacTerm& t : lens.terms) {
    json tj;
    tj["kind"] = MicmacTermName(t.kind);
    tj["k"] = t.k;
    if (t.kind == MicmacTerm::Kind::kRadial || t.kind == MicmacTerm::Kind::kFraser) {
      tj["centre"] = {t.cx, t.cy};
      if (std::isfinite(t.rmax)) tj["rmax"] = t.rmax;
    } else {
      tj["state"] = t.state;
    }
    if (t.kind == MicmacTerm::Kind::kFraser) {
      tj["p1"] = t.p1, tj["p2"] = t.p2, tj["b1"] = t.b1, tj["b2"] = t.b2;
    }
    terms.push_back(tj);
  }
  j["terms"] = terms;
  return j;
}

}  // namespace

std::unique_ptr<Camera> ReadCamera(const std::string& path, const std::string& world_crs, const std::string& image_path) {
  const json j = ReadJsonFile(path);
  Fields f(j, path, "");
  const std::string model = f.String("model");
  if (model == "pinhole") {
    const int w = f.PositiveInt("width"), h = f.PositiveInt("height");
    const double fx = f.Positive("fx"), fy = f.Positive("fy");
    const double cx = f.Number("cx"), cy = f.Number("cy");
    const Lens lens = ReadLens(f, fx);
    const Eigen::Matrix3d R = ParseRotation(f);
    const std::vector<double> c = f.Numbers("center", 3);
    f.Finish();
    PinholeCamera cam = PinholeCamera::WithLens(w, h, fx, fy, cx, cy, lens, R, Eigen::Vector3d(c[0], c[1], c[2]));
    if (!lens.IsNone()) {
      const std::string problem = cam.LensProblem();
      DIMKIT_REQUIRE(problem.empty(), path, ": field '", f.Has("lens") ? "lens" : "distortion", "': ", problem);
    }
    return std::make_unique<PinholeCamera>(std::move(cam));
  }
  if (model == "rpc") {
    const int w = f.PositiveInt("width"), h = f.PositiveInt("height");
    const std::string rpc_path = ResolvePath(path, f.String("rpc"));
    std::array<double, 6> corr{0, 0, 0, 0, 0, 0};
    if (f.Has("correction")) {
      const std::vector<double> c = f.Numbers("correction", 6);
      std::copy(c.begin(), c.end(), corr.begin());
    }
    std::optional<std::pair<double, double>> origin;
    if (f.Has("rpc_origin")) {
      const std::vector<double> o = f.Numbers("rpc_origin", 2);
      origin = std::make_pair(o[0], o[1]);
    }
    f.Finish();
    if (!origin && !image_path.empty() && fs::exists(image_path) &&
        fs::absolute(image_path).lexically_normal() != fs::absolute(rpc_path).lexically_normal()) {
      const RasterInfo info = ReadRasterInfo(image_path);
      if (info.geo && info.geo->crs_wkt.empty()) {
        const auto& t = info.geo->transform;
        if (t[1] == 1 && t[5] == 1 && t[2] == 0 && t[4] == 0 && (t[0] != 0 || t[3] != 0)) origin = std::make_pair(t[0], t[3]);
      }
    }
    DIMKIT_REQUIRE(!world_crs.empty(), path, ": RPC camera in a scene without 'crs' (a local "
                   "frame cannot be converted to WGS84)");
    try {
      RpcCoefficients rpc = ReadRpcCoefficients(rpc_path);
      if (origin) {  // sensor pixel = crop pixel + origin
        rpc.samp_off -= origin->first;
        rpc.line_off -= origin->second;
      }
      return std::make_unique<RpcCamera>(w, h, rpc, world_crs, corr);
    } catch (const InputError& e) {
      throw InputError(StrCat(path, ": ", e.what()));
    }
  }
  throw InputError(StrCat(path, ": field 'model': expected \"pinhole\" or \"rpc\", got \"",
                          model, "\""));
}

json PinholeToJson(const PinholeCamera& cam) {
  json j;
  j["model"] = "pinhole";
  j["width"] = cam.Width();
  j["height"] = cam.Height();
  j["fx"] = cam.fx(); j["fy"] = cam.fy(); j["cx"] = cam.cx(); j["cy"] = cam.cy();
  if (cam.lens().IsOpenCv()) {
    const OpenCvDistortion d = cam.distortion();
    j["distortion"] = {{"k1", d.k1}, {"k2", d.k2}, {"p1", d.p1}, {"p2", d.p2}, {"k3", d.k3}};
  } else {
    j["lens"] = LensToJson(cam);
  }
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    r.push_back({cam.rotation()(i, 0), cam.rotation()(i, 1), cam.rotation()(i, 2)});
  j["rotation"] = r;
  j["center"] = {cam.center().x(), cam.center().y(), cam.center().z()};
  return j;
}

void WritePinholeCamera(const std::string& path, const PinholeCamera& camera) {
  WriteJsonFile(path, PinholeToJson(camera));
}

void WriteRpcCamera(const std::string& path, int width, int height, const std::string& rpc_file,
                    const std::array<double, 6>& correction, const std::optional<std::array<double, 2>>& rpc_origin) {
  json j;
  j["model"] = "rpc";
  j["width"] = width;
  j["height"] = height;
  j["rpc"] = RelativeTo(rpc_file, fs::absolute(path).parent_path().string());
  j["correction"] = correction;
  if (rpc_origin) j["rpc_origin"] = *rpc_origin;
  WriteJsonFile(path, j);
}

void CheckImageSize(const std::string& image_path, const Camera& camera, const std::string& camera_source) {
  DIMKIT_REQUIRE(std::filesystem::exists(image_path), image_path, ": no such file (the image of ", camera_source, ")");
  const RasterInfo info = ReadRasterInfo(image_path);
  DIMKIT_REQUIRE(info.width == camera.Width() && info.height == camera.Height(), camera_source, ": camera is ",
                 camera.Width(), "x", camera.Height(), " but its image ", image_path, " is ", info.width, "x",
                 info.height);
}

std::unique_ptr<Camera> ReadImageCamera(const SceneImage& image, const std::string& world_crs) {
  auto camera = ReadCamera(image.camera_path, world_crs, image.image_path);
  CheckImageSize(image.image_path, *camera, image.camera_path);
  return camera;
}

Scene ReadScene(const std::string& path) {
  const json j = ReadJsonFile(path);
  Fields f(j, path, "");
  Scene s;
  s.source_path = fs::absolute(path).lexically_normal().string();
  s.name = f.Has("name") ? f.String("name") : fs::path(path).stem().string();
  if (f.Has("crs")) s.crs = f.String("crs");
  if (f.Has("gsd")) s.gsd = f.Positive("gsd");
  const json& images = f.Get("images");
  DIMKIT_REQUIRE(images.is_array() && !images.empty(), path,
                 ": field 'images': expected a non-empty array");
  std::set<std::string> ids;
  for (size_t i = 0; i < images.size(); ++i) {
    Fields fi(images[i], path, StrCat("images[", i, "]"));
    SceneImage im;
    im.id = fi.String("id");
    DIMKIT_REQUIRE(!im.id.empty(), path, ": field 'images[", i, "].id': must not be empty");
    DIMKIT_REQUIRE(im.id.find_first_of("/\\,") == std::string::npos, path, ": field 'images[",
                   i, "].id': '", im.id, "' may not contain '/', '\\' or ','");
    DIMKIT_REQUIRE(ids.insert(im.id).second, path, ": field 'images[", i, "].id': '", im.id,
                   "' is used twice");
    im.image_path = ResolvePath(path, fi.String("image"));
    im.camera_path = ResolvePath(path, fi.String("camera"));
    fi.Finish();
    s.images.push_back(im);
  }
  if (f.Has("lidar")) {
    const json& l = f.Get("lidar");
    DIMKIT_REQUIRE(l.is_array(), path, ": field 'lidar': expected an array of paths");
    for (size_t i = 0; i < l.size(); ++i) {
      DIMKIT_REQUIRE(l[i].is_string(), path, ": field 'lidar[", i, "]': expected a string, got ",
                     JsonTypeName(l[i]));
      s.lidar.push_back(ResolvePath(path, l[i].get<std::string>()));
    }
  }
  if (f.Has("gcp")) {
    Fields fg(f.Get("gcp"), path, "gcp");
    s.gcp_ground = ResolvePath(path, fg.String("ground"));
    s.gcp_observations = ResolvePath(path, fg.String("observations"));
    fg.Finish();
  }
  f.Finish();
  return s;
}

json SceneToJson(const Scene& scene, const std::string& dir) {
  json j;
  j["name"] = scene.name;
  if (!scene.crs.empty()) j["crs"] = scene.crs;
  if (scene.gsd) j["gsd"] = *scene.gsd;
  j["images"] = json::array();
  for (const auto& im : scene.images)
    j["images"].push_back({{"id", im.id},
                           {"image", RelativeTo(im.image_path, dir)},
                           {"camera", RelativeTo(im.camera_path, dir)}});
  if (!scene.lidar.empty()) {
    j["lidar"] = json::array();
    for (const auto& l : scene.lidar) j["lidar"].push_back(RelativeTo(l, dir));
  }
  if (!scene.gcp_ground.empty())
    j["gcp"] = {{"ground", RelativeTo(scene.gcp_ground, dir)},
                {"observations", RelativeTo(scene.gcp_observations, dir)}};
  return j;
}

void WriteScene(const std::string& path, const Scene& scene) {
  WriteJsonFile(path, SceneToJson(scene, fs::absolute(path).parent_path().string()));
}

std::vector<GroundPoint> ReadGroundPoints(const std::string& path) {
  const Csv csv = ReadCsv(path, {"id", "x", "y", "z"}, {"sx", "sy", "sz", "role"});
  std::vector<GroundPoint> out;
  std::set<std::string> ids;
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    GroundPoint g;
    g.id = csv.Cell(r, "id");
    DIMKIT_REQUIRE(!g.id.empty(), path, ": line ", csv.rows[r].first, ": column 'id' is empty");
    DIMKIT_REQUIRE(ids.insert(g.id).second, path, ": line ", csv.rows[r].first, ": id '", g.id,
                   "' appears twice");
    g.x = csv.Number(r, "x"); g.y = csv.Number(r, "y"); g.z = csv.Number(r, "z");
    for (const char* k : {"sx", "sy", "sz"}) {
      if (!csv.HasColumn(k) || csv.Cell(r, k).empty()) continue;
      const double s = csv.Number(r, k);
      DIMKIT_REQUIRE(s > 0, path, ": line ", csv.rows[r].first, ": column '", k,
                     "': expected a positive standard deviation in metres, got ", s);
      (k[1] == 'x' ? g.sx : k[1] == 'y' ? g.sy : g.sz) = s;
    }
    if (csv.HasColumn("role") && !csv.Cell(r, "role").empty()) {
      const std::string& role = csv.Cell(r, "role");
      DIMKIT_REQUIRE(role == "gcp" || role == "check", path, ": line ", csv.rows[r].first,
                     ": column 'role': expected 'gcp' or 'check', got '", role, "'");
      g.role = role == "check" ? GroundPoint::Role::kCheck : GroundPoint::Role::kGcp;
    }
    out.push_back(g);
  }
  return out;
}

std::vector<GcpObservation> ReadObservations(const std::string& path) {
  const Csv csv = ReadCsv(path, {"id", "image", "u", "v"}, {"su"});
  std::vector<GcpObservation> out;
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    GcpObservation o;
    o.id = csv.Cell(r, "id");
    o.image = csv.Cell(r, "image");
    DIMKIT_REQUIRE(!o.id.empty() && !o.image.empty(), path, ": line ", csv.rows[r].first,
                   ": columns 'id' and 'image' must not be empty");
    o.u = csv.Number(r, "u");
    o.v = csv.Number(r, "v");
    if (csv.HasColumn("su") && !csv.Cell(r, "su").empty()) {
      o.su = csv.Number(r, "su");
      DIMKIT_REQUIRE(o.su > 0, path, ": line ", csv.rows[r].first,
                     ": column 'su': expected a positive standard deviation in pixels, got ", o.su);
    }
    out.push_back(o);
  }
  return out;
}

void WriteGroundPoints(const std::string& path, const std::vector<GroundPoint>& points) {
  std::ostringstream s;
  s << "id,x,y,z,sx,sy,sz,role\n";
  auto opt = [](const std::optional<double>& v) { return v ? FormatDouble(*v) : std::string(); };
  for (const auto& g : points)
    s << g.id << "," << FormatDouble(g.x) << "," << FormatDouble(g.y) << "," << FormatDouble(g.z)
      << "," << opt(g.sx) << "," << opt(g.sy) << "," << opt(g.sz) << ","
      << (g.role == GroundPoint::Role::kCheck ? "check" : "gcp") << "\n";
  WriteTextFile(path, s.str());
}

void WriteObservations(const std::string& path, const std::vector<GcpObservation>& obs) {
  std::ostringstream s;
  s << "id,image,u,v,su\n";
  for (const auto& o : obs)
    s << o.id << "," << o.image << "," << FormatDouble(o.u) << "," << FormatDouble(o.v) << ","
      << FormatDouble(o.su) << "\n";
  WriteTextFile(path, s.str());
}

}  // namespace dimkit::io
