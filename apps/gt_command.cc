// dimkit gt SCENE.json --out DIR [--images id,id] [--report] ...
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/gt_report.h"
#include "core/error.h"
#include "core/progress.h"
#include "gt/pipeline.h"
#include "io/atomic_file.h"
#include "gt/tile_selection.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

std::string HashFile(const std::string& path) {
  // FNV-1a 64 over the bytes: enough to tell inputs apart in gt.json (not a security hash).
  std::ifstream f(path, std::ios::binary);
  uint64_t h = 1469598103934665603ull;
  std::vector<char> buf(1 << 20);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    for (std::streamsize i = 0; i < f.gcount(); ++i) {
      h ^= static_cast<uint8_t>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  std::ostringstream s;
  s << "fnv1a64:" << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

std::vector<std::string> SplitIds(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string id; std::getline(in, id, ',');)
    if (!id.empty()) out.push_back(id);
  return out;
}

GtRunSummary RunGt(const GtRunArgs& a, std::ostream& out, std::ostream& err) {
  a.options.Check();
  const Scene scene = io::ReadScene(a.scene);
  DIMKIT_REQUIRE(!scene.lidar.empty(), a.scene, ": the scene lists no 'lidar' file");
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
    for (const std::string& id : SplitIds(a.images)) {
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

  json summary;
  summary["dimkit"] = "gt";
  summary["version"] = "0.1.0";
  summary["scene"] = fs::absolute(a.scene).string();
  summary["options"] = a.options.ToJson();
  json hashes;
  hashes["scene"] = HashFile(a.scene);
  json images = json::array();
  GtRunSummary result;
  Progress bar("gt", static_cast<int64_t>(which.size()), Progress::DefaultEnabled());
  for (size_t k = 0; k < which.size(); ++k) {
    const SceneImage& im = scene.images[which[k]];
    hashes[im.camera_path] = HashFile(im.camera_path);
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
      if (!hashes.contains(t)) hashes[t] = HashFile(t);
    }
    auto lidar = io::OpenPointStreams(tiles);
    gt::ImageGt g = gt::ComputeImageGt(lidar.get(), *cams[k], a.options, a.report);
    if (tiles.empty()) g.warnings.push_back("no Lidar tile's bounds meet this image: the GT is empty");
    g.stats["lidar_tiles"] = tiles_json;
    const fs::path dir = fs::path(a.out) / im.id;
    io::WriteFloatGeoTiff((dir / "depth.tif").string(), g.dense.value);
    io::WriteFloatGeoTiff((dir / "depth_sparse.tif").string(), g.sparse.Cropped());
    io::WriteImage8((dir / "source.tif").string(), g.dense.source);
    g.stats["image"] = im.id;
    g.stats["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (a.report) {
      GtQuality q = EvaluateGtAgainstTruth(g, *cams[k], truth, im.id, scene.crs, a.options);
      g.stats["truth"] = q.ToJson();
      result.quality.emplace_back(im.id, q);
    }
    io::WriteJsonFile((dir / "visibility.json").string(), g.stats);
    json entry = {{"id", im.id}, {"depth", (dir / "depth.tif").string()},
                  {"projected", g.reproject.projected}, {"kept", g.visibility.kept},
                  {"removed_as_hidden", g.visibility.removed},
                  {"dense_pixels", g.dense.lidar_pixels + g.dense.interpolated_pixels},
                  {"seconds", g.stats["seconds"]}, {"warnings", g.warnings}, {"lidar_tiles", tiles_json},
                  {"lidar_tiles_skipped", choice.skipped.size()}};
    for (const auto& w : g.warnings) err << "dimkit gt: warning: image " << im.id << ": " << w << "\n";
    images.push_back(entry);
    bar.Advance();
    out << "gt " << im.id << ": " << g.reproject.projected << " projected, " << g.visibility.removed
        << " hidden removed, " << g.dense.lidar_pixels + g.dense.interpolated_pixels << " dense pixels\n";
  }
  bar.Done();
  summary["inputs"] = hashes;
  summary["images"] = images;
  if (a.report) {
    const json rep = QualityReportJson(result.quality);
    summary["truth_report"] = rep;
    io::WriteJsonFile((fs::path(a.out) / "report.json").string(), rep);
    const std::string md = QualityReportMarkdown(result.quality);
    io::WriteTextFile((fs::path(a.out) / "report.md").string(), md);
    out << md;
  }
  io::WriteJsonFile((fs::path(a.out) / "gt.json").string(), summary);
  return result;
}

void SetupGt(CLI::App* sub, std::ostream* out, std::ostream* err) {
  auto a = std::make_shared<GtRunArgs>();
  gt::GtOptions& o = a->options;
  sub->add_option("SCENE.json", a->scene, "scene manifest")->required();
  sub->add_option("--out", a->out, "output folder: <id>/depth.tif, depth_sparse.tif, source.tif, visibility.json; gt.json")->required();
  sub->add_option("--images", a->images, "comma-separated image ids (default: all)");
  sub->add_flag("--all-tiles", a->all_tiles,
                "read every Lidar file for every image (default: only those whose header bounds meet the image)");
  sub->add_flag("--report", a->report, "compare with the scene's exact truth (synthetic scenes): report.md, report.json");
  sub->add_option("--truth", a->truth, "truth folder (default: 'truth' beside the manifest)");
  sub->add_option("--margin", o.reproject.margin_px, "keep points this many pixels outside the image")->capture_default_str();
  sub->add_option("--drop-classes", o.reproject.drop_classes, "LAS classes removed first")->delimiter(',')->capture_default_str();
  sub->add_flag("--remove-outliers", o.reproject.remove_outliers, "PCL statistical outlier removal first");
  sub->add_option("--k", o.visibility.k, "image-plane neighbours of the visibility score")->capture_default_str();
  sub->add_option("--v-threshold", o.visibility.v_threshold, "keep when V >= this")->capture_default_str();
  sub->add_option("--max-iterations", o.visibility.max_iterations, "visibility passes")->capture_default_str();
  sub->add_option("--gap", o.visibility.gap_m, "range gap (m) that makes a point occludable")->capture_default_str();
  sub->add_option("--surround", o.visibility.surround_deg, "front points must leave no angular gap this large (degrees)")->capture_default_str();
  sub->add_option("--near-front", o.visibility.near_front_px,
                  "a point in front by more than the gap within this many pixels hides a point, surrounding or not (0 = off)")
      ->capture_default_str();
  sub->add_flag("!--no-guards", o.visibility.guards, "Biasutti's score alone (no gap / surround guards)");
  sub->add_flag("!--no-walls", o.visibility.walls, "no 2.5-D wall test (points behind unsampled facades stay)");
  sub->add_option("--wall-min-height", o.visibility.wall_min_height_m, "height drop (m) that makes a roof edge stand on a wall")->capture_default_str();
  sub->add_option("--max-edge", o.densify.max_edge_px, "longest triangle edge, px (0 = 3 x mean point spacing)")->capture_default_str();
  sub->add_option("--rim", o.densify.rim_spacings, "long triangles and slivers fill pixels this many point spacings from a vertex (0 = none)")->capture_default_str();
  sub->add_option("--edge-fill", o.densify.edge_fill_spacings,
                  "triangles across a discontinuity fill pixels this many point spacings from a vertex, with its value (0 = none)")
      ->capture_default_str();
  sub->footer("Examples:\n"
              "  dimkit gt scene/scene.json --out gt\n"
              "  dimkit gt scene/truth/scene.json --out gt-true --report   # quality against exact truth");
  sub->callback([a, out, err] { RunGt(*a, *out, *err); });
}

}  // namespace dimkit::apps
