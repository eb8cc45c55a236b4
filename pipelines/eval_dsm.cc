// eval --dsm: two DSMs compared on one map grid (docs/dsm.md). The recipe: the grid chosen
// (the reference's unless it is in degrees and the prediction's is metric), each raster read
// clean, the other brought onto the grid (dimkit's bilinear within a CRS, GDAL across CRSs),
// heights brought to one datum, Nuth & Kaab, then metrics overall and by slope class.
#include <chrono>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/map_grid.h"
#include "eval/dsm.h"
#include "eval/dsm_coregistration.h"
#include "eval/resample.h"
#include "eval/visualize.h"
#include "io/atomic_file.h"
#include "io/dsm_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/eval.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Reads a whole raster with the options' scale and zero-invalid applied.
RasterF ReadClean(const std::string& path, double scale, bool zero_invalid) {
  RasterF r = io::ReadFloatRaster(path);
  eval::CleanRaster(&r, scale, zero_invalid);
  return r;
}

enum class Datum { kSame, kEllipsoid, kGeoid };
Datum ParseDatum(const std::string& s, const char* flag) {
  if (s == "same") return Datum::kSame;
  if (s == "ellipsoid") return Datum::kEllipsoid;
  if (s == "geoid") return Datum::kGeoid;
  throw InputError(std::string(flag) + ": expected ellipsoid, geoid or same, got '" + s + "'");
}
const char* DatumName(Datum d) {
  return d == Datum::kEllipsoid ? "ellipsoidal (WGS84)" : d == Datum::kGeoid ? "above the geoid" : "as stored";
}

// dimkit eval --dsm: docs/dsm.md.
}  // namespace

EvalResult RunEvalDsm(const EvalOptions& a, const Log& /*log*/) {
  a.Check();
  eval::EvalOptions o = a.options;
  const json tags = ParseTags(a.tags);
  for (const std::string* p : {&a.pred, &a.gt})
    DIMKIT_REQUIRE(fs::exists(*p), *p, ": no such file");
  CheckOutputPaths({{"--pred", a.pred}, {"--gt", a.gt}, {"--geoid", a.geoid}},
                   {{"--json", a.json_out}, {"--error-map", a.error_map}, {"--histogram", a.histogram_csv},
                    {"--hillshade", a.hillshade}, {"--diff", a.diff_out}});
  const Datum pred_datum = ParseDatum(a.pred_heights, "--pred-heights"),
              gt_datum = ParseDatum(a.gt_heights, "--gt-heights");
  const bool convert = pred_datum != Datum::kSame && gt_datum != Datum::kSame && pred_datum != gt_datum;
  DIMKIT_REQUIRE((pred_datum == Datum::kSame) == (gt_datum == Datum::kSame), "--pred-heights ", a.pred_heights,
                 " and --gt-heights ", a.gt_heights, ": give both datums, or neither");
  DIMKIT_REQUIRE(!convert || !a.geoid.empty(), "--pred-heights ", a.pred_heights, " and --gt-heights ", a.gt_heights,
                 " differ: --geoid FILE (e.g. egm96_15.gtx) is needed to convert");
  DIMKIT_REQUIRE(convert || a.geoid.empty(), "--geoid is used only when --pred-heights and --gt-heights differ");

  const io::RasterInfo pi = io::ReadRasterInfo(a.pred), gi = io::ReadRasterInfo(a.gt);
  for (const auto* f : {&pi, &gi}) {
    const std::string& path = f == &pi ? a.pred : a.gt;
    DIMKIT_REQUIRE(f->geo.has_value(), path,
                   ": no georeferencing: a DSM needs a geotransform and a CRS (--dsm compares map grids)");
  }
  // The grid of the comparison: the reference's, unless it is in degrees (SRTM tiles) and the
  // prediction's is metric, or --grid says otherwise. Slopes and shifts need metric cells.
  DIMKIT_REQUIRE(a.grid == "auto" || a.grid == "gt" || a.grid == "pred", "--grid: expected auto, gt or pred, got '",
                 a.grid, "'");
  const bool gt_degrees = io::CrsIsGeographic(gi.geo->crs_wkt), pred_degrees = io::CrsIsGeographic(pi.geo->crs_wkt);
  const bool on_gt = a.grid == "gt" || (a.grid == "auto" && !(gt_degrees && !pred_degrees));
  DIMKIT_REQUIRE(!(gt_degrees && pred_degrees), a.pred, " and ", a.gt, " are both on grids in degrees (",
                 io::CrsName(pi.geo->crs_wkt), ", ", io::CrsName(gi.geo->crs_wkt),
                 "): slopes and shifts need metric cells; warp one to a projected CRS first "
                 "(e.g. gdalwarp -t_srs EPSG:326zz -tr 30 30)");
  DIMKIT_REQUIRE(!(on_gt ? gt_degrees : pred_degrees), on_gt ? a.gt : a.pred,
                 ": its grid is in degrees (", io::CrsName(on_gt ? gi.geo->crs_wkt : pi.geo->crs_wkt),
                 "); compare on a metric grid: --grid ", on_gt ? "pred" : "gt", ", or warp it to a projected CRS first");
  const MapGrid grid = on_gt ? MapGrid::FromGeo(*gi.geo, gi.width, gi.height, a.gt + " (--gt)")
                             : MapGrid::FromGeo(*pi.geo, pi.width, pi.height, a.pred + " (--pred)");
  if (o.gsd == 0) o.gsd = grid.resolution;
  o.Check();
  a.nuth_kaab.Check();
  const bool same_crs = io::SameCrs(pi.geo->crs_wkt, gi.geo->crs_wkt);
  DIMKIT_REQUIRE(same_crs || (!pi.geo->crs_wkt.empty() && !gi.geo->crs_wkt.empty()), a.pred, " and ", a.gt,
                 ": one has a CRS and the other not; both DSMs need one");
  const std::string other_name = on_gt ? "the prediction" : "the reference";
  // Within one CRS, grids that share no area do not overlap (checked before any resampling).
  auto check_overlap = [&](const std::string& path, const io::RasterInfo& info) {
    const MapGrid own = MapGrid::FromGeo(*info.geo, info.width, info.height, path);
    DIMKIT_REQUIRE(GridsOverlap(own, grid), a.pred, " and ", a.gt, " do not overlap ([", own.MinX(), ", ", own.MaxX(),
                   "] x [", own.MinY(), ", ", own.MaxY(), "] against [", grid.MinX(), ", ", grid.MaxX(), "] x [",
                   grid.MinY(), ", ", grid.MaxY(), "], ", io::CrsName(grid.crs_wkt), ")");
  };
  // The raster not on the grid, brought onto it once: GDAL across CRSs, dimkit's bilinear within one.
  auto onto_grid = [&](const std::string& path, const io::RasterInfo& info, double scale, std::string* how) {
    RasterF r;
    if (same_crs) {
      check_overlap(path, info);
      r = eval::ResampleBilinear(ReadClean(path, scale, o.zero_invalid), info.geo->transform, grid.Geo().transform,
                                 grid.width, grid.height);
      *how = "bilinear, nodata-aware (dimkit), " + other_name + " onto the grid";
    } else {
      r = io::WarpToGrid(path, grid);
      eval::CleanRaster(&r, scale, o.zero_invalid);
      *how = "GDAL warp, bilinear, " + other_name + " from " + io::CrsName(info.geo->crs_wkt) + " onto the grid in " +
             io::CrsName(grid.crs_wkt) + " (PROJ, no ballpark)";
    }
    int64_t n = 0;
    for (float v : r.Vector()) n += IsValid(v);
    DIMKIT_REQUIRE(n > 0, a.pred, " (", io::CrsName(pi.geo->crs_wkt), ") and ", a.gt, " (", io::CrsName(gi.geo->crs_wkt),
                   ") do not overlap: no cell of the grid has a value of both");
    return r;
  };
  std::string resampling;
  RasterF ref, source;  // source: the prediction, sampled with shifts from its own grid
  std::array<double, 6> source_t{};
  if (on_gt) {
    ref = ReadClean(a.gt, o.gt_scale, o.zero_invalid);
    if (same_crs) {
      // Read on its own grid: each shift of the co-registration resamples it once from there.
      check_overlap(a.pred, pi);
      source = ReadClean(a.pred, o.pred_scale, o.zero_invalid);
      source_t = pi.geo->transform;
      resampling = "bilinear, nodata-aware (dimkit), the prediction onto the grid";
    } else {
      source = onto_grid(a.pred, pi, o.pred_scale, &resampling);
      source_t = grid.Geo().transform;
    }
  } else {
    ref = onto_grid(a.gt, gi, o.gt_scale, &resampling);
    source = ReadClean(a.pred, o.pred_scale, o.zero_invalid);
    source_t = pi.geo->transform;
  }
  resampling += "; the shifts of the co-registration resample the prediction bilinearly (dimkit)";
  // The datum conversion as an offset added to every sample: -N (h - N = H) or +N (H + N = h).
  RasterF offset;
  const double geoid_sign = pred_datum == Datum::kEllipsoid ? -1 : 1;
  if (convert) {
    offset = io::GeoidGrid(a.geoid, grid.crs_wkt).UndulationOn(grid);
    for (float& v : offset.Vector()) v = static_cast<float>(geoid_sign * v);
    // A geoid that does not cover the data would leave every height it misses unconverted, and
    // the metrics null: refused, as match and coregister refuse a DEM that does not cover.
    int64_t data = 0, uncovered = 0;
    for (size_t i = 0; i < ref.Size(); ++i) {
      if (!IsValid(ref.Data()[i])) continue;
      ++data;
      uncovered += !IsValid(offset.Data()[i]);
    }
    DIMKIT_REQUIRE(uncovered == 0, "--geoid ", a.geoid, ": does not cover the data (", uncovered, " of the ", data,
                   " cells of the reference with a height fall outside it or on its nodata; the grid is [", grid.MinX(),
                   ", ", grid.MaxX(), "] x [", grid.MinY(), ", ", grid.MaxY(), "] in ", io::CrsName(grid.crs_wkt), ")");
  }
  const auto sample = eval::ShiftedSampler(source, source_t, grid, convert ? &offset : nullptr);

  eval::NuthKaabResult nk;
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.no_coregister) nk = eval::NuthKaab(sample, ref, grid.resolution, a.nuth_kaab);
  const double nk_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RasterF before = sample(0, 0);
  RasterF corrected = a.no_coregister ? before : sample(nk.dx, nk.dy);
  for (float& v : corrected.Vector()) v -= static_cast<float>(nk.dz);
  corrected.SetGeo(grid.Geo());

  // Metrics overall and by slope class of the reference; empty classes are listed, not evaluated.
  RasterF slope, aspect;
  eval::SlopeAspect(ref, grid.resolution, &slope, &aspect);
  auto classes = eval::SlopeClassMasks(slope, a.slope_classes);
  std::vector<std::unique_ptr<RasterSource>> sources;
  std::vector<eval::NamedMask> masks = {{"all", nullptr}};
  json class_cells = json::object();
  for (auto& [name, m] : classes) {
    int64_t n = 0;
    for (size_t i = 0; i < m.Size(); ++i) n += m.Data()[i] > 0 && IsValid(ref.Data()[i]);
    class_cells[name] = n;
    if (n == 0) continue;
    sources.push_back(std::make_unique<OwnedRasterSource>(std::move(m), name));
    masks.push_back({name, sources.back().get()});
  }
  eval::EvalOptions om = o;
  om.mask_min = 1;
  // The rasters are clean already (scale and zero-invalid applied as they were read).
  eval::EvalOptions applied = om;
  applied.gt_scale = applied.pred_scale = 1;
  applied.zero_invalid = false;
  MemoryRasterSource pred_src(&corrected, a.pred), gt_src(&ref, a.gt), before_src(&before, a.pred);
  EvalResult res;
  res.metrics = eval::Evaluate(pred_src, gt_src, masks, applied);
  res.options = om;
  const eval::EvalResult& result = res.metrics;
  const eval::EvalResult raw = eval::Evaluate(before_src, gt_src, {{"all", nullptr}}, applied);

  json j = result.ToJson(om, true);
  j.update(io::SidecarHeader("eval"));
  j["label"] = a.label.empty() ? fs::path(a.pred).stem().string() : a.label;
  j["tags"] = tags;
  j["inputs"] = {{"pred", fs::absolute(a.pred).string()}, {"gt", fs::absolute(a.gt).string()},
                 {"masks", json::object()}, {"gt_scale", o.gt_scale}, {"pred_scale", o.pred_scale},
                 {"zero_invalid", o.zero_invalid}, {"mask_min", om.mask_min}, {"pred_resampled_to_gt_grid", true}};
  json iters = json::array();
  for (const auto& s : nk.iterations)
    iters.push_back({{"dx", s.dx}, {"dy", s.dy}, {"cells", s.cells}, {"nmad_before_step", s.nmad}});
  j["dsm"] = {
      {"grid", {{"x0", grid.x0}, {"y0", grid.y0}, {"resolution", grid.resolution}, {"width", grid.width},
                {"height", grid.height}, {"crs", io::CrsName(grid.crs_wkt)},
                {"of", on_gt ? "the reference (--gt)" : "the prediction (--pred)"}}},
      {"pred_crs", io::CrsName(pi.geo->crs_wkt)},
      {"gt_crs", io::CrsName(gi.geo->crs_wkt)},
      {"resampling", resampling},
      {"d_unit", o.gsd},
      {"heights", {{"pred", DatumName(pred_datum)}, {"gt", DatumName(gt_datum)},
                   {"converted", convert ? std::string("pred to gt's datum with ") + fs::absolute(a.geoid).string()
                                               + (geoid_sign < 0 ? " (H = h - N)" : " (h = H + N)")
                                         : std::string("no")}}},
      {"coregistration",
       a.no_coregister
           ? json{{"method", "none (--no-coregister)"}}
           : json{{"method", "Nuth & Kaab (2011), dh = rx tan(slope) sin(aspect) + ry tan(slope) cos(aspect) + c, "
                             "least squares, iterated"},
                  {"sign_convention", "pred(x + dx, y + dy) = gt(x, y) + dz; x east, y north; corrected pred = "
                                      "pred(x + dx, y + dy) - dz"},
                  {"dx_m", nk.dx}, {"dy_m", nk.dy}, {"dz_m", nk.dz},
                  {"dx_px", nk.dx / grid.resolution}, {"dy_px", nk.dy / grid.resolution},
                  {"converged", nk.converged}, {"stop", nk.stop}, {"stop_reason", nk.StopText()},
                  {"iterations", iters},
                  {"nmad_before", nk.nmad_before}, {"nmad_after", nk.nmad_after}, {"seconds", nk_seconds},
                  {"slopes_deg", {a.nuth_kaab.min_slope_deg, a.nuth_kaab.max_slope_deg}}}},
      {"slope_classes", {{"bounds_percent", a.slope_classes}, {"on", "the reference's slope (Horn)"},
                         {"cells", class_cells}}},
      {"before_coregistration", raw.Headline().ToJson(om)}};

  io::OutputSet files;
  json outputs = json::object();
  if (!a.error_map.empty()) {
    const auto rgb = eval::ErrorColorMap(corrected, ref, nullptr,
                                         a.error_range && *a.error_range > 0 ? *a.error_range : o.threshold);
    io::WriteRgbPng(files.File(a.error_map), grid.width, grid.height, rgb.data());
    outputs["error_map"] = fs::absolute(a.error_map).string();
  }
  if (!a.hillshade.empty()) {
    io::WriteImage8(files.File(a.hillshade), eval::Hillshade(corrected, grid.resolution, false));
    outputs["hillshade"] = fs::absolute(a.hillshade).string();
  }
  if (!a.diff_out.empty()) {
    RasterF d(grid.width, grid.height);
    for (size_t i = 0; i < d.Size(); ++i) d.Data()[i] = corrected.Data()[i] - ref.Data()[i];
    d.SetGeo(grid.Geo());
    io::WriteFloatGeoTiff(files.File(a.diff_out), d);
    outputs["diff"] = fs::absolute(a.diff_out).string();
  }
  if (!a.histogram_csv.empty()) {
    io::WriteTextFile(files.File(a.histogram_csv), HistogramCsv(result.Headline()));
    outputs["histogram_csv"] = fs::absolute(a.histogram_csv).string();
  }
  j["outputs"] = outputs;
  if (!a.json_out.empty()) io::WriteSidecar(files.File(a.json_out), j);
  files.Commit();

  std::ostringstream head;
  head << "eval --dsm " << j["label"].get<std::string>() << " (" << a.pred << " vs " << a.gt << ", grid "
       << grid.width << " x " << grid.height << " of " << grid.resolution << " " << io::CrsName(grid.crs_wkt) << ")\n";
  if (!a.no_coregister)
    head << "nuth & kaab: dx " << nk.dx << " dy " << nk.dy << " dz " << nk.dz << " (" << nk.dx / grid.resolution
         << ", " << nk.dy / grid.resolution << " cells), " << nk.iterations.size() << " iterations"
         << (nk.converged ? "" : " (" + nk.StopText() + ")") << ", nmad " << nk.nmad_before << " -> " << nk.nmad_after
         << "\n";
  res.header = {head.str()};
  res.json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
