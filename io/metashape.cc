#include "io/metashape.h"

#include <cmath>
#include <memory>
#include <sstream>

#include <Eigen/Dense>
#include <cpl_error.h>
#include <ogr_spatialref.h>

#include "core/crs_transform.h"
#include "core/error.h"
#include "io/xml.h"

namespace dimkit::io {
namespace {

double Number(const CPLXMLNode* n, const std::string& file, const std::string& what) {
  const std::vector<double> v = Numbers(n, file, what.c_str(), 1);
  DIMKIT_REQUIRE(std::isfinite(v[0]), file, ": field '", what, "': not a finite number");
  return v[0];
}

int IntAttribute(const CPLXMLNode* n, const char* name, const std::string& file, const std::string& where) {
  const std::string v = Attribute(n, name);
  DIMKIT_REQUIRE(!v.empty(), file, ": ", where, " has no '", name, "' attribute");
  try {
    size_t used = 0;
    const int i = std::stoi(v, &used);
    DIMKIT_REQUIRE(used == v.size(), file, ": ", where, ": attribute '", name, "' is not an integer: '", v, "'");
    return i;
  } catch (const std::logic_error&) {
    throw InputError(StrCat(file, ": ", where, ": attribute '", name, "' is not an integer: '", v, "'"));
  }
}

// <transform><rotation>9</rotation><translation>3</translation><scale>1</scale></transform>.
Similarity ReadSimilarity(const CPLXMLNode* t, const std::string& file, const std::string& what) {
  Similarity s;
  if (const CPLXMLNode* r = OnlyChild(t, "rotation", file, what)) {
    const std::vector<double> v = Numbers(r, file, (what + ".rotation").c_str(), 9);
    for (int i = 0; i < 9; ++i) s.rotation(i / 3, i % 3) = v[size_t(i)];
    const double err = (s.rotation * s.rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    DIMKIT_REQUIRE(s.rotation.allFinite() && err < 1e-6 && s.rotation.determinant() > 0, file, ": field '", what,
                   ".rotation': not a rotation (R R^T differs from I by ", err, ")");
  }
  if (const CPLXMLNode* tr = OnlyChild(t, "translation", file, what)) {
    const std::vector<double> v = Numbers(tr, file, (what + ".translation").c_str(), 3);
    s.translation = {v[0], v[1], v[2]};
    DIMKIT_REQUIRE(s.translation.allFinite(), file, ": field '", what, ".translation': not finite");
  }
  if (const CPLXMLNode* sc = OnlyChild(t, "scale", file, what)) {
    s.scale = Number(sc, file, what + ".scale");
    DIMKIT_REQUIRE(s.scale > 0, file, ": field '", what, ".scale': expected a positive scale, got ", s.scale);
  }
  return s;
}

// Geographic and projected references make the chunk transform geocentric; LOCAL_CS (or none)
// leaves it local.
bool IsGeoreferenced(const std::string& wkt) {
  if (wkt.empty() || wkt.rfind("LOCAL_CS", 0) == 0 || wkt.rfind("ENGCRS", 0) == 0 || wkt.rfind("ENGINEERING", 0) == 0)
    return false;
  return true;
}

}  // namespace

MetashapeChunk ReadMetashapeCameras(const std::string& path) {
  const Xml xml = ParseXml(path);
  MetashapeChunk m;
  m.file = path;
  const CPLXMLNode* doc = Find(xml.get(), "document");
  DIMKIT_REQUIRE(doc != nullptr, path, ": no <document> element (expected Metashape's camera XML export)");
  const CPLXMLNode* chunk = OnlyChild(doc, "chunk", path, "<document>");
  DIMKIT_REQUIRE(chunk != nullptr, path, ": no <chunk> element in <document>");
  m.label = Attribute(chunk, "label");
  const CPLXMLNode* sensors = OnlyChild(chunk, "sensors", path, "<chunk>");
  DIMKIT_REQUIRE(sensors != nullptr, path, ": no <sensors> element in <chunk>");
  for (const CPLXMLNode* sn : ChildrenNamed(sensors, "sensor")) {
    MetashapeSensor s;
    s.id = IntAttribute(sn, "id", path, "<sensor>");
    const std::string where = StrCat("sensor ", s.id);
    DIMKIT_REQUIRE(!m.sensors.count(s.id), path, ": two sensors with id ", s.id,
                   " (the cameras name their sensor by id: which would be meant?)");
    s.label = Attribute(sn, "label");
    s.type = Attribute(sn, "type", "frame");
    if (const CPLXMLNode* res = OnlyChild(sn, "resolution", path, where)) {
      s.width = IntAttribute(res, "width", path, where + " <resolution>");
      s.height = IntAttribute(res, "height", path, where + " <resolution>");
    }
    if (const CPLXMLNode* cal = OnlyChild(sn, "calibration", path, where)) {
      s.calibrated = true;
      const std::string ctype = Attribute(cal, "type", s.type);
      if (ctype != "frame") s.type = ctype;
      if (const CPLXMLNode* res = OnlyChild(cal, "resolution", path, where + " <calibration>")) {
        s.width = IntAttribute(res, "width", path, where + " <calibration><resolution>");
        s.height = IntAttribute(res, "height", path, where + " <calibration><resolution>");
      }
      auto opt = [&](const char* name, double* slot) {
        if (const CPLXMLNode* n = OnlyChild(cal, name, path, where + " <calibration>"))
          *slot = Number(n, path, StrCat(where, ".calibration.", name));
      };
      const CPLXMLNode* f = OnlyChild(cal, "f", path, where + " <calibration>");
      DIMKIT_REQUIRE(f != nullptr, path, ": ", where, ": <calibration> has no <f>");
      s.f = Number(f, path, where + ".calibration.f");
      opt("cx", &s.cx), opt("cy", &s.cy), opt("b1", &s.b1), opt("b2", &s.b2);
      const char* ks[] = {"k1", "k2", "k3", "k4"};
      const char* ps[] = {"p1", "p2", "p3", "p4"};
      for (int i = 0; i < 4; ++i) opt(ks[i], &s.k[i]), opt(ps[i], &s.p[i]);
    }
    m.sensors[s.id] = s;
  }
  if (const CPLXMLNode* comps = OnlyChild(chunk, "components", path, "<chunk>"))
    for (const CPLXMLNode* cn : ChildrenNamed(comps, "component")) {
      const int id = IntAttribute(cn, "id", path, "<component>");
      const CPLXMLNode* t = OnlyChild(cn, "transform", path, StrCat("component ", id));
      m.components[id] = t ? ReadSimilarity(t, path, StrCat("component ", id, ".transform")) : Similarity();
    }
  const CPLXMLNode* cams = OnlyChild(chunk, "cameras", path, "<chunk>");
  DIMKIT_REQUIRE(cams != nullptr, path, ": no <cameras> element in <chunk>");
  auto read_camera = [&](const CPLXMLNode* cn) {
    MetashapeCamera c;
    c.id = IntAttribute(cn, "id", path, "<camera>");
    c.label = Attribute(cn, "label");
    DIMKIT_REQUIRE(!c.label.empty(), path, ": camera ", c.id, " has no label (the image's name)");
    c.sensor_id = IntAttribute(cn, "sensor_id", path, StrCat("camera ", c.id));
    if (!Attribute(cn, "component_id").empty()) c.component_id = IntAttribute(cn, "component_id", path, StrCat("camera ", c.id));
    c.enabled = Attribute(cn, "enabled", "true") != "false";
    if (const CPLXMLNode* t = OnlyChild(cn, "transform", path, StrCat("camera ", c.id))) {
      const std::vector<double> v = Numbers(t, path, StrCat("camera ", c.id, ".transform").c_str(), 16);
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = v[size_t(i)];
      DIMKIT_REQUIRE(T.allFinite() && T(3, 0) == 0 && T(3, 1) == 0 && T(3, 2) == 0 && T(3, 3) == 1, path,
                     ": field 'camera ", c.id, ".transform': expected a 4 x 4 rigid transform, last row 0 0 0 1");
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      const double err = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      DIMKIT_REQUIRE(err < 1e-6 && R.determinant() > 0, path, ": field 'camera ", c.id,
                     ".transform': its 3 x 3 part is not a rotation (R R^T differs from I by ", err, ")");
      c.transform = T;
    }
    DIMKIT_REQUIRE(m.sensors.count(c.sensor_id), path, ": camera ", c.id, " (", c.label, ") names sensor ", c.sensor_id,
                   ", which <sensors> does not have");
    m.cameras.push_back(c);
  };
  for (const CPLXMLNode* n = cams->psChild; n; n = n->psNext) {
    if (n->eType != CXT_Element) continue;
    if (std::string(n->pszValue) == "camera") read_camera(n);
    if (std::string(n->pszValue) == "group")
      for (const CPLXMLNode* cn : ChildrenNamed(n, "camera")) read_camera(cn);
  }
  if (const CPLXMLNode* r = OnlyChild(chunk, "reference", path, "<chunk>")) m.reference = Text(r);
  if (const CPLXMLNode* t = OnlyChild(chunk, "transform", path, "<chunk>")) {
    m.transform = ReadSimilarity(t, path, "chunk.transform");
    m.geocentric = IsGeoreferenced(m.reference);
  }
  return m;
}

PinholeCamera MetashapeToPinhole(const MetashapeChunk& m, const MetashapeCamera& c,
                                 const std::optional<Similarity>& to_world, const std::string& crs) {
  const MetashapeSensor& s = m.sensors.at(c.sensor_id);
  const std::string who = StrCat(m.file, ": camera ", c.id, " (", c.label, ")");
  DIMKIT_REQUIRE(s.type == "frame", who, ": sensor ", s.id, " is of type '", s.type,
                 "', which is not supported (frame cameras are; fisheye, spherical, cylindrical and rpc are not)");
  DIMKIT_REQUIRE(s.calibrated, who, ": sensor ", s.id, " has no <calibration> (calibrate or export it adjusted)");
  DIMKIT_REQUIRE(s.width > 0 && s.height > 0, who, ": sensor ", s.id, " has no resolution");
  DIMKIT_REQUIRE(s.f > 0, who, ": sensor ", s.id, ": field 'f': expected a positive focal length, got ", s.f);
  DIMKIT_REQUIRE(c.transform.has_value(), who, ": not aligned (no <transform>)");
  DIMKIT_REQUIRE(m.transform.has_value() || to_world.has_value(), m.file,
                 ": the chunk has no <transform> (it is not referenced): give --transform to place it in the world");
  // Camera -> component -> chunk (internal coordinates).
  Similarity cam_to_chunk;
  cam_to_chunk.rotation = c.transform->topLeftCorner<3, 3>();
  cam_to_chunk.translation = c.transform->topRightCorner<3, 1>();
  if (c.component_id) {
    auto it = m.components.find(*c.component_id);
    DIMKIT_REQUIRE(it != m.components.end(), who, ": names component ", *c.component_id,
                   ", which <components> does not have");
    const Similarity& k = it->second;
    cam_to_chunk = {k.scale, k.rotation * cam_to_chunk.rotation, k.Apply(cam_to_chunk.translation)};
  }
  // Chunk -> world; the camera's rays are kept, its centre moved (Similarity::MoveRotation).
  Eigen::Matrix3d world_from_cam = cam_to_chunk.rotation;
  Eigen::Vector3d centre = cam_to_chunk.translation;
  auto move = [&](const Similarity& t) {
    world_from_cam = t.rotation * world_from_cam;
    centre = t.Apply(centre);
  };
  if (m.transform) move(*m.transform);
  if (to_world) {
    move(*to_world);
  } else if (m.geocentric) {
    DIMKIT_REQUIRE(!crs.empty(), m.file, ": the chunk is referenced (", m.reference.substr(0, 60),
                   "...): its transform gives geocentric coordinates; give --crs to convert them, or --transform");
    OGRSpatialReference ecef, target;
    DIMKIT_CHECK(ReadCrs("EPSG:4978", &ecef));
    DIMKIT_REQUIRE(ReadCrs(crs, &target), "--crs: '", crs, "' is not a CRS that PROJ knows");
    const OgrTransform t = ExactTransform(ecef, target);
    DIMKIT_REQUIRE(t != nullptr, "--crs: no exact transformation from geocentric WGS84 (EPSG:4978) to '", crs, "'");
    // The centre exactly; the axes through the CRS's local frame at the centre (its Jacobian,
    // made a rotation): a map projection's scale change (< 1e-3 for UTM) is left out, as every
    // export of a frame camera to projected coordinates leaves it out.
    double x[4] = {centre.x(), centre.x() + 1, centre.x(), centre.x()};
    double y[4] = {centre.y(), centre.y(), centre.y() + 1, centre.y()};
    double z[4] = {centre.z(), centre.z(), centre.z(), centre.z() + 1};
    DIMKIT_REQUIRE(t->Transform(4, x, y, z), who, ": its centre could not be converted to ", crs);
    Eigen::Matrix3d J;
    for (int k = 0; k < 3; ++k) J.col(k) = Eigen::Vector3d(x[k + 1] - x[0], y[k + 1] - y[0], z[k + 1] - z[0]);
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
    DIMKIT_REQUIRE(R.determinant() > 0, "--crs: '", crs, "' is left-handed at camera ", c.label,
                   ": a pinhole camera cannot be placed in it");
    world_from_cam = R * world_from_cam;
    centre = {x[0], y[0], z[0]};
  }
  // A chunk scale or transform that overflows (1e308) would write cameras with a centre of null.
  DIMKIT_REQUIRE(centre.allFinite() && world_from_cam.allFinite(), who, ": its position in the world is not finite "
                 "(centre ", centre.transpose(), "): check the chunk's <transform> (scale, rotation, translation)");
  Lens lens;
  lens.model = LensModel::kMetashape;
  lens.c = {s.k[0], s.k[1], s.k[2], s.k[3], s.p[0], s.p[1], s.p[2], s.p[3], s.b1 / s.f, s.b2 / s.f};
  // u = w / 2 + cx + f (x' (1 + b1/f) + y' b2/f) from the corner; dimkit's pixel centres at -0.5.
  PinholeCamera cam = PinholeCamera::WithLens(s.width, s.height, s.f, s.f, 0.5 * s.width + s.cx - 0.5,
                                              0.5 * s.height + s.cy - 0.5, lens, world_from_cam.transpose(), centre);
  const std::string problem = cam.LensProblem();
  DIMKIT_REQUIRE(problem.empty(), who, ": sensor ", s.id, ": ", problem);
  return cam;
}

}  // namespace dimkit::io
