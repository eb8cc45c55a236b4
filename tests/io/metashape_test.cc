// Metashape import against camera XML written here as Metashape exports it, projected by the
// manual's frame-camera formula written out naively: exact to 1e-6 px, inverting to 1e-6 px over
// the image; components, the chunk transform and its scale place the cameras; what cannot be
// held is refused by name.
#include "io/metashape.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include "io/atomic_file.h"
#include "tests/test_util.h"

namespace dimkit::io {
namespace {

struct Sensor {
  int w = 1600, h = 1200;
  double f = 1450, cx = 13.25, cy = -7.5, b1 = 0.8, b2 = -0.35;
  double k[4] = {-0.09, 0.05, -0.012, 0.002}, p[4] = {0.0011, -0.0007, 0.02, -0.01};
  std::string type = "frame";
};

// The manual's formula: camera-frame point -> Metashape pixel (from the image corner).
Eigen::Vector2d NaiveProject(const Sensor& s, const Eigen::Vector3d& xc) {
  const double x = xc.x() / xc.z(), y = xc.y() / xc.z(), r2 = x * x + y * y;
  const double rad = 1 + s.k[0] * r2 + s.k[1] * r2 * r2 + s.k[2] * r2 * r2 * r2 + s.k[3] * r2 * r2 * r2 * r2;
  const double t = 1 + s.p[2] * r2 + s.p[3] * r2 * r2;
  const double xp = x * rad + (s.p[0] * (r2 + 2 * x * x) + 2 * s.p[1] * x * y) * t;
  const double yp = y * rad + (s.p[1] * (r2 + 2 * y * y) + 2 * s.p[0] * x * y) * t;
  return {s.w * 0.5 + s.cx + xp * s.f + xp * s.b1 + yp * s.b2, s.h * 0.5 + s.cy + yp * s.f};
}

struct Block {
  Sensor sensor;
  // camera -> component, component -> chunk, chunk -> world (local).
  std::vector<Eigen::Matrix4d> cams;
  Similarity component, chunk;
  bool write_chunk_transform = true;
  std::string reference = "LOCAL_CS[\"Local Coordinates (m)\",LOCAL_DATUM[\"Local Datum\",0],UNIT[\"metre\",1]]";
};

Block MakeBlock() {
  Block b;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(0.2 * i, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d::UnitY())).toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(1.5 * i, -0.4 * i, 0.1 * i);
    b.cams.push_back(T);
  }
  b.component.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  b.component.translation = {0.5, -1.25, 2};
  b.component.scale = 1.7;
  b.chunk.rotation = Eigen::AngleAxisd(M_PI - 0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  b.chunk.translation = {1000, 2000, 150};
  b.chunk.scale = 23.5;
  return b;
}

std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string Transform(const Similarity& s) {
  std::string r = "<transform><rotation locked=\"false\">";
  for (int i = 0; i < 9; ++i) r += Num(s.rotation(i / 3, i % 3)) + (i < 8 ? " " : "");
  r += "</rotation><translation locked=\"false\">" + Num(s.translation.x()) + " " + Num(s.translation.y()) + " " +
       Num(s.translation.z()) + "</translation><scale locked=\"false\">" + Num(s.scale) + "</scale></transform>";
  return r;
}

void Write(const std::string& path, const Block& b) {
  std::ofstream o(path);
  const Sensor& s = b.sensor;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<document version=\"1.5.0\">\n  <chunk label=\"Drone\" enabled=\"true\">\n"
    << "    <sensors next_id=\"1\">\n      <sensor id=\"0\" label=\"FC6310 (8.8mm)\" type=\"" << s.type << "\">\n"
    << "        <resolution width=\"" << s.w << "\" height=\"" << s.h << "\"/>\n"
    << "        <property name=\"pixel_width\" value=\"0.0024\"/>\n"
    << "        <calibration type=\"" << s.type << "\" class=\"adjusted\">\n          <resolution width=\"" << s.w
    << "\" height=\"" << s.h << "\"/>\n          <f>" << Num(s.f) << "</f>\n          <cx>" << Num(s.cx) << "</cx>\n"
    << "          <cy>" << Num(s.cy) << "</cy>\n          <b1>" << Num(s.b1) << "</b1>\n          <b2>" << Num(s.b2)
    << "</b2>\n";
  for (int i = 0; i < 4; ++i) o << "          <k" << i + 1 << ">" << Num(s.k[i]) << "</k" << i + 1 << ">\n";
  for (int i = 0; i < 4; ++i) o << "          <p" << i + 1 << ">" << Num(s.p[i]) << "</p" << i + 1 << ">\n";
  o << "        </calibration>\n      </sensor>\n    </sensors>\n    <components next_id=\"1\" active_id=\"0\">\n"
    << "      <component id=\"0\" label=\"Component 1\">\n        " << Transform(b.component) << "\n      </component>\n"
    << "    </components>\n    <cameras next_id=\"4\" next_group_id=\"0\">\n";
  for (size_t i = 0; i < b.cams.size(); ++i) {
    o << "      <camera id=\"" << i << "\" sensor_id=\"0\" component_id=\"0\" label=\"DJI_000" << i << "\">\n        <transform>";
    for (int k = 0; k < 16; ++k) o << Num(b.cams[i](k / 4, k % 4)) << (k < 15 ? " " : "");
    o << "</transform>\n      </camera>\n";
  }
  o << "      <camera id=\"3\" sensor_id=\"0\" component_id=\"0\" label=\"DJI_0099\"/>\n    </cameras>\n";
  o << "    <reference>" << b.reference << "</reference>\n";
  if (b.write_chunk_transform) o << "    " << Transform(b.chunk) << "\n";
  o << "  </chunk>\n</document>\n";
}

// World point -> camera frame by the block's transforms, inverted naively.
Eigen::Vector3d ToCamera(const Block& b, size_t i, const Eigen::Vector3d& X) {
  const Eigen::Vector3d chunk = b.chunk.rotation.transpose() * (X - b.chunk.translation) / b.chunk.scale;
  const Eigen::Vector3d comp = b.component.rotation.transpose() * (chunk - b.component.translation) / b.component.scale;
  return b.cams[i].topLeftCorner<3, 3>().transpose() * (comp - b.cams[i].topRightCorner<3, 1>());
}

TEST(Metashape, FrameCamerasAreExactThroughComponentAndChunk) {
  testing::ScratchDir dir;
  const Block b = MakeBlock();
  Write(dir.Path("cameras.xml"), b);
  const MetashapeChunk m = ReadMetashapeCameras(dir.Path("cameras.xml"));
  ASSERT_EQ(m.cameras.size(), 4u);
  EXPECT_FALSE(m.cameras[3].transform.has_value());
  EXPECT_FALSE(m.geocentric);
  for (size_t i = 0; i < 3; ++i) {
    const PinholeCamera cam = MetashapeToPinhole(m, m.cameras[i], std::nullopt, "");
    double worst = 0, round_trip = 0;
    for (int j = 0; j <= 12; ++j)
      for (int k = 0; k <= 16; ++k)
        for (double z : {40.0, 120.0}) {
          // Sample the image: a ray of the camera through pixel-ish positions.
          const double u = (b.sensor.w - 1) * k / 16.0, v = (b.sensor.h - 1) * j / 12.0;
          const Eigen::Vector3d X = cam.Unproject(u, v, z);
          Eigen::Vector3d uvd;
          ASSERT_TRUE(cam.Project(X, &uvd));
          round_trip = std::max(round_trip, std::hypot(uvd.x() - u, uvd.y() - v));
          const Eigen::Vector2d want = NaiveProject(b.sensor, ToCamera(b, i, X)) - Eigen::Vector2d(0.5, 0.5);
          worst = std::max(worst, (uvd.head<2>() - want).norm());
        }
    EXPECT_LT(worst, 1e-6) << i;
    EXPECT_LT(round_trip, 1e-6) << i;
  }
}

TEST(Metashape, ReferencedChunksAreConvertedToTheCrs) {
  testing::ScratchDir dir;
  Block b = MakeBlock();
  b.reference = "GEOGCS[\"WGS 84\",DATUM[\"World Geodetic System 1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
                "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.01745329251994328],AUTHORITY[\"EPSG\",\"4326\"]]";
  // A chunk near Paris: internal -> geocentric.
  b.chunk.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  b.chunk.translation = {4201000, 172000, 4780000};
  b.chunk.scale = 2.5;
  Write(dir.Path("geo.xml"), b);
  const MetashapeChunk m = ReadMetashapeCameras(dir.Path("geo.xml"));
  EXPECT_TRUE(m.geocentric);
  EXPECT_INPUT_ERROR(MetashapeToPinhole(m, m.cameras[0], std::nullopt, ""), "geo.xml", "geocentric", "--crs");
  const PinholeCamera cam = MetashapeToPinhole(m, m.cameras[0], std::nullopt, "EPSG:32631");
  // A ground point 60 m in front of the camera, converted by PROJ here, lands where Metashape's
  // geocentric camera sees it, within the projection's local scale (UTM: k < 1.0004).
  const Eigen::Vector3d Xc = b.chunk.Apply(b.component.Apply(b.cams[0].topRightCorner<3, 1>()));
  const Eigen::Vector3d Xe = Xc + b.chunk.rotation * b.component.rotation * b.cams[0].topLeftCorner<3, 3>() *
                                      Eigen::Vector3d(8, -5, 60);
  OGRSpatialReference ecef, utm;
  ecef.importFromEPSG(4978);
  utm.importFromEPSG(32631);
  ecef.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&ecef, &utm));
  double x[2] = {Xc.x(), Xe.x()}, y[2] = {Xc.y(), Xe.y()}, z[2] = {Xc.z(), Xe.z()};
  ASSERT_TRUE(t->Transform(2, x, y, z));
  EXPECT_NEAR((cam.center() - Eigen::Vector3d(x[0], y[0], z[0])).norm(), 0, 1e-6);
  Eigen::Vector3d uvd;
  ASSERT_TRUE(cam.Project({x[1], y[1], z[1]}, &uvd));
  const Eigen::Vector2d want = NaiveProject(b.sensor, ToCamera(b, 0, Xe)) - Eigen::Vector2d(0.5, 0.5);
  EXPECT_LT((uvd.head<2>() - want).norm(), 0.3);  // 0.24 px measured
}

TEST(Metashape, WhatCannotBeHeldIsRefusedByName) {
  testing::ScratchDir dir;
  Block b = MakeBlock();
  b.write_chunk_transform = false;
  Write(dir.Path("local.xml"), b);
  const MetashapeChunk m = ReadMetashapeCameras(dir.Path("local.xml"));
  EXPECT_INPUT_ERROR(MetashapeToPinhole(m, m.cameras[0], std::nullopt, ""), "local.xml", "no <transform>", "--transform");
  EXPECT_NO_THROW(MetashapeToPinhole(m, m.cameras[0], Similarity(), ""));
  EXPECT_INPUT_ERROR(MetashapeToPinhole(m, m.cameras[3], Similarity(), ""), "DJI_0099", "not aligned");
  b = MakeBlock();
  b.sensor.type = "fisheye";
  Write(dir.Path("fish.xml"), b);
  const MetashapeChunk f = ReadMetashapeCameras(dir.Path("fish.xml"));
  EXPECT_INPUT_ERROR(MetashapeToPinhole(f, f.cameras[0], std::nullopt, ""), "camera 0 (DJI_0000)", "'fisheye'",
                     "not supported");
  b = MakeBlock();
  b.sensor.k[0] = -1.2;  // folds at r = 0.53, inside the image's 0.69
  Write(dir.Path("fold.xml"), b);
  const MetashapeChunk d = ReadMetashapeCameras(dir.Path("fold.xml"));
  EXPECT_INPUT_ERROR(MetashapeToPinhole(d, d.cameras[0], std::nullopt, ""), "fold.xml", "not invertible");
  std::ofstream(dir.Path("nan.xml")) << "<document><chunk><sensors><sensor id=\"0\" type=\"frame\"><calibration>"
                                        "<f>nan</f></calibration></sensor></sensors><cameras/></chunk></document>";
  EXPECT_INPUT_ERROR(ReadMetashapeCameras(dir.Path("nan.xml")), "nan.xml", "sensor 0.calibration.f");
  std::ofstream(dir.Path("bad.xml")) << "<document><chunk><sensors>";
  EXPECT_INPUT_ERROR(ReadMetashapeCameras(dir.Path("bad.xml")), "bad.xml", "not readable XML");
}

// What was silently taken or ignored (issue #37): a second <chunk>, two sensors of one id, a
// second <k1>; a chunk scale that overflows the cameras' centres.
TEST(Metashape, DuplicatesAndOverflowsAreRefused) {
  testing::ScratchDir dir;
  Write(dir.Path("good.xml"), MakeBlock());
  const std::string good = io::ReadTextFile(dir.Path("good.xml"));
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string x = good;
    const size_t at = x.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    x.replace(at, from.size(), to);
    std::ofstream(dir.Path(name)) << x;
    return dir.Path(name);
  };
  const size_t chunk = good.find("  <chunk"), end = good.find("</chunk>") + 8;
  EXPECT_INPUT_ERROR(ReadMetashapeCameras(variant("two_chunks.xml", "</document>",
                                                  good.substr(chunk, end - chunk) + "\n</document>")),
                     "two_chunks.xml", "<document> has two <chunk>");
  const size_t sensor = good.find("      <sensor id"), sensor_end = good.find("</sensor>") + 9;
  EXPECT_INPUT_ERROR(ReadMetashapeCameras(variant("two_sensors.xml", "    </sensors>",
                                                  good.substr(sensor, sensor_end - sensor) + "\n    </sensors>")),
                     "two_sensors.xml", "two sensors with id 0");
  EXPECT_INPUT_ERROR(ReadMetashapeCameras(variant("two_k1.xml", "<k2>", "<k1>0.3</k1><k2>")), "two_k1.xml",
                     "sensor 0 <calibration> has two <k1>");
  Block huge = MakeBlock();
  huge.chunk.scale = 1e308;
  Write(dir.Path("huge.xml"), huge);
  const MetashapeChunk m = ReadMetashapeCameras(dir.Path("huge.xml"));
  EXPECT_INPUT_ERROR(MetashapeToPinhole(m, m.cameras[0], std::nullopt, ""), "huge.xml", "not finite",
                     "<transform>");
}

}  // namespace
}  // namespace dimkit::io
