#include "io/micmac.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include <cpl_error.h>
#include <cpl_minixml.h>

#include "core/error.h"
#include "core/lens_fit.h"

namespace dimkit::io {
namespace {
namespace fs = std::filesystem;

struct XmlDeleter {
  void operator()(CPLXMLNode* n) const { CPLDestroyXMLNode(n); }
};
using Xml = std::unique_ptr<CPLXMLNode, XmlDeleter>;

Xml ParseXml(const std::string& path) {
  CPLErrorReset();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  Xml x(CPLParseXMLFile(path.c_str()));
  CPLPopErrorHandler();
  DIMKIT_REQUIRE(x != nullptr, path, ": not readable XML (", CPLGetLastErrorMsg(), ")");
  return x;
}

// The first element named `name` at or below `node` (depth first), or null.
const CPLXMLNode* Find(const CPLXMLNode* node, const char* name) {
  for (const CPLXMLNode* c = node; c; c = c->psNext) {
    if (c->eType != CXT_Element) continue;
    if (std::string(c->pszValue) == name) return c;
    if (const CPLXMLNode* f = Find(c->psChild, name)) return f;
  }
  return nullptr;
}

std::string Text(const CPLXMLNode* n) {
  const char* v = CPLGetXMLValue(const_cast<CPLXMLNode*>(n), nullptr, "");
  return v ? v : "";
}

std::vector<double> Numbers(const CPLXMLNode* n, const std::string& file, const char* what, size_t want) {
  std::istringstream s(Text(n));
  std::vector<double> v;
  double x;
  while (s >> x) v.push_back(x);
  DIMKIT_REQUIRE(s.eof() && (want == 0 || v.size() == want), file, ": field '", what, "': expected ", want,
                 " number(s), got '", Text(n), "'");
  return v;
}

const CPLXMLNode* Require(const CPLXMLNode* root, const char* name, const std::string& file) {
  const CPLXMLNode* n = Find(root, name);
  DIMKIT_REQUIRE(n != nullptr, file, ": no <", name, "> element");
  return n;
}

std::vector<double> Children(const CPLXMLNode* parent, const char* name, const std::string& file) {
  std::vector<double> v;
  for (const CPLXMLNode* c = parent->psChild; c; c = c->psNext)
    if (c->eType == CXT_Element && std::string(c->pszValue) == name) v.push_back(Numbers(c, file, name, 1)[0]);
  return v;
}

void CheckConvention(const CPLXMLNode* root, const std::string& file) {
  if (const CPLXMLNode* k = Find(root, "KnownConv")) {
    const std::string conv = Text(k);
    DIMKIT_REQUIRE(conv == "eConvApero_DistM2C", file, ": convention ", conv,
                   " is not supported (eConvApero_DistM2C, what Apero/Tapas write, is)");
  }
}

// `node`: the <CalibrationInternConique> (or inline <Interne>) element.
MicmacCalibration ReadCalibration(const CPLXMLNode* node, const std::string& file) {
  const CPLXMLNode* cal = node->psChild;
  MicmacCalibration c;
  c.file = file;
  CheckConvention(cal, file);
  c.f = Numbers(Require(cal, "F", file), file, "F", 1)[0];
  DIMKIT_REQUIRE(c.f > 0, file, ": field 'F': expected a positive focal length in pixels, got ", c.f);
  const std::vector<double> pp = Numbers(Require(cal, "PP", file), file, "PP", 2);
  c.pp = {pp[0], pp[1]};
  const std::vector<double> sz = Numbers(Require(cal, "SzIm", file), file, "SzIm", 2);
  DIMKIT_REQUIRE(sz[0] >= 1 && sz[1] >= 1, file, ": field 'SzIm': expected a positive size");
  c.width = int(sz[0]);
  c.height = int(sz[1]);
  for (const CPLXMLNode* d = cal; d; d = d->psNext) {
    if (d->eType != CXT_Element || std::string(d->pszValue) != "CalibDistortion") continue;
    const CPLXMLNode* model = d->psChild;
    while (model && model->eType != CXT_Element) model = model->psNext;
    DIMKIT_REQUIRE(model != nullptr, file, ": empty <CalibDistortion>");
    const std::string kind = model->pszValue;
    if (kind == "ModNoDist") continue;
    DIMKIT_REQUIRE(kind == "ModRad" || kind == "ModPhgrStd", file, ": distortion model ", kind,
                   kind == "ModUnif" ? StrCat(" (", Text(Find(model->psChild, "TypeModele")), ")") : std::string(),
                   " is not supported (ModRad and ModPhgrStd, MicMac's radial and Fraser models, are)");
    MicmacDistortion m;
    m.kind = kind;
    const CPLXMLNode* radial = kind == "ModRad" ? model : Require(model->psChild, "RadialePart", file);
    const std::vector<double> cd = Numbers(Require(radial->psChild, "CDist", file), file, "CDist", 2);
    m.centre = {cd[0], cd[1]};
    m.radial = Children(radial, "CoeffDist", file);
    if (kind == "ModPhgrStd") {
      for (auto [name, slot] : {std::pair{"P1", &m.p1}, {"P2", &m.p2}, {"b1", &m.b1}, {"b2", &m.b2}})
        if (const CPLXMLNode* n = Find(model->psChild, name); n && n != radial) *slot = Numbers(n, file, name, 1)[0];
    }
    c.distortions.push_back(std::move(m));
  }
  return c;
}

}  // namespace

Eigen::Vector2d MicmacDistortion::Apply(const Eigen::Vector2d& p) const {
  const double x = p.x() - centre.x(), y = p.y() - centre.y();
  const double r2 = x * x + y * y;
  double poly = 0;
  for (size_t k = radial.size(); k-- > 0;) poly = (poly + radial[k]) * r2;
  Eigen::Vector2d q(p.x() + poly * x, p.y() + poly * y);
  if (kind == "ModPhgrStd") {
    q.x() += p1 * (2 * x * x + r2) + 2 * p2 * x * y + b1 * x + b2 * y;
    q.y() += p2 * (2 * y * y + r2) + 2 * p1 * x * y;
  }
  return q;
}

Eigen::Vector2d MicmacOrientation::Project(double a, double b) const {
  const MicmacCalibration& c = calibration;
  Eigen::Vector2d p = c.pp + c.f * Eigen::Vector2d(a, b);
  for (auto d = c.distortions.rbegin(); d != c.distortions.rend(); ++d) p = d->Apply(p);
  if (internal) p = (*internal).col(0) + (*internal).col(1) * p.x() + (*internal).col(2) * p.y();
  return p;
}

std::vector<MicmacOrientation> ReadMicmacOrientations(const std::string& ori_dir) {
  DIMKIT_REQUIRE(fs::is_directory(ori_dir), ori_dir, ": not a folder (expected a MicMac Ori-NAME folder)");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(ori_dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("Orientation-", 0) == 0 && e.path().extension() == ".xml") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  DIMKIT_REQUIRE(!files.empty(), ori_dir, ": no Orientation-*.xml files");
  std::vector<MicmacOrientation> out;
  for (const std::string& file : files) {
    const Xml xml = ParseXml(file);
    const CPLXMLNode* oc = Require(xml.get(), "OrientationConique", file);
    MicmacOrientation o;
    o.file = file;
    const std::string stem = fs::path(file).stem().string();
    o.image = stem.substr(std::string("Orientation-").size());
    if (const CPLXMLNode* t = Find(oc->psChild, "TypeProj"))
      DIMKIT_REQUIRE(Text(t) == "eProjStenope", file, ": projection ", Text(t),
                     " is not supported (eProjStenope, the conic model, is)");
    CheckConvention(oc->psChild, file);
    const CPLXMLNode* ext = Require(oc->psChild, "Externe", file);
    const std::vector<double> centre = Numbers(Require(ext->psChild, "Centre", file), file, "Centre", 3);
    o.centre = {centre[0], centre[1], centre[2]};
    const CPLXMLNode* rot = Require(ext->psChild, "ParamRotation", file);
    const CPLXMLNode* matrix = Find(rot->psChild, "CodageMatr");
    DIMKIT_REQUIRE(matrix != nullptr, file, ": rotation coding ",
                   Find(rot->psChild, "CodageAngulaire") ? "CodageAngulaire" : "(none)",
                   " is not supported (CodageMatr is)");
    for (int r = 0; r < 3; ++r) {
      const char* row = r == 0 ? "L1" : r == 1 ? "L2" : "L3";
      const std::vector<double> l = Numbers(Require(matrix->psChild, row, file), file, row, 3);
      o.cam_to_world.row(r) << l[0], l[1], l[2];
    }
    const double orth = (o.cam_to_world * o.cam_to_world.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    DIMKIT_REQUIRE(orth < 1e-6 && o.cam_to_world.determinant() > 0, file,
                   ": field 'CodageMatr': not a rotation (R R^T differs from I by ", orth, ")");
    if (const CPLXMLNode* in = Find(oc->psChild, "OrIntImaM2C")) {
      Eigen::Matrix<double, 2, 3> m;
      const std::vector<double> i00 = Numbers(Require(in->psChild, "I00", file), file, "I00", 2);
      const std::vector<double> v10 = Numbers(Require(in->psChild, "V10", file), file, "V10", 2);
      const std::vector<double> v01 = Numbers(Require(in->psChild, "V01", file), file, "V01", 2);
      m << i00[0], v10[0], v01[0], i00[1], v10[1], v01[1];
      Eigen::Matrix<double, 2, 3> identity;
      identity << 0, 1, 0, 0, 0, 1;
      if ((m - identity).cwiseAbs().maxCoeff() > 0) o.internal = m;
    }
    if (const CPLXMLNode* fi = Find(oc->psChild, "FileInterne")) {
      const std::string rel = Text(fi);
      const fs::path dir = fs::path(ori_dir);
      std::string cal;
      for (const fs::path& base : {dir.parent_path(), dir, fs::path()})
        if (fs::exists(base / rel)) {
          cal = (base / rel).string();
          break;
        }
      if (cal.empty() && fs::exists(dir / fs::path(rel).filename())) cal = (dir / fs::path(rel).filename()).string();
      DIMKIT_REQUIRE(!cal.empty(), file, ": FileInterne ", rel, " not found (looked in ", dir.parent_path().string(),
                     " and ", dir.string(), ")");
      const Xml cx = ParseXml(cal);
      o.calibration = ReadCalibration(Require(cx.get(), "CalibrationInternConique", cal), cal);
    } else {
      const CPLXMLNode* inl = Find(oc->psChild, "Interne");
      DIMKIT_REQUIRE(inl != nullptr, file, ": neither <FileInterne> nor <Interne>: no calibration");
      o.calibration = ReadCalibration(inl, file);
    }
    out.push_back(std::move(o));
  }
  return out;
}

MicmacConversion MicmacToPinhole(const MicmacOrientation& o, const Similarity& to_world, double max_residual_px) {
  const MicmacCalibration& c = o.calibration;
  LensModel lens;
  lens.fx = lens.fy = c.f;
  lens.cx = c.pp.x();
  lens.cy = c.pp.y();
  bool exact = !o.internal && c.distortions.size() <= 1;
  if (!c.distortions.empty()) {
    const MicmacDistortion& d = c.distortions.front();
    exact = exact && d.radial.size() <= 3 && (d.centre - c.pp).cwiseAbs().maxCoeff() < 1e-9 && d.b1 == 0 && d.b2 == 0;
    // Radial terms in pixels^-2k become normalised ones by F^2k; the decentric pair swaps into
    // OpenCV's (p1 multiplies 2ab in x, P1 multiplies 2x^2 + r^2 in x).
    const double f2 = c.f * c.f;
    if (d.radial.size() > 0) lens.distortion.k1 = d.radial[0] * f2;
    if (d.radial.size() > 1) lens.distortion.k2 = d.radial[1] * f2 * f2;
    if (d.radial.size() > 2) lens.distortion.k3 = d.radial[2] * f2 * f2 * f2;
    lens.distortion.p1 = d.p2 * c.f;
    lens.distortion.p2 = d.p1 * c.f;
  }
  double residual = 0;
  if (!exact) {
    const LensFit fit = FitLensModel([&](double a, double b) { return o.Project(a, b); }, c.width, c.height, lens);
    DIMKIT_REQUIRE(fit.max_residual_px <= max_residual_px, o.file, " (calibration ", c.file,
                   "): OpenCV's lens model fitted to MicMac's stays up to ", fit.max_residual_px,
                   " px away on the image (RMS ", fit.rms_residual_px, "), above the limit of ", max_residual_px,
                   " px (--max-fit-residual)");
    lens = fit.model;
    residual = fit.max_residual_px;
  }
  // x_cam = M^T (X - C) in MicMac's frame.
  return {PinholeCamera(c.width, c.height, lens.fx, lens.fy, lens.cx, lens.cy, lens.distortion,
                        to_world.MoveRotation(o.cam_to_world.transpose()), to_world.MoveCentre(o.centre)),
          exact, residual};
}

}  // namespace dimkit::io
