// Writers of COLMAP models and MicMac orientation folders, for tests only: written here from
// each format's public documentation (COLMAP's "Output format" page; MicMac's Ori-/AutoCal XML
// as Apero writes them), independently of io/colmap.cc and io/micmac.cc, so that an import that
// misreads a convention disagrees with them.
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera.h"

namespace dimkit::testing {

using NamedCameras = std::vector<std::pair<std::string, PinholeCamera>>;

struct ColmapPose {
  Eigen::Quaterniond q;
  Eigen::Vector3d t;
};
// COLMAP's world-to-camera pose of a dimkit camera, in a COLMAP frame related to dimkit's world
// by X_world = s A X_colmap + b.
inline ColmapPose ToColmapPose(const PinholeCamera& c, double s, const Eigen::Matrix3d& a, const Eigen::Vector3d& b) {
  const Eigen::Matrix3d r = c.rotation() * a;
  const Eigen::Vector3d centre = a.transpose() * (c.center() - b) / s;
  return {Eigen::Quaterniond(r), -r * centre};
}

// COLMAP's parameters of a camera for `model`; `shift` is what is added to the principal point
// (0.5 for COLMAP's convention; 0 to write a deliberately wrong model).
inline std::vector<double> ColmapParams(const PinholeCamera& c, const std::string& model, double shift) {
  const OpenCvDistortion& d = c.distortion();
  const double cx = c.cx() + shift, cy = c.cy() + shift;
  if (model == "SIMPLE_PINHOLE") return {c.fx(), cx, cy};
  if (model == "PINHOLE") return {c.fx(), c.fy(), cx, cy};
  if (model == "SIMPLE_RADIAL") return {c.fx(), cx, cy, d.k1};
  if (model == "RADIAL") return {c.fx(), cx, cy, d.k1, d.k2};
  return {c.fx(), c.fy(), cx, cy, d.k1, d.k2, d.p1, d.p2};  // OPENCV
}

inline int ColmapModelId(const std::string& model) {
  return model == "SIMPLE_PINHOLE" ? 0 : model == "PINHOLE" ? 1 : model == "SIMPLE_RADIAL" ? 2 : model == "RADIAL" ? 3 : 4;
}

struct ColmapTiePoint {
  Eigen::Vector3d xyz;  // COLMAP frame
  std::vector<std::pair<int, Eigen::Vector2d>> seen;  // (camera index, COLMAP pixel)
};

// cameras.txt / images.txt / points3D.txt, or the .bin forms: one COLMAP camera per image.
inline void WriteColmapModel(const std::string& dir, const NamedCameras& cams, const std::string& model, bool binary,
                             double s = 1, const Eigen::Matrix3d& a = Eigen::Matrix3d::Identity(),
                             const Eigen::Vector3d& b = Eigen::Vector3d::Zero(), double shift = 0.5,
                             const std::vector<ColmapTiePoint>& points = {}) {
  std::filesystem::create_directories(dir);
  // Keypoints per image: the observations of the tie points, in order.
  std::vector<std::vector<std::pair<Eigen::Vector2d, int64_t>>> keys(cams.size());
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> tracks(points.size());
  for (size_t p = 0; p < points.size(); ++p)
    for (const auto& [i, uv] : points[p].seen) {
      tracks[p].emplace_back(uint32_t(i + 1), uint32_t(keys[size_t(i)].size()));
      keys[size_t(i)].emplace_back(uv, int64_t(p + 1));
    }
  if (!binary) {
    std::ofstream c(dir + "/cameras.txt"), im(dir + "/images.txt"), pt(dir + "/points3D.txt");
    c << std::setprecision(17) << "# Camera list with one line of data per camera:\n"
      << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: " << cams.size() << "\n";
    im << std::setprecision(17) << "# Image list with two lines of data per image:\n"
       << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
    for (size_t i = 0; i < cams.size(); ++i) {
      const PinholeCamera& cam = cams[i].second;
      c << i + 1 << " " << model << " " << cam.Width() << " " << cam.Height();
      for (double v : ColmapParams(cam, model, shift)) c << " " << v;
      c << "\n";
      const ColmapPose pose = ToColmapPose(cam, s, a, b);
      im << i + 1 << " " << pose.q.w() << " " << pose.q.x() << " " << pose.q.y() << " " << pose.q.z() << " "
         << pose.t.x() << " " << pose.t.y() << " " << pose.t.z() << " " << i + 1 << " " << cams[i].first << ".tif\n";
      for (size_t k = 0; k < keys[i].size(); ++k)
        im << (k ? " " : "") << keys[i][k].first.x() << " " << keys[i][k].first.y() << " " << keys[i][k].second;
      im << "\n";
    }
    pt << std::setprecision(17) << "# 3D point list with one line of data per point:\n"
       << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
    for (size_t p = 0; p < points.size(); ++p) {
      pt << p + 1 << " " << points[p].xyz.x() << " " << points[p].xyz.y() << " " << points[p].xyz.z() << " 128 128 128 0.5";
      for (const auto& [image, index] : tracks[p]) pt << " " << image << " " << index;
      pt << "\n";
    }
    return;
  }
  auto put = [](std::ofstream& f, auto v) { f.write(reinterpret_cast<const char*>(&v), sizeof(v)); };
  std::ofstream c(dir + "/cameras.bin", std::ios::binary), im(dir + "/images.bin", std::ios::binary),
      pt(dir + "/points3D.bin", std::ios::binary);
  put(c, uint64_t(cams.size()));
  put(im, uint64_t(cams.size()));
  for (size_t i = 0; i < cams.size(); ++i) {
    const PinholeCamera& cam = cams[i].second;
    put(c, uint32_t(i + 1));
    put(c, int32_t(ColmapModelId(model)));
    put(c, uint64_t(cam.Width()));
    put(c, uint64_t(cam.Height()));
    for (double v : ColmapParams(cam, model, shift)) put(c, v);
    const ColmapPose pose = ToColmapPose(cam, s, a, b);
    put(im, uint32_t(i + 1));
    for (double v : {pose.q.w(), pose.q.x(), pose.q.y(), pose.q.z(), pose.t.x(), pose.t.y(), pose.t.z()}) put(im, v);
    put(im, uint32_t(i + 1));
    const std::string name = cams[i].first + ".tif";
    im.write(name.c_str(), std::streamsize(name.size() + 1));
    put(im, uint64_t(keys[i].size()));
    for (const auto& [uv, id] : keys[i]) {
      put(im, uv.x());
      put(im, uv.y());
      put(im, id);
    }
  }
  put(pt, uint64_t(points.size()));
  for (size_t p = 0; p < points.size(); ++p) {
    put(pt, uint64_t(p + 1));
    for (int k = 0; k < 3; ++k) put(pt, points[p].xyz[k]);
    for (int k = 0; k < 3; ++k) put(pt, uint8_t(128));
    put(pt, 0.5);
    put(pt, uint64_t(tracks[p].size()));
    for (const auto& [image, index] : tracks[p]) {
      put(pt, image);
      put(pt, index);
    }
  }
}

// MicMac's distortion of a dimkit camera, as written to the AutoCal file.
struct MicmacLens {
  std::string kind = "ModRad";             // or "ModPhgrStd"
  Eigen::Vector2d centre_offset{0, 0};     // distortion centre minus principal point (px)
  double b1 = 0, b2 = 0;                   // Fraser's affine terms
  std::vector<double> extra_radial;        // radial terms beyond what the camera has (px^-2k)
  int verif = 0;                           // <Verif> pairs projected by the camera (Tol 0.001)
  double verif_move = 0;                   // added to the first pair's Im x (px)
};

// Ori-NAME/Orientation-<id>.tif.xml + Ori-NAME/AutoCal-<id>.xml (FileInterne relative to the
// project folder, the Ori folder's parent, as Apero writes it).
inline void WriteMicmacOrientation(const std::string& project, const std::string& ori, const NamedCameras& cams,
                                   const MicmacLens& lens = {}) {
  const std::string dir = project + "/Ori-" + ori;
  std::filesystem::create_directories(dir);
  for (const auto& [id, c] : cams) {
    const double f = c.fx();
    const OpenCvDistortion& d = c.distortion();
    const std::string cal = "Ori-" + ori + "/AutoCal-" + id + ".xml";
    std::ofstream k(project + "/" + cal);
    k << std::setprecision(17) << "<?xml version=\"1.0\" ?>\n<ExportAPERO>\n  <CalibrationInternConique>\n"
      << "    <KnownConv>eConvApero_DistM2C</KnownConv>\n    <PP>" << c.cx() << " " << c.cy() << "</PP>\n    <F>" << f
      << "</F>\n    <SzIm>" << c.Width() << " " << c.Height() << "</SzIm>\n    <CalibDistortion>\n";
    std::vector<double> radial = {d.k1 / (f * f), d.k2 / (f * f * f * f)};
    if (d.k3 != 0 || !lens.extra_radial.empty()) radial.push_back(d.k3 / std::pow(f, 6));
    for (double e : lens.extra_radial) radial.push_back(e);
    const Eigen::Vector2d cd = Eigen::Vector2d(c.cx(), c.cy()) + lens.centre_offset;
    std::ostringstream rad;
    rad << std::setprecision(17) << "<CDist>" << cd.x() << " " << cd.y() << "</CDist>";
    for (double r : radial) rad << "<CoeffDist>" << r << "</CoeffDist>";
    if (lens.kind == "ModRad") {
      k << "      <ModRad>" << rad.str() << "</ModRad>\n";
    } else {
      k << std::setprecision(17) << "      <ModPhgrStd><RadialePart>" << rad.str() << "</RadialePart><P1>" << d.p2 / f
        << "</P1><P2>" << d.p1 / f << "</P2><b1>" << lens.b1 << "</b1><b2>" << lens.b2 << "</b2></ModPhgrStd>\n";
    }
    k << "    </CalibDistortion>\n  </CalibrationInternConique>\n</ExportAPERO>\n";
    const Eigen::Matrix3d m = c.rotation().transpose();  // camera to world
    std::ofstream o(dir + "/Orientation-" + id + ".tif.xml");
    o << std::setprecision(17) << "<?xml version=\"1.0\" ?>\n<ExportAPERO>\n  <OrientationConique>\n"
      << "    <OrIntImaM2C><I00>0 0</I00><V10>1 0</V10><V01>0 1</V01></OrIntImaM2C>\n"
      << "    <TypeProj>eProjStenope</TypeProj>\n    <ZoneUtileInPixel>true</ZoneUtileInPixel>\n"
      << "    <FileInterne>" << cal << "</FileInterne>\n    <RelativeNameFI>true</RelativeNameFI>\n"
      << "    <Externe>\n      <AltiSol>100</AltiSol>\n      <Profondeur>150</Profondeur>\n"
      << "      <Time>0</Time>\n      <KnownConv>eConvApero_DistM2C</KnownConv>\n"
      << "      <Centre>" << c.center().x() << " " << c.center().y() << " " << c.center().z() << "</Centre>\n"
      << "      <IncCentre>1 1 1</IncCentre>\n      <ParamRotation>\n        <CodageMatr>\n";
    for (int r = 0; r < 3; ++r)
      o << "          <L" << r + 1 << ">" << m(r, 0) << " " << m(r, 1) << " " << m(r, 2) << "</L" << r + 1 << ">\n";
    o << "        </CodageMatr>\n      </ParamRotation>\n    </Externe>\n";
    if (lens.verif > 0) {
      o << "    <Verif><Tol>0.001</Tol><ShowMes>true</ShowMes>\n";
      for (int i = 0; i < lens.verif; ++i) {
        const Eigen::Vector3d X =
            c.Unproject((c.Width() - 1) * ((i * 7) % 11) / 10.0, (c.Height() - 1) * ((i * 3) % 7) / 6.0, 50 + 10 * i);
        Eigen::Vector3d uvd;
        c.Project(X, &uvd);
        o << "      <Appuis><Num>" << i << "</Num><Im>" << uvd.x() + (i == 0 ? lens.verif_move : 0) << " " << uvd.y()
          << "</Im><Ter>" << X.x() << " " << X.y() << " " << X.z() << "</Ter></Appuis>\n";
      }
      o << "    </Verif>\n";
    }
    o
      << "    <ConvOri><KnownConv>eConvApero_DistM2C</KnownConv></ConvOri>\n  </OrientationConique>\n</ExportAPERO>\n";
  }
}

// Largest pixel distance between two cameras' projections of points seen by `a` at 9 x 7
// image positions and 3 depths.
inline double MaxProjectionGap(const PinholeCamera& a, const PinholeCamera& b) {
  double worst = 0;
  for (int j = 0; j <= 6; ++j)
    for (int i = 0; i <= 8; ++i)
      for (double depth : {40.0, 100.0, 250.0}) {
        const Eigen::Vector3d x = a.Unproject((a.Width() - 1) * i / 8.0, (a.Height() - 1) * j / 6.0, depth);
        Eigen::Vector3d pa, pb;
        if (!a.Project(x, &pa) || !b.Project(x, &pb)) return 1e9;
        worst = std::max(worst, (pa.head<2>() - pb.head<2>()).norm());
      }
  return worst;
}

}  // namespace dimkit::testing
