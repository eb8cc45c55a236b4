// dimkit import colmap MODEL_DIR | micmac ORI_DIR --images DIR --out SCENE.json [...]
//
// Orientations from other tools as a dimkit scene: one camera JSON per image (beside the
// manifest, in cameras/), the manifest naming the images found in --images, optionally the
// Lidar and CRS of the block, and (COLMAP) the sparse points as tie points.
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "apps/args.h"
#include "core/error.h"
#include "io/atomic_file.h"
#include "io/colmap.h"
#include "io/micmac.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace {
namespace fs = std::filesystem;

Similarity ParseTransform(const std::string& value) {
  if (value.empty()) return {};
  std::string text = value;
  if (fs::exists(value)) text = io::ReadTextFile(value);
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream s(text);
  std::vector<double> v;
  std::string token;
  while (s >> token) {
    try {
      size_t used = 0;
      v.push_back(std::stod(token, &used));
      DIMKIT_REQUIRE(used == token.size(), "--transform: '", token, "' is not a number");
    } catch (const std::logic_error&) {
      throw InputError(StrCat("--transform: '", token, "' is not a number (expected 16 numbers or a file of them)"));
    }
  }
  return io::SimilarityFromMatrix(v, StrCat("--transform ", value));
}

// An id from the image name: its stem, or the whole relative name with separators replaced
// when stems repeat.
std::map<std::string, std::string> ImageIds(const std::vector<std::string>& names) {
  std::map<std::string, int> stems;
  for (const std::string& n : names) ++stems[fs::path(n).stem().string()];
  std::map<std::string, std::string> ids;
  for (const std::string& n : names) {
    std::string id = fs::path(n).stem().string();
    if (stems[id] > 1) {
      id = fs::path(n).replace_extension().string();
      std::replace(id.begin(), id.end(), '/', '_');
    }
    ids[n] = id;
  }
  return ids;
}

// Locates an image under --images and checks its size against its camera.
std::string LocateImage(const std::string& dir, const std::string& name, const PinholeCamera& cam,
                        const std::string& source) {
  const std::string path = (fs::path(dir) / name).string();
  io::CheckImageSize(path, cam, StrCat(source, ", looked for in --images ", dir));
  return path;
}

void WriteSceneWithCameras(const ImportArgs& a, const std::vector<std::pair<std::string, PinholeCamera>>& cams,
                           const std::vector<std::string>& images, const std::string& default_name) {
  Scene scene;
  scene.name = a.name.empty() ? default_name : a.name;
  scene.crs = a.crs;
  const fs::path dir = fs::absolute(a.out).parent_path();
  for (size_t i = 0; i < cams.size(); ++i) {
    const std::string cam_path = (dir / "cameras" / (cams[i].first + ".json")).string();
    io::WritePinholeCamera(cam_path, cams[i].second);
    scene.images.push_back({cams[i].first, fs::absolute(images[i]).string(), cam_path});
  }
  for (const std::string& l : a.lidar) {
    DIMKIT_REQUIRE(fs::exists(l), l, ": no such file (--lidar)");
    scene.lidar.push_back(fs::absolute(l).string());
  }
  io::WriteScene(a.out, scene);
}

void RunColmap(const ImportArgs& a, std::ostream& out) {
  const io::ColmapModel model = io::ReadColmapModel(a.source);
  DIMKIT_REQUIRE(!model.images.empty(), a.source, ": the model has no registered images");
  const Similarity to_world = ParseTransform(a.transform);
  std::vector<std::string> names;
  for (const io::ColmapImage& im : model.images) names.push_back(im.name);
  const std::map<std::string, std::string> ids = ImageIds(names);
  std::vector<std::pair<std::string, PinholeCamera>> cams;
  std::vector<std::string> images;
  std::map<uint32_t, std::string> id_of;
  std::set<std::string> models;
  for (const io::ColmapImage& im : model.images) {
    const io::ColmapCamera& c = model.cameras.at(im.camera_id);
    models.insert(c.model);
    cams.emplace_back(ids.at(im.name), io::ColmapToPinhole(c, im, to_world, a.source));
    images.push_back(LocateImage(a.images, im.name, cams.back().second, a.source));
    id_of[im.id] = ids.at(im.name);
  }
  WriteSceneWithCameras(a, cams, images, fs::path(fs::absolute(a.source)).filename().string());
  out << "wrote " << a.out << ": " << cams.size() << " images from a " << model.encoding << " COLMAP model ("
      << model.cameras.size() << " camera(s):";
  for (const std::string& m : models) out << " " << m;
  out << "), principal points moved by -0.5 px to dimkit's pixel convention\n";
  if (!a.tie_points) return;
  // Tie points in the GCP CSV forms: ground points (role check: they never constrain a
  // co-registration by themselves) and their observations in dimkit pixels.
  std::vector<GroundPoint> ground;
  std::vector<GcpObservation> obs;
  std::map<uint32_t, const io::ColmapImage*> by_id;
  for (const io::ColmapImage& im : model.images) by_id[im.id] = &im;
  for (const io::ColmapPoint& p : model.points) {
    GroundPoint g;
    g.id = StrCat("t", p.id);
    const Eigen::Vector3d x = to_world.Apply(p.xyz);
    g.x = x.x(), g.y = x.y(), g.z = x.z();
    g.role = GroundPoint::Role::kCheck;
    ground.push_back(g);
    for (const auto& [image, index] : p.track) {
      const auto it = by_id.find(image);
      DIMKIT_REQUIRE(it != by_id.end() && index < it->second->xy.size(), a.source, ": point ", p.id,
                     " is observed as keypoint ", index, " of image ", image, ", which the model does not hold");
      const Eigen::Vector2d& uv = it->second->xy[index];
      obs.push_back({g.id, id_of.at(image), uv.x() - 0.5, uv.y() - 0.5, 0.5});
    }
  }
  const fs::path dir = fs::absolute(a.out).parent_path();
  io::WriteGroundPoints((dir / "tie_points.csv").string(), ground);
  io::WriteObservations((dir / "tie_observations.csv").string(), obs);
  out << "wrote " << (dir / "tie_points.csv").string() << " and tie_observations.csv: " << ground.size()
      << " points, " << obs.size() << " observations\n";
}

void RunMicmac(const ImportArgs& a, std::ostream& out) {
  DIMKIT_REQUIRE(!a.tie_points, "--tie-points: only COLMAP models carry tie points here");
  DIMKIT_REQUIRE(a.max_fit_residual > 0, "--max-fit-residual: expected a positive number of pixels");
  const std::vector<io::MicmacOrientation> oris = io::ReadMicmacOrientations(a.source);
  const Similarity to_world = ParseTransform(a.transform);
  std::vector<std::string> names;
  for (const io::MicmacOrientation& o : oris) names.push_back(o.image);
  const std::map<std::string, std::string> ids = ImageIds(names);
  std::vector<std::pair<std::string, PinholeCamera>> cams;
  std::vector<std::string> images;
  int fitted = 0;
  double worst = 0;
  for (const io::MicmacOrientation& o : oris) {
    const io::MicmacConversion c = io::MicmacToPinhole(o, to_world, a.max_fit_residual);
    fitted += !c.exact;
    worst = std::max(worst, c.max_residual_px);
    cams.emplace_back(ids.at(o.image), c.camera);
    images.push_back(LocateImage(a.images, o.image, c.camera, o.file));
  }
  WriteSceneWithCameras(a, cams, images, fs::path(fs::absolute(a.source)).filename().string());
  out << "wrote " << a.out << ": " << cams.size() << " images from " << a.source << "; ";
  if (fitted == 0) {
    out << "every distortion held exactly\n";
  } else {
    out << fitted << " camera(s) with distortion fitted to OpenCV's model, largest residual " << std::setprecision(3)
        << worst << " px (limit " << a.max_fit_residual << ")\n";
  }
}

}  // namespace

void RunImport(const ImportArgs& a, std::ostream& out, std::ostream& /*err*/) {
  if (a.tool == "colmap") {
    RunColmap(a, out);
  } else {
    DIMKIT_CHECK(a.tool == "micmac");
    RunMicmac(a, out);
  }
}

}  // namespace dimkit::apps
