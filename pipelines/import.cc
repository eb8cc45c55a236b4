#include "pipelines/import.h"

#include <algorithm>
#include <functional>
#include <filesystem>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/colmap.h"
#include "io/metashape.h"
#include "io/micmac.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;

namespace {
namespace fs = std::filesystem;

// Largest difference between a recomputed COLMAP point error and the stored one before the
// import warns (pixels).
constexpr double kColmapErrorTolerancePx = 0.01;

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

// The images of the orientations, located under --images: those absent are skipped (and
// listed) or, with --strict, refused; the same image named twice is refused.
struct Located {
  std::vector<size_t> kept;            // indices into the orientations
  std::vector<std::string> paths;      // their images
  std::vector<std::string> missing;    // names not found
};

Located LocateImages(const ImportOptions& a, const std::vector<std::string>& names, const std::string& source) {
  Located l;
  std::set<std::string> seen;
  for (size_t i = 0; i < names.size(); ++i) {
    DIMKIT_REQUIRE(seen.insert(names[i]).second, source, ": image '", names[i], "' is oriented twice");
    const std::string path = (fs::path(a.images) / names[i]).string();
    if (!fs::exists(path)) {
      DIMKIT_REQUIRE(!a.strict, path, ": no such file (the image of '", names[i], "' in ", source,
                     "; without --strict it would be skipped)");
      l.missing.push_back(names[i]);
      continue;
    }
    l.kept.push_back(i);
    l.paths.push_back(path);
  }
  DIMKIT_REQUIRE(!l.kept.empty(), a.images, ": none of the ", names.size(), " images of ", source,
                 " is there (first looked for: ", names.empty() ? "" : names[0], ")");
  return l;
}

// "skipped 3 orientation(s) whose image is not in DIR: a.tif, b.tif, c.tif"
void SaySkipped(const Located& l, const ImportOptions& a, std::ostream& out) {
  if (l.missing.empty()) return;
  out << "skipped " << l.missing.size() << " orientation(s) whose image is not in " << a.images << ":";
  for (size_t i = 0; i < l.missing.size() && i < 20; ++i) out << " " << l.missing[i];
  if (l.missing.size() > 20) out << " ...";
  out << "\n";
}

// The whole output staged, then moved into place as a unit (io::OutputSet): a failed or
// interrupted import leaves nothing behind and never replaces part of an existing scene. The
// cameras go to a staging folder beside cameras/ (an existing cameras/ is replaced only when it
// holds camera files alone), the manifest and CSVs to temporary names in the output folder.
class StagedScene {
 public:
  explicit StagedScene(const std::string& manifest)
      : dir_(fs::absolute(manifest).parent_path()),
        cameras_(outputs_.Folder((dir_ / "cameras").string(), "", {".json"})) {}
  // Where the camera of `id` is written now, and the path the manifest must name.
  std::string StagedCamera(const std::string& id) const { return (fs::path(cameras_) / (id + ".json")).string(); }
  std::string FinalCamera(const std::string& id) const { return (dir_ / "cameras" / (id + ".json")).string(); }
  // A temporary name for a file of the output (final name `final_path`).
  std::string File(const std::string& final_path) { return outputs_.File(final_path); }
  void Commit() { outputs_.Commit(); }

 private:
  fs::path dir_;
  io::OutputSet outputs_;
  std::string cameras_;
};

void CheckLidar(const ImportOptions& a) {
  for (const std::string& l : a.lidar) DIMKIT_REQUIRE(fs::exists(l), l, ": no such file (--lidar)");
}

// Writes the cameras (staged) and the manifest naming their final paths.
void StageSceneWithCameras(const ImportOptions& a, StagedScene* stage,
                           const std::vector<std::pair<std::string, PinholeCamera>>& cams,
                           const std::vector<std::string>& images, const std::string& default_name) {
  Scene scene;
  scene.name = a.name.empty() ? default_name : a.name;
  scene.crs = a.crs;
  for (size_t i = 0; i < cams.size(); ++i) {
    io::WritePinholeCamera(stage->StagedCamera(cams[i].first), cams[i].second);
    scene.images.push_back({cams[i].first, fs::absolute(images[i]).string(), stage->FinalCamera(cams[i].first)});
  }
  for (const std::string& l : a.lidar) scene.lidar.push_back(fs::absolute(l).string());
  io::WriteScene(stage->File(fs::absolute(a.out).string()), scene);
}

void StageTiePoints(const ImportOptions& a, const io::ColmapModel& model, const Similarity& to_world,
                    const std::map<uint32_t, std::string>& id_of, StagedScene* stage, std::ostream& out);

// The outputs against every input, found ones included: the images located under --images
// (an --out inside it must not replace one), the source and the Lidar. Checked once the
// orientations are read, before anything is staged.
void CheckImportOutputs(const ImportOptions& a, const std::vector<std::string>& images,
                        const std::vector<std::pair<std::string, PinholeCamera>>& cams) {
  NamedPaths inputs = {{"the source", a.source}, {"--transform", a.transform}};
  for (const std::string& l : a.lidar) inputs.emplace_back("--lidar", l);
  for (const std::string& im : images) inputs.emplace_back("an image found in --images", im);
  const fs::path dir = fs::absolute(a.out).parent_path();
  NamedPaths outputs = {{"--out", a.out}};
  for (const auto& [id, cam] : cams) outputs.emplace_back("the camera of " + id, (dir / "cameras" / (id + ".json")).string());
  if (a.tie_points) {
    outputs.emplace_back("the tie points", (dir / "tie_points.csv").string());
    outputs.emplace_back("the tie observations", (dir / "tie_observations.csv").string());
  }
  CheckOutputPaths(inputs, outputs);
}

// What every importer shares: the orientations' images located under --images, given ids, and
// each kept orientation's camera made (`make(i)` for orientation i) and checked against its
// image's size (`where(i)` names the orientation in that message).
struct Oriented {
  Located located;
  std::vector<std::pair<std::string, PinholeCamera>> cams;  // (id, camera) per kept orientation
};
Oriented OrientImages(const ImportOptions& a, const std::vector<std::string>& names,
                      const std::function<PinholeCamera(size_t)>& make,
                      const std::function<std::string(size_t)>& where) {
  Oriented o;
  o.located = LocateImages(a, names, a.source);
  std::vector<std::string> kept_names;
  for (size_t i : o.located.kept) kept_names.push_back(names[i]);
  const std::map<std::string, std::string> ids = ImageIds(kept_names);
  for (size_t k = 0; k < o.located.kept.size(); ++k) {
    const size_t i = o.located.kept[k];
    o.cams.emplace_back(ids.at(names[i]), make(i));
    io::CheckImageSize(o.located.paths[k], o.cams.back().second, where(i));
  }
  return o;
}

size_t RunColmap(const ImportOptions& a, std::ostream& out) {
  const io::ColmapModel model = io::ReadColmapModel(a.source);
  DIMKIT_REQUIRE(!model.images.empty(), a.source, ": the model has no registered images");
  const Similarity to_world = ParseTransform(a.transform);
  CheckLidar(a);
  std::vector<std::string> names;
  for (const io::ColmapImage& im : model.images) names.push_back(im.name);
  std::set<std::string> models;
  const Oriented oriented = OrientImages(
      a, names,
      [&](size_t i) {
        const io::ColmapImage& im = model.images[i];
        const io::ColmapCamera& c = model.cameras.at(im.camera_id);
        models.insert(c.model);
        return io::ColmapToPinhole(c, im, to_world, a.source);
      },
      [&](size_t) { return StrCat(a.source, ", looked for in --images ", a.images); });
  const Located& located = oriented.located;
  const auto& cams = oriented.cams;
  std::map<uint32_t, std::string> id_of;
  for (size_t k = 0; k < located.kept.size(); ++k) id_of[model.images[located.kept[k]].id] = cams[k].first;
  const io::ColmapErrorCheck errors = io::CheckColmapPointErrors(model, a.source);
  CheckImportOutputs(a, located.paths, cams);
  StagedScene stage(a.out);
  StageSceneWithCameras(a, &stage, cams, located.paths, fs::path(fs::absolute(a.source)).filename().string());
  if (a.tie_points) StageTiePoints(a, model, to_world, id_of, &stage, out);
  stage.Commit();
  out << "wrote " << a.out << ": " << cams.size() << " images from a " << model.encoding << " COLMAP model ("
      << model.cameras.size() << " camera(s):";
  for (const std::string& m : models) out << " " << m;
  out << "), principal points moved by -0.5 px to dimkit's pixel convention\n";
  if (errors.points > 0) {
    out << "COLMAP's point errors recomputed through these cameras: " << errors.points << " points, largest mean error "
        << std::setprecision(4) << errors.max_error_px << " px, largest difference from COLMAP's "
        << errors.max_difference_px << " px (point " << errors.worst_point << ")\n";
    // COLMAP stores each error at the end of its bundle adjustment; cameras that reproduce the
    // model agree with it to rounding.
    if (errors.max_difference_px > kColmapErrorTolerancePx)
      out << "warning: the recomputed errors differ from COLMAP's by more than " << kColmapErrorTolerancePx
          << " px: the model's points or cameras were changed after its last adjustment, or a camera model is read "
             "differently from COLMAP\n";
  } else {
    out << "no 3D points in the model: COLMAP's errors not checked\n";
  }
  SaySkipped(located, a, out);
  return cams.size();
}

// Tie points in the GCP CSV forms: ground points (role check: they never constrain a
// co-registration by themselves) and their observations in dimkit pixels; observations of
// skipped images are left out.
void StageTiePoints(const ImportOptions& a, const io::ColmapModel& model, const Similarity& to_world,
                    const std::map<uint32_t, std::string>& id_of, StagedScene* stage, std::ostream& out) {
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
      const auto id = id_of.find(image);
      if (id == id_of.end()) continue;  // a skipped image
      const Eigen::Vector2d uv = io::ColmapToDimkitPixel(it->second->xy[index]);
      obs.push_back({g.id, id->second, uv.x(), uv.y(), 0.5});
    }
  }
  const fs::path dir = fs::absolute(a.out).parent_path();
  io::WriteGroundPoints(stage->File((dir / "tie_points.csv").string()), ground);
  io::WriteObservations(stage->File((dir / "tie_observations.csv").string()), obs);
  out << "tie points: " << (dir / "tie_points.csv").string() << " and tie_observations.csv: " << ground.size()
      << " points, " << obs.size() << " observations\n";
}

size_t RunMicmac(const ImportOptions& a, std::ostream& out) {
  const std::vector<io::MicmacOrientation> oris = io::ReadMicmacOrientations(a.source);
  const Similarity to_world = ParseTransform(a.transform);
  CheckLidar(a);
  std::vector<std::string> names;
  for (const io::MicmacOrientation& o : oris) names.push_back(o.image);
  std::map<std::string, int> lenses;
  int verif_pairs = 0, without_verif = 0;
  double verif_worst = 0;
  std::string verif_where;
  const Oriented oriented = OrientImages(
      a, names,
      [&](size_t i) {
        const io::MicmacOrientation& o = oris[i];
        const io::MicmacVerifCheck v = io::CheckMicmacVerif(o);
        verif_pairs += v.pairs;
        without_verif += v.pairs == 0;
        if (v.pairs > 0 && v.max_px >= verif_worst) verif_worst = v.max_px, verif_where = o.file;
        std::string lens;
        for (const std::string& n : o.calibration.names) lens += (lens.empty() ? "" : "+") + n;
        ++lenses[lens.empty() ? "no distortion" : lens];
        return io::MicmacToPinhole(o, to_world);
      },
      [&](size_t i) {
        return StrCat(oris[i].file, " (SzIm of ", oris[i].calibration.file, "), looked for in --images ", a.images);
      });
  const Located& located = oriented.located;
  const auto& cams = oriented.cams;
  CheckImportOutputs(a, located.paths, cams);
  StagedScene stage(a.out);
  StageSceneWithCameras(a, &stage, cams, located.paths, fs::path(fs::absolute(a.source)).filename().string());
  stage.Commit();
  out << "wrote " << a.out << ": " << cams.size() << " images from " << a.source << "; distortion held exactly (";
  bool first = true;
  for (const auto& [name, count] : lenses) out << (first ? "" : ", ") << count << " " << name, first = false;
  out << ")\n";
  if (verif_pairs > 0)
    out << "MicMac's <Verif>: " << verif_pairs << " pairs reprojected, largest residual " << std::setprecision(3)
        << verif_worst << " px (" << verif_where << ")\n";
  if (without_verif > 0) out << without_verif << " orientation(s) without a <Verif> block: not checked\n";
  SaySkipped(located, a, out);
  return cams.size();
}

// Metashape names cameras by label, usually the image's name without its extension.
std::string MetashapeImageName(const std::string& images, const std::string& label) {
  if (fs::exists(fs::path(images) / label)) return label;
  for (const char* ext : {".tif", ".TIF", ".tiff", ".jpg", ".JPG", ".jpeg", ".png", ".PNG", ".dng"})
    if (fs::exists(fs::path(images) / (label + ext))) return label + ext;
  return label;
}

size_t RunMetashape(const ImportOptions& a, std::ostream& out) {
  const io::MetashapeChunk chunk = io::ReadMetashapeCameras(a.source);
  std::optional<Similarity> to_world;
  if (!a.transform.empty()) to_world = ParseTransform(a.transform);
  CheckLidar(a);
  std::vector<const io::MetashapeCamera*> usable;
  std::vector<std::string> names, unaligned;
  for (const io::MetashapeCamera& c : chunk.cameras) {
    if (!c.enabled || !c.transform) {
      unaligned.push_back(c.label);
      continue;
    }
    usable.push_back(&c);
    names.push_back(MetashapeImageName(a.images, c.label));
  }
  DIMKIT_REQUIRE(!usable.empty(), a.source, ": no enabled, aligned camera (", chunk.cameras.size(), " listed)");
  const Oriented oriented = OrientImages(
      a, names, [&](size_t i) { return io::MetashapeToPinhole(chunk, *usable[i], to_world, a.crs); },
      [&](size_t i) {
        return StrCat(a.source, ": camera ", usable[i]->label, " (its sensor's resolution), looked for in --images ",
                      a.images);
      });
  const Located& located = oriented.located;
  const auto& cams = oriented.cams;
  CheckImportOutputs(a, located.paths, cams);
  StagedScene stage(a.out);
  StageSceneWithCameras(a, &stage, cams, located.paths, chunk.label.empty() ? "metashape" : chunk.label);
  stage.Commit();
  out << "wrote " << a.out << ": " << cams.size() << " images from " << a.source << " (" << chunk.sensors.size()
      << " sensor(s), lens held exactly); placed by "
      << (to_world ? "--transform" : chunk.geocentric ? "the chunk transform, geocentric, converted to " + a.crs
                                                      : std::string("the chunk transform (local frame)"))
      << "\n";
  if (!unaligned.empty()) {
    out << "skipped " << unaligned.size() << " disabled or unaligned camera(s):";
    for (size_t i = 0; i < unaligned.size() && i < 20; ++i) out << " " << unaligned[i];
    out << (unaligned.size() > 20 ? " ...\n" : "\n");
  }
  SaySkipped(located, a, out);
  return cams.size();
}

}  // namespace

void ImportOptions::Check() const {
  DIMKIT_REQUIRE(tool == "colmap" || tool == "micmac" || tool == "metashape", "import: expected colmap, micmac or ",
                 "metashape, got '", tool, "'");
  DIMKIT_REQUIRE(!source.empty() && !images.empty() && !out.empty(), "import ", tool,
                 ": the source, --images and --out are required");
  DIMKIT_REQUIRE(!tie_points || tool == "colmap", "--tie-points: only COLMAP models carry tie points here");
}

nlohmann::json ImportOptions::ToJson() const {
  return {{"tool", tool}, {"source", source}, {"images", images}, {"out", out}, {"transform", transform},
          {"crs", crs}, {"name", name}, {"lidar", lidar}, {"tie_points", tie_points}, {"strict", strict}};
}

std::string ImportResult::Brief() const {
  std::string s;
  for (const std::string& l : lines) s += l;
  return s;
}

ImportResult RunImport(const ImportOptions& a, const Log& /*log*/) {
  a.Check();
  NamedPaths inputs = {{"the source", a.source}, {"--transform", a.transform}};
  for (const std::string& l : a.lidar) inputs.emplace_back("--lidar", l);
  CheckOutputPaths(inputs, {{"--out", a.out}});
  std::ostringstream out;
  size_t n = 0;
  if (a.tool == "colmap") {
    n = RunColmap(a, out);
  } else if (a.tool == "metashape") {
    n = RunMetashape(a, out);
  } else {
    DIMKIT_REQUIRE(a.tool == "micmac", "import: expected colmap, micmac or metashape, got '", a.tool, "'");
    n = RunMicmac(a, out);
  }
  ImportResult r;
  r.out = a.out;
  r.images = n;
  std::istringstream s(out.str());
  for (std::string line; std::getline(s, line);) r.lines.push_back(line + "\n");
  return r;
}

}  // namespace dimkit::pipelines
