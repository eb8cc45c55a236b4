#include "pipelines/dsm.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/map_grid.h"
#include "core/progress.h"
#include "eval/dsm.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/dsm_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kConvention =
    "north-up grid; geotransform origin = outer corner of the top-left cell; a point belongs to the cell "
    "containing it (x in [x0 + i r, x0 + (i + 1) r), y in (y0 - (j + 1) r, y0 - j r]); a value stands for "
    "its cell's centre";

struct LiftedMap {
  std::string path, scene, ref, camera_model;
  size_t points = 0;
};

// The bounds of interleaved xyz (NaN skipped) grown into *b (min x, min y, max x, max y).
void GrowBounds(const std::vector<double>& xyz, std::array<double, 4>* b) {
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    if (!std::isfinite(xyz[i]) || !std::isfinite(xyz[i + 1]) || !std::isfinite(xyz[i + 2])) continue;
    (*b)[0] = std::min((*b)[0], xyz[i]), (*b)[1] = std::min((*b)[1], xyz[i + 1]);
    (*b)[2] = std::max((*b)[2], xyz[i]), (*b)[3] = std::max((*b)[3], xyz[i + 1]);
  }
}

json GridJson(const MapGrid& g) {
  return {{"x0", g.x0}, {"y0", g.y0}, {"resolution", g.resolution}, {"width", g.width}, {"height", g.height},
          {"crs", io::CrsName(g.crs_wkt)}, {"convention", kConvention}};
}

}  // namespace

void DsmOptions::Check() const {
  const bool with_lidar = !lidar.empty();
  DIMKIT_REQUIRE(with_lidar || !maps.empty(), "dsm: give depth / height maps, or --lidar FILE...");
  DIMKIT_REQUIRE(!(with_lidar && !maps.empty()), "dsm: give either maps or --lidar, not both (make two DSMs and ",
                 "compare them with dimkit eval --dsm)");
  DIMKIT_REQUIRE(like.empty() || (!resolution && bounds.empty() && crs.empty()),
                 "--like gives the whole grid: it takes no --resolution, --bounds or --crs");
  DIMKIT_REQUIRE(!like.empty() || resolution, "--resolution: required (or --like FILE to copy a grid)");
  DIMKIT_REQUIRE(fill >= 0, "--fill: expected 0 or more cells, got ", fill);
  DIMKIT_REQUIRE(ref.empty() || maps.size() == 1, "--ref names the image of one map; ", maps.size(),
                 " were given (let each map's sidecar name its image)");
  if (!statistic.empty()) eval::ParseCellStatistic(statistic, "--statistic");
  eval::PointFilter::ParseReturn(returns, "--returns");
  DIMKIT_REQUIRE(with_lidar || (classes.empty() && returns == "any" && !keep_noise),
                 "--class, --returns and --keep-noise select Lidar returns: they need --lidar");
}

json DsmOptions::ToJson() const {
  json j = {{"maps", maps}, {"lidar", lidar}, {"out", out}, {"count", count_out}, {"spread", spread_out},
            {"like", like}, {"crs", crs}, {"lidar_crs", lidar_crs}, {"scene", scene}, {"ref", ref},
            {"bounds", bounds}, {"statistic", statistic}, {"classes", classes}, {"returns", returns},
            {"keep_noise", keep_noise}, {"fill", fill}};
  j["resolution"] = resolution ? json(*resolution) : json(nullptr);
  return j;
}

std::string DsmResult::Brief() const {
  std::ostringstream s;
  s << "dsm " << out << ": " << width << " x " << height << " cells of " << resolution << " (" << crs << "), "
    << valid << " valid (" << filled << " filled), " << inside << " points in the grid of " << seen << ", "
    << statistic << " per cell, " << seconds << " s\n";
  return s.str();
}

DsmResult RunDsm(const DsmOptions& a, const Log& /*log*/) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool lidar = !a.lidar.empty();
  a.Check();
  const eval::CellStatistic statistic = a.statistic.empty()
                                            ? (lidar ? eval::CellStatistic::kMax : eval::CellStatistic::kMedian)
                                            : eval::ParseCellStatistic(a.statistic, "--statistic");
  eval::PointFilter filter;
  filter.classes = a.classes;
  filter.returns = eval::PointFilter::ParseReturn(a.returns, "--returns");
  filter.drop_noise = !a.keep_noise;

  // Inputs.
  std::vector<std::string> clouds;
  for (const std::string& p : a.lidar) {
    DIMKIT_REQUIRE(fs::exists(p), p, ": no such file or folder (--lidar)");
    if (fs::is_directory(p)) {
      const auto in = io::CloudFilesIn(p);
      DIMKIT_REQUIRE(!in.empty(), p, ": no point cloud file in this folder (--lidar)");
      clouds.insert(clouds.end(), in.begin(), in.end());
    } else {
      clouds.push_back(p);
    }
  }
  // Each map's scene and image (from its sidecar unless --scene / --ref), read before any work:
  // they, the sidecars and every file of those scenes are inputs no output may replace.
  std::vector<LiftedMap> lifted;
  std::vector<Scene> scenes;  // of each map, read once
  NamedPaths inputs;
  for (const std::string& p : a.maps) {
    DIMKIT_REQUIRE(fs::exists(p), p, ": no such file (map)");
    const std::string side = io::SidecarPath(p);
    LiftedMap m{p, a.scene, a.ref, "", 0};
    inputs.emplace_back("map", p);
    if (fs::exists(side)) inputs.emplace_back("the sidecar of map " + p, side);
    if (fs::exists(side) && (m.scene.empty() || m.ref.empty())) {
      const io::MapSidecar s = io::ReadMapSidecar(side);
      DIMKIT_REQUIRE(!s.tile, side, ": a tile of match --tile: join the tiles with dimkit mosaic first");
      if (m.scene.empty()) {
        DIMKIT_REQUIRE(!s.scene.empty(), side, ": field 'scene': expected the scene manifest's path (or pass --scene)");
        m.scene = s.scene;
      }
      if (m.ref.empty()) {
        DIMKIT_REQUIRE(!s.reference.empty(), side, ": field 'reference': expected the image id (or pass --ref)");
        m.ref = s.reference;
      }
    }
    DIMKIT_REQUIRE(!m.scene.empty() && !m.ref.empty(), p, ": no sidecar ", side,
                   " names its scene and image: pass --scene SCENE.json --ref ID");
    scenes.push_back(io::ReadScene(m.scene));
    for (const auto& [role, path] : SceneInputs(scenes.back(), m.scene))
      inputs.emplace_back(role + " (the scene of map " + p + ")", path);
    lifted.push_back(m);
  }
  for (const auto& p : clouds) inputs.emplace_back("--lidar", p);
  inputs.emplace_back("--like", a.like);
  inputs.emplace_back("--scene", a.scene);
  CheckOutputPaths(inputs, {{"--out", a.out}, {"the sidecar of --out", io::SidecarPath(a.out)},
                            {"--count", a.count_out}, {"--spread", a.spread_out}});

  // The maps, lifted to world points of their scene's CRS.
  std::vector<double> xyz;
  std::string world_wkt;  // the CRS the points are in
  bool world_known = false;
  for (size_t n = 0; n < lifted.size(); ++n) {
    LiftedMap& m = lifted[n];
    const std::string& p = m.path;
    const Scene& scene = scenes[n];
    const int k = scene.FindImage(m.ref);
    DIMKIT_REQUIRE(k >= 0, m.scene, ": no image '", m.ref, "' (the image of ", p, ")");
    const std::string wkt = io::CrsWkt(scene.crs, m.scene + ": crs");
    if (world_known) {
      DIMKIT_REQUIRE(io::SameCrs(wkt, world_wkt), p, ": its scene ", m.scene, " is in ", io::CrsName(wkt),
                     ", the maps before it in ", io::CrsName(world_wkt), ": make one DSM per CRS");
    }
    world_wkt = wkt;
    world_known = true;
    const auto camera = io::ReadCamera(scene.images[k].camera_path, scene.crs, scene.images[k].image_path);
    m.camera_model = camera->Model();
    const RasterF values = io::ReadFloatRaster(p);
    if (!camera->ValueIsHeight()) {
      // A pinhole map holds distances in front of the camera: a value <= 0 would put a point
      // behind it, above the camera in an aerial block (a disparity or height map given?).
      int64_t bad = 0;
      for (float v : values.Vector()) bad += IsValid(v) && v <= 0;
      DIMKIT_REQUIRE(bad == 0, p, ": ", bad, " pixels hold a depth <= 0, but the depth of a pinhole map is a "
                     "distance in front of the camera (is this a disparity or a height map?)");
    }
    DIMKIT_REQUIRE(values.Width() == camera->Width() && values.Height() == camera->Height(), p, " is ",
                   values.Width(), " x ", values.Height(), " but image ", m.ref, " of ", m.scene, " is ",
                   camera->Width(), " x ", camera->Height(), " (a tile? join tiles with dimkit mosaic first)");
    m.points = eval::LiftDepthMap(*camera, values, &xyz);
  }

  // The grid.
  MapGrid grid;
  std::string lidar_wkt;
  if (!a.like.empty()) {
    const io::RasterInfo info = io::ReadRasterInfo(a.like);
    DIMKIT_REQUIRE(info.geo.has_value(), a.like, ": no georeferencing to take the grid from (--like)");
    grid = MapGrid::FromGeo(*info.geo, info.width, info.height, a.like + " (--like)");
  } else {
    grid.crs_wkt = !a.crs.empty() ? io::CrsWkt(a.crs, "--crs") : world_known ? world_wkt
                                                               : io::CrsWkt(a.lidar_crs, "--lidar-crs");
  }
  DIMKIT_REQUIRE(!io::CrsIsGeocentric(grid.crs_wkt), "the grid's CRS ", io::CrsName(grid.crs_wkt),
                 " is geocentric: a DSM needs a map grid with heights (give --crs, e.g. the UTM zone)");
  if (lidar) lidar_wkt = a.lidar_crs.empty() ? grid.crs_wkt : io::CrsWkt(a.lidar_crs, "--lidar-crs");
  const std::unique_ptr<PointTransform> to_grid =
      io::MakePointTransform(lidar ? lidar_wkt : world_wkt, grid.crs_wkt, lidar ? "--lidar-crs to the grid" : "the maps' scene CRS to the grid");
  if (to_grid && !xyz.empty()) to_grid->Transform(xyz.size() / 3, xyz.data());

  // Lidar tiles by header bounds; those without bounds are always read.
  std::vector<std::string> used;
  std::vector<std::array<double, 6>> boxes;
  std::vector<int64_t> counts;  // header point counts, -1 when unknown
  for (const std::string& c : clouds) {
    const io::CloudHeader h = io::ReadCloudHeader(c);
    boxes.push_back(h.bounds ? *h.bounds : std::array<double, 6>{1, 1, 1, 0, 0, 0});
    counts.push_back(h.points);
  }
  auto box_in_grid_crs = [&](std::array<double, 6> b) {
    if (!to_grid || b[0] > b[3]) return b;
    double c[12] = {b[0], b[1], b[2], b[3], b[1], b[2], b[0], b[4], b[2], b[3], b[4], b[2]};
    to_grid->Transform(4, c);
    std::array<double, 6> o{c[0], c[1], b[2], c[0], c[1], b[5]};
    for (int k = 1; k < 4; ++k) {
      o[0] = std::min(o[0], c[3 * k]), o[1] = std::min(o[1], c[3 * k + 1]);
      o[3] = std::max(o[3], c[3 * k]), o[4] = std::max(o[4], c[3 * k + 1]);
    }
    return o;
  };
  if (a.like.empty()) {
    std::array<double, 4> b{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    if (!a.bounds.empty()) {
      b = {a.bounds[0], a.bounds[1], a.bounds[2], a.bounds[3]};
    } else if (lidar) {
      for (size_t k = 0; k < clouds.size(); ++k) {
        DIMKIT_REQUIRE(boxes[k][0] <= boxes[k][3], clouds[k],
                       ": no bounds in its header (PLY, PCD, XYZ): give the grid with --bounds or --like");
        const auto g = box_in_grid_crs(boxes[k]);
        b = {std::min(b[0], g[0]), std::min(b[1], g[1]), std::max(b[2], g[3]), std::max(b[3], g[4])};
      }
    } else {
      GrowBounds(xyz, &b);
      DIMKIT_REQUIRE(b[0] <= b[2], "the maps hold no valid value: no DSM to make");
    }
    DIMKIT_REQUIRE(std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(b[2]) && std::isfinite(b[3]),
                   "the data's bounds do not transform from ", io::CrsName(lidar ? lidar_wkt : world_wkt), " to ",
                   io::CrsName(grid.crs_wkt), " (coordinates outside that CRS's domain: wrong --lidar-crs or --crs?)");
    if (!a.bounds.empty()) {
      grid = MapGrid::FromBounds(b[0], b[1], b[2], b[3], *a.resolution, grid.crs_wkt);  // the box asked for
    } else {
      // The data's own extent: every point must have its cell, on the east and south edges too.
      grid = MapGrid::Containing(b[0], b[1], b[2], b[3], *a.resolution, grid.crs_wkt);
    }
  }

  eval::DsmRasterizer raster(grid, statistic);
  uint64_t lidar_read = 0, lidar_kept = 0;
  json tiles_json = json::array();
  if (lidar) {
    int64_t expected = 0;  // points of the tiles read, for the progress bar; -1 when unknown
    for (size_t k = 0; k < clouds.size(); ++k) {
      const auto g = box_in_grid_crs(boxes[k]);
      const bool unknown = boxes[k][0] > boxes[k][3];
      const bool meets = unknown || (g[0] <= grid.MaxX() && g[3] >= grid.MinX() && g[1] <= grid.MaxY() &&
                                     g[4] >= grid.MinY());
      tiles_json.push_back({{"path", fs::absolute(clouds[k]).string()}, {"used", meets},
                            {"bounds_known", !unknown}});
      if (!meets) continue;
      used.push_back(clouds[k]);
      expected = counts[k] >= 0 && expected >= 0 ? expected + counts[k] : -1;
    }
    DIMKIT_REQUIRE(!used.empty(), "no Lidar tile meets the grid [", grid.MinX(), ", ", grid.MaxX(), "] x [",
                   grid.MinY(), ", ", grid.MaxY(), "] (", io::CrsName(grid.crs_wkt), "): wrong --bounds or --lidar-crs?");
    Progress progress("dsm: Lidar points", expected, Progress::DefaultEnabled());
    const auto stream = io::OpenPointStreams(used);
    PointChunk chunk;
    std::vector<double> buf;
    while (stream->Next(1 << 20, &chunk)) {
      lidar_read += chunk.Size();
      progress.Advance(static_cast<int64_t>(chunk.Size()));
      lidar_kept += eval::FilterChunk(filter, &chunk);
      if (to_grid) {
        buf.resize(3 * chunk.Size());
        for (size_t i = 0; i < chunk.Size(); ++i) buf[3 * i] = chunk.x[i], buf[3 * i + 1] = chunk.y[i], buf[3 * i + 2] = chunk.z[i];
        to_grid->Transform(chunk.Size(), buf.data());
        raster.AddInterleaved(buf.data(), chunk.Size());
      } else {
        raster.Add(chunk);
      }
    }
    progress.Done();
  } else {
    raster.AddInterleaved(xyz.data(), xyz.size() / 3);
    std::vector<double>().swap(xyz);
  }
  const uint64_t inside = raster.PointsInside(), seen = raster.PointsSeen();
  DIMKIT_REQUIRE(inside > 0, "no point falls in the grid [", grid.MinX(), ", ", grid.MaxX(), "] x [", grid.MinY(),
                 ", ", grid.MaxY(), "] (", io::CrsName(grid.crs_wkt), ") of ", seen,
                 " points: the grid does not overlap the data");
  eval::DsmRasters r = raster.Finish();
  const int64_t filled = eval::FillSmallHoles(&r.height, a.fill);
  int64_t valid = 0;
  for (float v : r.height.Vector()) valid += IsValid(v);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  json j = io::SidecarHeader("dsm");
  j["grid"] = GridJson(grid);
  j["statistic"] = eval::CellStatisticName(statistic);
  j["spread"] = "population standard deviation of the contributions of each cell";
  j["fill"] = {{"max_gap_cells", a.fill}, {"cells_filled", filled},
               {"method", "holes enclosed by data within max_gap x max_gap cells: linear between the nearest valid "
                          "cells along the row, column and diagonals, lines weighted by 1 / span^2; count stays 0 "
                          "there"}};
  j["cells"] = {{"total", grid.Cells()}, {"valid", valid}};
  j["points"] = {{"seen", seen}, {"inside_grid", inside}};
  if (to_grid) j["transformation"] = to_grid->Describe();
  if (lidar) {
    j["source"] = "lidar";
    j["lidar"] = {{"tiles", tiles_json}, {"points_read", lidar_read}, {"points_kept", lidar_kept},
                  {"crs", io::CrsName(lidar_wkt)}, {"classes", a.classes}, {"returns", a.returns},
                  {"noise_dropped", filter.classes.empty() && filter.drop_noise}};
    j["heights"] = "as the Lidar stores them";
  } else {
    j["source"] = "maps";
    json maps = json::array();
    bool all_rpc = true;
    for (const auto& m : lifted) {
      maps.push_back({{"path", fs::absolute(m.path).string()}, {"scene", m.scene}, {"reference", m.ref},
                      {"camera", m.camera_model}, {"points", m.points}});
      all_rpc = all_rpc && m.camera_model == "rpc";
    }
    j["maps"] = maps;
    j["heights"] = all_rpc ? "ellipsoidal (WGS84), as RPC heights are" : "the scene's world Z";
  }
  j["seconds"] = seconds;

  io::OutputSet files;
  io::WriteFloatGeoTiff(files.File(a.out), r.height);
  if (!a.count_out.empty()) io::WriteFloatGeoTiff(files.File(a.count_out), r.count);
  if (!a.spread_out.empty()) io::WriteFloatGeoTiff(files.File(a.spread_out), r.spread);
  const std::string sidecar = io::SidecarPath(a.out);
  io::WriteSidecar(files.File(sidecar), j);
  files.Commit();

  DsmResult res;
  res.out = a.out;
  res.sidecar = sidecar;
  res.width = grid.width, res.height = grid.height;
  res.resolution = grid.resolution;
  res.crs = io::CrsName(grid.crs_wkt);
  res.statistic = eval::CellStatisticName(statistic);
  res.valid = valid, res.filled = filled, res.inside = inside, res.seen = seen;
  res.seconds = seconds;
  res.sidecar_json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
