#include "pipelines/gt.h"

#include <chrono>
#include <filesystem>

#include "core/error.h"
#include "core/progress.h"
#include "gt/pipeline.h"
#include "gt/tile_selection.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

void GtOptions::Check() const {
  DIMKIT_REQUIRE(!scene.empty() && !out.empty(), "gt: SCENE and --out are required");
  options.Check();
}

json GtOptions::ToJson() const {
  return {{"scene", scene}, {"out", out}, {"truth", truth}, {"images", images}, {"report", report},
          {"all_tiles", all_tiles}, {"options", options.ToJson()}};
}

namespace {

// The truth folder of a scene: `explicit_dir` if given, else <manifest dir>/truth, else the
// manifest's own folder when it is called "truth" (truth/scene.json). "" when none.
std::string FindTruth(const std::string& scene, const std::string& explicit_dir) {
  if (!explicit_dir.empty()) return explicit_dir;
  const fs::path dir = fs::absolute(scene).parent_path();
  if (fs::exists(dir / "truth" / "depth")) return (dir / "truth").string();
  if (dir.filename() == "truth" && fs::exists(dir / "depth")) return dir.string();
  return "";
}


// The exact truth of image `id` from a truth folder (synth's layout).
struct TruthFiles {
  std::unique_ptr<Camera> camera;
  DepthMap depth;
  Mask seen;
};
TruthFiles ReadTruth(const std::string& truth, const std::string& id, const std::string& crs, const Camera& camera) {
  const fs::path t(truth);
  TruthFiles f{io::ReadCamera((t / "cameras" / (id + ".json")).string(), crs),
               io::ReadFloatRaster((t / "depth" / (id + ".tif")).string()),
               io::ReadMask((t / "masks" / (id + "_lidar_seen.png")).string())};
  DIMKIT_REQUIRE(SameSize(f.depth, f.seen) && f.depth.Width() == camera.Width() && f.depth.Height() == camera.Height(),
                 truth, ": truth rasters of ", id, " do not match the camera size");
  return f;
}

}  // namespace

GtResult RunGt(const GtOptions& a, const Log& log) {
  a.Check();
  const Scene scene = io::ReadScene(a.scene);
  DIMKIT_REQUIRE(!scene.lidar.empty(), a.scene, ": the scene lists no 'lidar' file");
  CheckOutputPaths(SceneInputs(scene, a.scene), {{"--out", (fs::path(a.out) / "gt.json").string()}});
  for (const auto& l : scene.lidar) DIMKIT_REQUIRE(fs::exists(l), l, ": no such file (listed in ", a.scene, ")");
  // Header bounds of every Lidar file, which checks every LAS/LAZ header before any work
  // (unknown for PLY/PCD/XYZ: such files are always read).
  std::vector<gt::Box3> bounds;
  for (const auto& l : scene.lidar) {
    const io::CloudHeader h = io::ReadCloudHeader(l);
    bounds.push_back(h.bounds.value_or(gt::kUnknownBounds));
  }
  std::vector<int> which;
  if (a.images.empty()) {
    for (size_t i = 0; i < scene.images.size(); ++i) which.push_back(static_cast<int>(i));
  } else {
    for (const std::string& id : a.images) {
      const int i = scene.FindImage(id);
      DIMKIT_REQUIRE(i >= 0, "--images: '", id, "' is not an image of ", a.scene);
      which.push_back(i);
    }
  }
  // Cameras and image sizes first: a mismatch fails before hours of work.
  std::vector<std::unique_ptr<Camera>> cams;
  for (int i : which) {
    const SceneImage& im = scene.images[i];
    cams.push_back(io::ReadImageCamera(im, scene.crs));
  }
  const std::string truth = a.report ? FindTruth(a.scene, a.truth) : "";
  DIMKIT_REQUIRE(!a.report || !truth.empty(), "--report: no truth found for ", a.scene,
                 " (expected a 'truth' folder with depth/ beside the manifest, or --truth DIR)");

  // The whole folder is staged and swapped in at the end: an error or an interrupt leaves the
  // earlier gt of this folder complete, or nothing.
  io::StagedFolder stage(a.out, "gt.json");
  const fs::path root(stage.Path());
  json summary = io::SidecarHeader("gt");
  summary["scene"] = fs::absolute(a.scene).string();
  summary["options"] = a.options.ToJson();
  json hashes;
  hashes["scene"] = io::HashFile(a.scene);
  json images = json::array();
  GtResult res;
  auto& result = res.quality;
  Progress bar("gt", static_cast<int64_t>(which.size()), Progress::DefaultEnabled());
  for (size_t k = 0; k < which.size(); ++k) {
    const SceneImage& im = scene.images[which[k]];
    hashes[im.camera_path] = io::HashFile(im.camera_path);
    const auto t0 = std::chrono::steady_clock::now();
    // Only the tiles whose bounds can hold a point this image sees (all with --all-tiles).
    std::vector<std::string> tiles;
    json tiles_json = json::array();
    const gt::TileChoice choice = a.all_tiles ? gt::TileChoice{} : gt::ChooseTiles(*cams[k], bounds, a.options.reproject.margin_px);
    if (a.all_tiles) {
      tiles = scene.lidar;
    } else {
      for (int t : choice.used) tiles.push_back(scene.lidar[size_t(t)]);
    }
    for (const std::string& t : tiles) {
      tiles_json.push_back(t);
      // Only what was read is recorded: hashing a whole block per image would read it all.
      if (!hashes.contains(t)) hashes[t] = io::HashFile(t);
    }
    auto lidar = io::OpenPointStreams(tiles);
    gt::ImageGt g = gt::ComputeImageGt(lidar.get(), *cams[k], a.options, a.report);
    if (tiles.empty()) g.warnings.push_back("no Lidar tile's bounds meet this image: the GT is empty");
    g.stats["lidar_tiles"] = tiles_json;
    const fs::path dir = root / im.id;
    io::WriteFloatGeoTiff((dir / "depth.tif").string(), g.dense.value);
    io::WriteFloatGeoTiff((dir / "depth_sparse.tif").string(), g.sparse.Cropped());
    io::WriteImage8((dir / "source.tif").string(), g.dense.source);
    g.stats["image"] = im.id;
    g.stats["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (a.report) {
      const TruthFiles t = ReadTruth(truth, im.id, scene.crs, *cams[k]);
      const gt::GtQuality q = gt::EvaluateGtAgainstTruth(g, *cams[k], {t.camera.get(), &t.depth, &t.seen}, a.options);
      g.stats["truth"] = q.ToJson();
      result.emplace_back(im.id, q);
    }
    io::WriteJsonFile((dir / "visibility.json").string(), g.stats);
    json entry = {{"id", im.id}, {"depth", (fs::path(a.out) / im.id / "depth.tif").string()},
                  {"projected", g.reproject.projected}, {"kept", g.visibility.kept},
                  {"removed_as_hidden", g.visibility.removed},
                  {"dense_pixels", g.dense.lidar_pixels + g.dense.interpolated_pixels},
                  {"seconds", g.stats["seconds"]}, {"warnings", g.warnings}, {"lidar_tiles", tiles_json},
                  {"lidar_tiles_skipped", choice.skipped.size()}};
    for (const auto& w : g.warnings) log.Err() << "dimkit gt: warning: image " << im.id << ": " << w << "\n";
    images.push_back(entry);
    bar.Advance();
    log.Out() << "gt " << im.id << ": " << g.reproject.projected << " projected, " << g.visibility.removed
        << " hidden removed, " << g.dense.lidar_pixels + g.dense.interpolated_pixels << " dense pixels\n";
  }
  bar.Done();
  summary["inputs"] = hashes;
  summary["images"] = images;
  if (a.report) {
    const json rep = gt::QualityReportJson(result);
    summary["truth_report"] = rep;
    io::WriteJsonFile((root / "report.json").string(), rep);
    const std::string md = gt::QualityReportMarkdown(result);
    io::WriteTextFile((root / "report.md").string(), md);
    res.report_markdown = md;
  }
  io::WriteSidecar((root / "gt.json").string(), summary);
  stage.Commit();
  res.summary = (fs::path(a.out) / "gt.json").string();
  res.summary_json = std::move(summary);
  return res;
}

}  // namespace dimkit::pipelines
