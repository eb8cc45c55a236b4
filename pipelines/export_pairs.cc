#include "pipelines/export_pairs.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "pipelines/log.h"
#include "gt/pipeline.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

void ExportPairsOptions::Check() const {
  DIMKIT_REQUIRE(!scene.empty() && !out.empty(), "export-pairs: SCENE and --out are required");
  options.Check();
  radiometry.Check();
}

json ExportPairsOptions::ToJson() const {
  return {{"scene", scene}, {"out", out}, {"gt", gt_dir}, {"images", images}, {"layout", options.layout},
          {"tile", options.tile}, {"tile_overlap", options.tile_overlap}, {"min_valid", options.min_valid}};
}

std::string ExportPairsResult::Brief() const {
  return StrCat("export-pairs: ", pairs, " pairs, ", tiles, " tiles (", tiles_skipped, " skipped below ", min_valid,
                " known), ", Fixed(seconds, 1), " s -> ", out, "/index.csv\n");
}

namespace {

// GT_DIR/<id>/depth.tif (what `dimkit gt` writes) or GT_DIR/<id>.tif (a truth folder).
std::string FindGtDepth(const std::string& dir, const std::string& id) {
  for (const fs::path& p : {fs::path(dir) / id / "depth.tif", fs::path(dir) / (id + ".tif"),
                            fs::path(dir) / (id + ".pfm")})
    if (fs::exists(p)) return p.string();
  throw InputError(StrCat("--gt ", dir, ": no GT depth for image '", id, "' (expected ", id, "/depth.tif as dimkit gt "
                          "writes, or ", id, ".tif)"));
}

}  // namespace

ExportPairsResult RunExportPairs(const ExportPairsOptions& a, const Log& log) {
  const auto t0 = std::chrono::steady_clock::now();
  a.Check();
  const Scene scene = io::ReadScene(a.scene);
  CheckOutputPaths(SceneInputs(scene, a.scene), {{"--out", (fs::path(a.out) / "export.json").string()}});
  std::vector<int> which;
  if (a.images.empty()) {
    for (size_t i = 0; i < scene.images.size(); ++i) which.push_back(int(i));
  } else {
    for (const std::string& id : a.images) {
      const int i = scene.FindImage(id);
      DIMKIT_REQUIRE(i >= 0, "--images: '", id, "' is not an image of ", a.scene);
      which.push_back(i);
    }
  }
  DIMKIT_REQUIRE(which.size() >= 2, a.scene, ": a pair needs two images, ", which.size(), " given");
  // Inputs checked before any work: cameras, image sizes, GT files or the Lidar.
  std::vector<std::unique_ptr<Camera>> cams;
  std::vector<std::string> gt_files;
  for (int i : which) {
    const SceneImage& im = scene.images[i];
    cams.push_back(io::ReadImageCamera(im, scene.crs));
    if (!a.gt_dir.empty()) gt_files.push_back(FindGtDepth(a.gt_dir, im.id));
  }
  if (a.gt_dir.empty()) {
    DIMKIT_REQUIRE(!scene.lidar.empty(), a.scene, ": no --gt given and the scene lists no 'lidar' to make GT from");
    for (const auto& l : scene.lidar) DIMKIT_REQUIRE(fs::exists(l), l, ": no such file (listed in ", a.scene, ")");
    io::OpenPointStreams(scene.lidar);  // every header validated
  }
  // Before any work: an existing --out that is not an earlier export is refused here.
  io::StagedFolder stage(a.out, "export.json");
  const fs::path root(stage.Path());
  io::GreyImages grey(a.radiometry);
  std::vector<Image8> images;
  std::vector<DepthMap> depths;
  std::vector<gt::PairView> views;
  {
    Progress bar(a.gt_dir.empty() ? "gt" : "read", int64_t(which.size()), Progress::DefaultEnabled());
    for (size_t k = 0; k < which.size(); ++k) {
      const SceneImage& im = scene.images[which[k]];
      images.push_back(grey.Read8(im.image_path, im.id));
      if (!a.gt_dir.empty()) {
        depths.push_back(io::ReadFloatRaster(gt_files[k]));
        DIMKIT_REQUIRE(depths.back().Width() == cams[k]->Width() && depths.back().Height() == cams[k]->Height(),
                       gt_files[k], ": GT is ", depths.back().Width(), "x", depths.back().Height(), " but the camera of ",
                       im.id, " is ", cams[k]->Width(), "x", cams[k]->Height());
      } else {
        auto lidar = io::OpenPointStreams(scene.lidar);
        depths.push_back(gt::ComputeImageGt(lidar.get(), *cams[k], gt::GtOptions()).dense.value);
      }
      bar.Advance();
    }
    bar.Done();
  }
  for (size_t k = 0; k < which.size(); ++k)
    views.push_back({scene.images[which[k]].id, cams[k].get(), &images[k], &depths[k]});

  const std::vector<gt::PairCandidate> candidates = gt::ChoosePairs(views, a.options);
  json cand_json = json::array();
  int chosen = 0;
  std::string reasons;
  for (const gt::PairCandidate& c : candidates) {
    cand_json.push_back(c.ToJson(views));
    chosen += c.chosen;
    if (!c.chosen && reasons.size() < 400) reasons += StrCat("; ", views[c.first].id, "-", views[c.second].id, ": ", c.reason);
  }
  DIMKIT_REQUIRE(chosen > 0, a.scene, ": no pair qualifies", reasons);

  std::ostringstream index;
  index << "pair,tile,left,right,x,y,width,height,min_disparity,max_disparity,valid_share,occluded_share\n";
  json pairs_json = json::array();
  int64_t tiles_written = 0, tiles_skipped = 0;
  Progress bar("pairs", chosen, Progress::DefaultEnabled());
  for (const gt::PairCandidate& c : candidates) {
    if (!c.chosen) continue;
    const gt::TrainingPair p = gt::MakeTrainingPair(views[c.first], views[c.second], a.options);
    const std::string name = p.left_id + "-" + p.right_id;
    const std::vector<gt::TileBox> boxes = gt::MakeTiles(p.left.Width(), p.left.Height(), a.options.tile, a.options.tile_overlap);
    int written = 0;
    for (size_t k = 0; k < boxes.size(); ++k) {
      const gt::TileStats st = gt::ComputeTileStats(p, boxes[k]);
      if (st.valid_share < a.options.min_valid) {
        ++tiles_skipped;
        continue;
      }
      std::ostringstream tname;
      tname << "t" << std::setw(3) << std::setfill('0') << k;
      const fs::path dir = root / name / tname.str();
      const gt::TrainingPair t = gt::CropTile(p, boxes[k]);
      io::WriteImage8((dir / "left.tif").string(), t.left);
      io::WriteImage8((dir / "right.tif").string(), t.right);
      io::WriteFloatGeoTiff((dir / "disparity.tif").string(), t.disparity);
      io::WriteImage8((dir / "occlusion.tif").string(), t.occlusion);
      if (a.options.layout == "kitti") {
        // uint16, d * 256, 0 = unknown (KITTI's convention; disparities below 1/256 px read as unknown).
        Image16 k16(t.disparity.Width(), t.disparity.Height());
        for (size_t i = 0; i < k16.Size(); ++i) {
          const float d = t.disparity.Data()[i];
          k16.Data()[i] = std::isfinite(d) && d > 0 ? uint16_t(std::min(65535.0, std::round(d * 256.0))) : 0;
        }
        io::WriteImage16((dir / "disparity.png").string(), k16);
        io::WriteImage8((dir / "left.png").string(), t.left);
        io::WriteImage8((dir / "right.png").string(), t.right);
      }
      json meta = t.meta;
      meta["tile_stats"] = {{"min_disparity", st.min_disparity}, {"max_disparity", st.max_disparity},
                            {"valid_share", st.valid_share}, {"occluded_share", st.occluded_share}};
      io::WriteJsonFile((dir / "pair.json").string(), meta);
      index << name << "," << tname.str() << "," << p.left_id << "," << p.right_id << "," << boxes[k].x << ","
            << boxes[k].y << "," << boxes[k].w << "," << boxes[k].h << "," << Fixed(st.min_disparity, 3) << ","
            << Fixed(st.max_disparity, 3) << "," << Fixed(st.valid_share, 4) << "," << Fixed(st.occluded_share, 4) << "\n";
      ++written;
      ++tiles_written;
    }
    const gt::TileStats whole = gt::ComputeTileStats(p, {0, 0, p.left.Width(), p.left.Height()});
    pairs_json.push_back({{"pair", name}, {"left", p.left_id}, {"right", p.right_id}, {"overlap", c.overlap},
                          {"base_to_height", c.base_to_height}, {"width", p.left.Width()}, {"height", p.left.Height()},
                          {"tiles", written}, {"focal", p.meta["focal"]}, {"baseline", p.meta["baseline"]},
                          {"min_disparity", whole.min_disparity}, {"max_disparity", whole.max_disparity},
                          {"valid_share", whole.valid_share}, {"occluded_share", whole.occluded_share}});
    bar.Advance();
    log.Out() << "pair " << name << ": " << p.left.Width() << "x" << p.left.Height() << ", disparities "
        << Fixed(whole.min_disparity, 1) << "-" << Fixed(whole.max_disparity, 1) << " px, "
        << Fixed(100 * whole.valid_share, 1) << " % known, " << Fixed(100 * whole.occluded_share, 1)
        << " % occluded, " << written << " tiles\n";
  }
  bar.Done();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json summary = io::SidecarHeader("export-pairs");
  summary.update({{"scene", fs::absolute(a.scene).string()},
                  {"gt", a.gt_dir.empty() ? json("computed from the scene's Lidar (dimkit gt defaults)")
                                          : json(fs::absolute(a.gt_dir).string())},
                  {"layout", a.options.layout},
                  {"options", {{"min_overlap", a.options.min_overlap},
                               {"bh", {a.options.min_base_to_height, a.options.max_base_to_height}},
                               {"max_pairs", a.options.max_pairs}, {"alpha", a.options.alpha},
                               {"resample", gt::ToString(a.options.resample)}, {"discontinuity", a.options.discontinuity},
                               {"occlusion_px", a.options.occlusion_px}, {"tile", a.options.tile},
                               {"tile_overlap", a.options.tile_overlap}, {"min_valid", a.options.min_valid}}},
                  {"candidates", cand_json}, {"pairs", pairs_json}, {"tiles", tiles_written},
                  {"tiles_skipped_low_valid", tiles_skipped}, {"radiometry", grey.Json()}, {"seconds", seconds},
                  {"inputs", {{"scene", io::HashFile(a.scene)}}}});
  io::WriteSidecar((root / "export.json").string(), summary);
  io::WriteTextFile((root / "index.csv").string(), index.str());
  stage.Commit();
  ExportPairsResult res;
  res.out = a.out;
  res.pairs = chosen;
  res.tiles = tiles_written;
  res.tiles_skipped = tiles_skipped;
  res.min_valid = a.options.min_valid;
  res.seconds = seconds;
  res.summary_json = std::move(summary);
  return res;
}

}  // namespace dimkit::pipelines
