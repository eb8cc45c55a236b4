#include "io/colmap.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <Eigen/Dense>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/little_endian.h"

namespace dimkit::io {
namespace {
namespace fs = std::filesystem;

// COLMAP's camera models: id in the binary files, name, number of parameters.
struct ModelDef {
  int id;
  const char* name;
  int params;
};
constexpr ModelDef kModels[] = {{0, "SIMPLE_PINHOLE", 3}, {1, "PINHOLE", 4},         {2, "SIMPLE_RADIAL", 4},
                                {3, "RADIAL", 5},         {4, "OPENCV", 8},          {5, "OPENCV_FISHEYE", 8},
                                {6, "FULL_OPENCV", 12},   {7, "FOV", 5},             {8, "SIMPLE_RADIAL_FISHEYE", 4},
                                {9, "RADIAL_FISHEYE", 5}, {10, "THIN_PRISM_FISHEYE", 12}};

const ModelDef* ModelByName(const std::string& n) {
  for (const ModelDef& m : kModels)
    if (n == m.name) return &m;
  return nullptr;
}
const ModelDef* ModelById(int id) {
  for (const ModelDef& m : kModels)
    if (id == m.id) return &m;
  return nullptr;
}

// Non-comment, non-empty lines with their 1-based numbers.
std::vector<std::pair<int, std::string>> DataLines(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::vector<std::pair<int, std::string>> lines;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    lines.emplace_back(n, line);
  }
  return lines;
}

template <typename T>
T Field(std::istringstream& s, const std::string& path, int line, const char* what) {
  T v;
  DIMKIT_REQUIRE(static_cast<bool>(s >> v), path, ":", line, ": expected ", what);
  return v;
}

void ReadCamerasText(const std::string& path, ColmapModel* m) {
  for (const auto& [n, text] : DataLines(path)) {
    std::istringstream s(text);
    ColmapCamera c;
    c.source = StrCat(path, ":", n);
    c.id = Field<uint32_t>(s, path, n, "CAMERA_ID (an integer)");
    c.model = Field<std::string>(s, path, n, "MODEL");
    c.width = Field<int>(s, path, n, "WIDTH");
    c.height = Field<int>(s, path, n, "HEIGHT");
    double v;
    while (s >> v) c.params.push_back(v);
    DIMKIT_REQUIRE(s.eof(), path, ":", n, ": a parameter is not a number");
    const ModelDef* def = ModelByName(c.model);
    DIMKIT_REQUIRE(def != nullptr, path, ":", n, ": unknown camera model '", c.model, "'");
    DIMKIT_REQUIRE(int(c.params.size()) == def->params, path, ":", n, ": model ", c.model, " has ", def->params,
                   " parameters, the line gives ", c.params.size());
    DIMKIT_REQUIRE(c.width > 0 && c.height > 0, path, ":", n, ": WIDTH and HEIGHT must be positive");
    DIMKIT_REQUIRE(m->cameras.emplace(c.id, c).second, path, ":", n, ": camera ", c.id, " listed twice");
  }
}

void ReadImagesText(const std::string& path, ColmapModel* m) {
  // Two lines per image: the pose, then the keypoints (possibly empty, so blank lines count).
  std::istringstream in(ReadTextFile(path));
  std::vector<std::pair<int, std::string>> lines;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    lines.emplace_back(n, line);
  }
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto& [n, text] = lines[i];
    if (text.find_first_not_of(" \t") == std::string::npos) continue;  // a trailing blank line
    std::istringstream s(text);
    ColmapImage im;
    im.id = Field<uint32_t>(s, path, n, "IMAGE_ID");
    const double qw = Field<double>(s, path, n, "QW"), qx = Field<double>(s, path, n, "QX"),
                 qy = Field<double>(s, path, n, "QY"), qz = Field<double>(s, path, n, "QZ");
    im.q = Eigen::Quaterniond(qw, qx, qy, qz);
    for (int k = 0; k < 3; ++k) im.t[k] = Field<double>(s, path, n, "TX TY TZ");
    im.camera_id = Field<uint32_t>(s, path, n, "CAMERA_ID");
    std::getline(s >> std::ws, im.name);
    DIMKIT_REQUIRE(!im.name.empty(), path, ":", n, ": expected NAME after CAMERA_ID");
    // The keypoint line: X Y POINT3D_ID triples.
    if (i + 1 < lines.size()) {
      const auto& [n2, pts] = lines[++i];
      std::istringstream p(pts);
      double x, y;
      int64_t id;
      while (p >> x) {
        DIMKIT_REQUIRE(static_cast<bool>(p >> y >> id), path, ":", n2, ": keypoints must be X Y POINT3D_ID triples");
        im.xy.emplace_back(x, y);
        im.point3d.push_back(id);
      }
      DIMKIT_REQUIRE(p.eof(), path, ":", n2, ": a keypoint field is not a number");
    }
    m->images.push_back(std::move(im));
  }
}

void ReadPointsText(const std::string& path, ColmapModel* m) {
  for (const auto& [n, text] : DataLines(path)) {
    std::istringstream s(text);
    ColmapPoint p;
    p.id = Field<uint64_t>(s, path, n, "POINT3D_ID");
    for (int k = 0; k < 3; ++k) p.xyz[k] = Field<double>(s, path, n, "X Y Z");
    for (int k = 0; k < 3; ++k) p.rgb[size_t(k)] = uint8_t(Field<int>(s, path, n, "R G B"));
    p.error = Field<double>(s, path, n, "ERROR");
    uint32_t image, index;
    while (s >> image) {
      DIMKIT_REQUIRE(static_cast<bool>(s >> index), path, ":", n, ": the track must be IMAGE_ID POINT2D_IDX pairs");
      p.track.emplace_back(image, index);
    }
    DIMKIT_REQUIRE(s.eof(), path, ":", n, ": a track field is not an integer");
    m->points.push_back(std::move(p));
  }
}

// Little-endian binary records with bounds checks that name the file and the record.
class BinaryReader {
 public:
  explicit BinaryReader(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    DIMKIT_REQUIRE(in.good(), path, ": cannot open for reading");
    bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  template <typename T>
  T Get(const char* what) {
    DIMKIT_REQUIRE(bytes_.size() - pos_ >= sizeof(T), path_, ": truncated at byte ", pos_, " (", record_, "): expected ",
                   what);
    const T v = GetLe<T>(reinterpret_cast<const uint8_t*>(bytes_.data()) + pos_);
    pos_ += sizeof(T);
    return v;
  }
  std::string String(const char* what) {
    const size_t end = bytes_.find('\0', pos_);
    DIMKIT_REQUIRE(end != std::string::npos, path_, ": truncated at byte ", pos_, " (", record_, "): expected ", what,
                   " ending in a NUL byte");
    std::string s = bytes_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return s;
  }
  // A count that the remaining bytes can hold at `each` bytes per item (so a corrupt count
  // fails here instead of allocating).
  uint64_t Count(size_t each, const char* what) {
    const uint64_t n = Get<uint64_t>(what);
    DIMKIT_REQUIRE(n <= (bytes_.size() - pos_) / each, path_, ": ", what, " is ", n, " (", record_,
                   "), more than the file can hold");
    return n;
  }
  void Record(std::string r) { record_ = std::move(r); }
  bool AtEnd() const { return pos_ == bytes_.size(); }
  const std::string& Path() const { return path_; }

 private:
  std::string path_, bytes_, record_ = "header";
  size_t pos_ = 0;
};

void ReadCamerasBinary(const std::string& path, ColmapModel* m) {
  BinaryReader r(path);
  const uint64_t n = r.Count(24, "the number of cameras");
  for (uint64_t i = 0; i < n; ++i) {
    r.Record(StrCat("camera ", i));
    ColmapCamera c;
    c.source = StrCat(path, ", camera record ", i + 1);
    c.id = r.Get<uint32_t>("camera_id");
    const int model = r.Get<int32_t>("model_id");
    const ModelDef* def = ModelById(model);
    DIMKIT_REQUIRE(def != nullptr, path, ": camera ", c.id, ": unknown model id ", model);
    c.model = def->name;
    const uint64_t w = r.Get<uint64_t>("width"), h = r.Get<uint64_t>("height");
    DIMKIT_REQUIRE(w > 0 && h > 0 && w < (1u << 20) && h < (1u << 20), path, ": camera ", c.id, ": size ", w, " x ", h,
                   " is implausible");
    c.width = int(w);
    c.height = int(h);
    for (int k = 0; k < def->params; ++k) c.params.push_back(r.Get<double>("a camera parameter"));
    DIMKIT_REQUIRE(m->cameras.emplace(c.id, c).second, path, ": camera ", c.id, " listed twice");
  }
  DIMKIT_REQUIRE(r.AtEnd(), path, ": bytes after the last camera");
}

void ReadImagesBinary(const std::string& path, ColmapModel* m) {
  BinaryReader r(path);
  const uint64_t n = r.Count(64, "the number of images");
  for (uint64_t i = 0; i < n; ++i) {
    r.Record(StrCat("image ", i));
    ColmapImage im;
    im.id = r.Get<uint32_t>("image_id");
    double q[4];
    for (double& v : q) v = r.Get<double>("qvec");
    im.q = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    for (int k = 0; k < 3; ++k) im.t[k] = r.Get<double>("tvec");
    im.camera_id = r.Get<uint32_t>("camera_id");
    im.name = r.String("the image name");
    const uint64_t points = r.Count(24, "the number of keypoints");
    for (uint64_t k = 0; k < points; ++k) {
      const double x = r.Get<double>("keypoint x"), y = r.Get<double>("keypoint y");
      im.xy.emplace_back(x, y);
      im.point3d.push_back(r.Get<int64_t>("keypoint point3D_id"));
    }
    m->images.push_back(std::move(im));
  }
  DIMKIT_REQUIRE(r.AtEnd(), path, ": bytes after the last image");
}

void ReadPointsBinary(const std::string& path, ColmapModel* m) {
  BinaryReader r(path);
  const uint64_t n = r.Count(51, "the number of points");
  for (uint64_t i = 0; i < n; ++i) {
    r.Record(StrCat("point ", i));
    ColmapPoint p;
    p.id = r.Get<uint64_t>("point3D_id");
    for (int k = 0; k < 3; ++k) p.xyz[k] = r.Get<double>("xyz");
    for (int k = 0; k < 3; ++k) p.rgb[size_t(k)] = r.Get<uint8_t>("rgb");
    p.error = r.Get<double>("error");
    const uint64_t track = r.Count(8, "the track length");
    for (uint64_t k = 0; k < track; ++k) {
      const uint32_t image = r.Get<uint32_t>("track image_id");
      p.track.emplace_back(image, r.Get<uint32_t>("track point2D_idx"));
    }
    m->points.push_back(std::move(p));
  }
  DIMKIT_REQUIRE(r.AtEnd(), path, ": bytes after the last point");
}

}  // namespace

ColmapModel ReadColmapModel(const std::string& dir) {
  DIMKIT_REQUIRE(fs::is_directory(dir), dir, ": not a folder (expected a COLMAP sparse model: cameras, images, points3D)");
  ColmapModel m;
  const bool text = fs::exists(fs::path(dir) / "cameras.txt");
  const bool binary = fs::exists(fs::path(dir) / "cameras.bin");
  DIMKIT_REQUIRE(text || binary, dir, ": no cameras.txt or cameras.bin (is this a COLMAP sparse model folder, "
                                      "such as sparse/0?)");
  const std::string ext = text ? ".txt" : ".bin";
  m.encoding = text ? "text" : "binary";
  const std::string cameras = (fs::path(dir) / ("cameras" + ext)).string();
  const std::string images = (fs::path(dir) / ("images" + ext)).string();
  const std::string points = (fs::path(dir) / ("points3D" + ext)).string();
  DIMKIT_REQUIRE(fs::exists(images), images, ": no such file (the model's images)");
  if (text) {
    ReadCamerasText(cameras, &m);
    ReadImagesText(images, &m);
    if (fs::exists(points)) ReadPointsText(points, &m);
  } else {
    ReadCamerasBinary(cameras, &m);
    ReadImagesBinary(images, &m);
    if (fs::exists(points)) ReadPointsBinary(points, &m);
  }
  for (const ColmapImage& im : m.images) {
    DIMKIT_REQUIRE(m.cameras.count(im.camera_id), images, ": image ", im.id, " (", im.name, ") uses camera ",
                   im.camera_id, ", which ", cameras, " does not list");
    DIMKIT_REQUIRE(std::abs(im.q.norm() - 1) < 1e-3, images, ": image ", im.id, " (", im.name,
                   "): the quaternion has norm ", im.q.norm(), ", expected 1");
  }
  return m;
}

Similarity SimilarityFromMatrix(const std::vector<double>& v, const std::string& what) {
  DIMKIT_REQUIRE(v.size() == 16, what, ": expected 16 numbers (a 4 x 4 matrix, row-major), got ", v.size());
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[size_t(i)];
  DIMKIT_REQUIRE(m(3, 0) == 0 && m(3, 1) == 0 && m(3, 2) == 0 && m(3, 3) == 1, what,
                 ": the last row must be 0 0 0 1");
  Similarity s;
  const Eigen::Matrix3d a = m.topLeftCorner<3, 3>();
  s.scale = std::cbrt(a.determinant());
  DIMKIT_REQUIRE(s.scale > 0, what, ": the 3 x 3 part has a non-positive determinant (a reflection or degenerate)");
  s.rotation = a / s.scale;
  const double err = (s.rotation * s.rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  DIMKIT_REQUIRE(err < 1e-6, what, ": not a similarity (the 3 x 3 part over its scale ", s.scale,
                 " is not a rotation: R R^T differs from I by ", err, ")");
  s.translation = m.topRightCorner<3, 1>();
  return s;
}

PinholeCamera ColmapToPinhole(const ColmapCamera& c, const ColmapImage& im, const Similarity& to_world,
                              const std::string& name) {
  const std::vector<double>& p = c.params;
  for (size_t i = 0; i < p.size(); ++i)
    DIMKIT_REQUIRE(std::isfinite(p[i]), c.source.empty() ? name : c.source, ": camera ", c.id, " (", c.model, "): parameter ", i + 1,
                   " is not a finite number");
  double fx, fy, cx, cy;
  Lens lens;
  // Models with one focal length put f, cx, cy first; the others fx, fy, cx, cy. The lens
  // coefficients follow in COLMAP's order (camera_models.h).
  const bool one_f = c.model == "SIMPLE_PINHOLE" || c.model == "SIMPLE_RADIAL" || c.model == "RADIAL" ||
                     c.model == "SIMPLE_RADIAL_FISHEYE" || c.model == "RADIAL_FISHEYE";
  auto set = [&](LensModel m, std::initializer_list<std::pair<int, int>> slots) {
    lens.model = m;
    for (auto [slot, index] : slots) lens.c[size_t(slot)] = p[size_t(index)];
  };
  if (one_f) {
    fx = fy = p[0], cx = p[1], cy = p[2];
  } else {
    fx = p[0], fy = p[1], cx = p[2], cy = p[3];
  }
  if (c.model == "SIMPLE_PINHOLE" || c.model == "PINHOLE") {
  } else if (c.model == "SIMPLE_RADIAL") {
    set(LensModel::kOpenCv, {{0, 3}});
  } else if (c.model == "RADIAL") {
    set(LensModel::kOpenCv, {{0, 3}, {1, 4}});
  } else if (c.model == "OPENCV") {
    set(LensModel::kOpenCv, {{0, 4}, {1, 5}, {2, 6}, {3, 7}});
  } else if (c.model == "FULL_OPENCV") {
    set(LensModel::kOpenCv, {{0, 4}, {1, 5}, {2, 6}, {3, 7}, {4, 8}, {5, 9}, {6, 10}, {7, 11}});
  } else if (c.model == "OPENCV_FISHEYE") {
    set(LensModel::kOpenCvFisheye, {{0, 4}, {1, 5}, {2, 6}, {3, 7}});
  } else if (c.model == "SIMPLE_RADIAL_FISHEYE") {
    set(LensModel::kOpenCvFisheye, {{0, 3}});
  } else if (c.model == "RADIAL_FISHEYE") {
    set(LensModel::kOpenCvFisheye, {{0, 3}, {1, 4}});
  } else if (c.model == "FOV") {
    set(LensModel::kFov, {{0, 4}});
  } else if (c.model == "THIN_PRISM_FISHEYE") {
    set(LensModel::kThinPrismFisheye, {{0, 4}, {1, 5}, {2, 6}, {3, 7}, {4, 8}, {5, 9}, {6, 10}, {7, 11}});
  } else {
    throw InputError(StrCat(name, ": camera ", c.id, ": COLMAP model ", c.model,
                            " is not supported (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV, "
                            "OPENCV_FISHEYE, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, FOV and THIN_PRISM_FISHEYE are)"));
  }
  DIMKIT_REQUIRE(fx > 0 && fy > 0, c.source.empty() ? name : c.source, ": camera ", c.id, " (", c.model,
                 "): focal length must be positive, got ", fx, ", ", fy);
  // x_cam = Rc X + tc: the centre is -Rc^T tc.
  const Eigen::Matrix3d rc = im.q.normalized().toRotationMatrix();
  const Eigen::Vector3d cc = -rc.transpose() * im.t;
  PinholeCamera cam = PinholeCamera::WithLens(c.width, c.height, fx, fy, cx + kColmapToDimkitPx, cy + kColmapToDimkitPx, lens,
                                              to_world.MoveRotation(rc), to_world.MoveCentre(cc));
  const std::string problem = cam.LensProblem();
  DIMKIT_REQUIRE(problem.empty(), c.source.empty() ? name : c.source, ": camera ", c.id, " (", c.model, "): ", problem);
  return cam;
}

}  // namespace dimkit::io

namespace dimkit::io {

ColmapErrorCheck CheckColmapPointErrors(const ColmapModel& model, const std::string& name) {
  std::map<uint32_t, size_t> index;
  std::vector<PinholeCamera> cams;
  for (size_t i = 0; i < model.images.size(); ++i) {
    const ColmapImage& im = model.images[i];
    auto cit = model.cameras.find(im.camera_id);
    DIMKIT_REQUIRE(cit != model.cameras.end(), name, ": image ", im.id, " names camera ", im.camera_id,
                   ", which the model does not have");
    cams.push_back(ColmapToPinhole(cit->second, im, Similarity(), name));
    index[im.id] = i;
  }
  ColmapErrorCheck r;
  for (const ColmapPoint& p : model.points) {
    if (p.track.empty()) continue;
    double sum = 0;
    for (const auto& [image, key] : p.track) {
      auto it = index.find(image);
      DIMKIT_REQUIRE(it != index.end(), name, ": point ", p.id, " is seen in image ", image,
                     ", which the model does not have");
      const ColmapImage& im = model.images[it->second];
      DIMKIT_REQUIRE(key < im.xy.size(), name, ": point ", p.id, " names keypoint ", key, " of image ", image,
                     ", which has ", im.xy.size());
      Eigen::Vector3d uvd;
      const Eigen::Vector2d obs = ColmapToDimkitPixel(im.xy[key]);
      sum += cams[it->second].Project(p.xyz, &uvd) ? (uvd.head<2>() - obs).norm()
                                                   : std::numeric_limits<double>::infinity();
    }
    const double e = sum / double(p.track.size());
    ++r.points;
    r.max_error_px = std::max(r.max_error_px, e);
    const double d = std::fabs(e - p.error);
    if (!(d <= r.max_difference_px)) r.max_difference_px = d, r.worst_point = p.id;
  }
  return r;
}

}  // namespace dimkit::io
