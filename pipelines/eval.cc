#include "pipelines/eval.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "eval/masks.h"
#include "eval/resample.h"
#include "eval/visualize.h"
#include "io/atomic_file.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "io/sidecar.h"
#include "pipelines/output_checks.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

RasterF MaskToFloat(const Mask& m) {
  RasterF r(m.Width(), m.Height());
  for (size_t i = 0; i < m.Size(); ++i) r.Data()[i] = m.Data()[i];
  return r;
}

}  // namespace

json ParseTags(const std::vector<std::string>& list) {
  json tags = json::object();
  for (const std::string& t : list) {
    const size_t eq = t.find('=');
    DIMKIT_REQUIRE(eq != std::string::npos && eq > 0, "--tag: expected KEY=VALUE, got '", t, "'");
    tags[t.substr(0, eq)] = t.substr(eq + 1);
  }
  return tags;
}

std::string HistogramCsv(const eval::Metrics& head) {
  std::ostringstream csv;
  csv << "bin_start,bin_end,count,percent_of_evaluated,cumulative_percent\n";
  for (size_t b = 0; b < head.histogram.size(); ++b)
    csv << b * head.bin_width << "," << (b + 1) * head.bin_width << "," << head.histogram[b] << ","
        << 100.0 * head.histogram[b] / head.n_evaluated << "," << head.cumulative[b] << "\n";
  return csv.str();
}

void EvalOptions::Check() const {
  DIMKIT_REQUIRE(!pred.empty() && !gt.empty(), "eval: --pred and --gt are required");
  ParseTags(tags);
  if (!dsm) {
    for (bool used : {no_coregister, !geoid.empty(), !diff_out.empty(), pred_heights != "same", gt_heights != "same"})
      DIMKIT_REQUIRE(!used, "--no-coregister, --geoid, --diff, --pred-heights and --gt-heights need --dsm");
    DIMKIT_REQUIRE(options.gsd != 0, "--gsd: required (the rasters' ground sampling distance)");
    options.Check();
  } else {
    DIMKIT_REQUIRE(masks.empty() && !auto_masks, "--dsm: --mask and --auto-masks are for image-geometry rasters; "
                   "DSMs are evaluated overall and by slope class");
    nuth_kaab.Check();
    DIMKIT_REQUIRE(!slope_classes.empty(), "--slope-classes: expected at least one bound");
    for (size_t k = 0; k < slope_classes.size(); ++k) {
      DIMKIT_REQUIRE(std::isfinite(slope_classes[k]) && slope_classes[k] >= 0,
                     "--slope-classes: expected bounds of 0 % or more (percent of slope), got ", slope_classes[k]);
      DIMKIT_REQUIRE(k == 0 || slope_classes[k] > slope_classes[k - 1],
                     "--slope-classes: expected increasing bounds, got ", slope_classes[k - 1], " then ",
                     slope_classes[k]);
    }
  }
  if (auto_masks) radiometry.Check();
}

json EvalOptions::ToJson() const {
  return {{"pred", pred}, {"gt", gt}, {"json", json_out}, {"error_map", error_map}, {"histogram", histogram_csv},
          {"hillshade", hillshade}, {"image", image}, {"label", label}, {"masks", masks}, {"tags", tags},
          {"gsd", options.gsd}, {"threshold", options.threshold}, {"gt_scale", options.gt_scale},
          {"pred_scale", options.pred_scale}, {"zero_invalid", options.zero_invalid}, {"auto_masks", auto_masks},
          {"dsm", dsm}, {"no_coregister", no_coregister}, {"pred_heights", pred_heights},
          {"gt_heights", gt_heights}, {"geoid", geoid}, {"diff", diff_out}, {"grid", grid},
          {"slope_classes", slope_classes}};
}

std::string EvalResult::Brief() const {
  std::string s;
  for (const std::string& h : header) s += h;
  return s + metrics.Brief(options);
}

EvalResult RunEval(const EvalOptions& a, const Log& log) {
  if (a.dsm) return RunEvalDsm(a, log);
  a.Check();
  const eval::EvalOptions& o = a.options;
  const json tags = ParseTags(a.tags);
  for (const std::string* p : {&a.pred, &a.gt}) DIMKIT_REQUIRE(fs::exists(*p), *p, ": no such file");
  {
    NamedPaths inputs = {{"--pred", a.pred}, {"--gt", a.gt}, {"--image", a.image}};
    for (const std::string& m : a.masks) inputs.emplace_back("--mask", m);
    CheckOutputPaths(inputs, {{"--json", a.json_out}, {"--error-map", a.error_map}, {"--histogram", a.histogram_csv},
                              {"--hillshade", a.hillshade}});
  }

  // Georeferenced rasters on different grids: the prediction is cleaned (scale, zero-invalid)
  // on its own grid, then resampled onto the GT grid, so that "no data" never enters a
  // bilinear neighbourhood; both sides are then evaluated as clean values.
  const io::RasterInfo pi = io::ReadRasterInfo(a.pred), gi = io::ReadRasterInfo(a.gt);
  std::unique_ptr<RasterSource> pred, gt;
  eval::EvalOptions applied = o;  // what Evaluate applies to the values it reads
  std::optional<RasterF> clean_pred;  // the prediction on the GT grid, clean (resampled case)
  bool resampled = false;
  if (pi.geo && gi.geo && (pi.width != gi.width || pi.height != gi.height ||
                           pi.geo->transform != gi.geo->transform)) {
    DIMKIT_REQUIRE(io::SameCrs(pi.geo->crs_wkt, gi.geo->crs_wkt), a.pred, " and ", a.gt,
                   " are in different CRSs: reproject one of them first");
    RasterF p = io::ReadFloatRaster(a.pred);
    eval::CleanRaster(&p, o.pred_scale, o.zero_invalid);
    clean_pred = eval::ResampleBilinear(p, pi.geo->transform, gi.geo->transform, gi.width, gi.height);
    pred = std::make_unique<MemoryRasterSource>(&*clean_pred, a.pred);
    RasterF g = io::ReadFloatRaster(a.gt);
    eval::CleanRaster(&g, o.gt_scale, o.zero_invalid);
    gt = std::make_unique<OwnedRasterSource>(std::move(g), a.gt);
    applied.pred_scale = applied.gt_scale = 1;
    applied.zero_invalid = false;
    resampled = true;
  } else {
    DIMKIT_REQUIRE(pi.width == gi.width && pi.height == gi.height, a.pred, " is ", pi.width, "x",
                   pi.height, " but ", a.gt, " is ", gi.width, "x", gi.height,
                   ": sizes must match in image geometry");
    pred = io::OpenRasterSource(a.pred);
    gt = io::OpenRasterSource(a.gt);
  }
  // The whole GT, clean: for the derived masks and the error map.
  auto clean_gt = [&] {
    RasterF g = io::ReadFloatRaster(a.gt);
    eval::CleanRaster(&g, o.gt_scale, o.zero_invalid);
    return g;
  };

  std::vector<std::unique_ptr<RasterSource>> mask_sources;
  std::vector<eval::NamedMask> masks;
  json mask_paths = json::object();
  json radiometry = nullptr;  // of --image, when the textureless mask reads it
  for (const std::string& m : a.masks) {
    const size_t eq = m.find('=');
    const std::string name = eq == std::string::npos ? fs::path(m).stem().string() : m.substr(0, eq);
    const std::string path = eq == std::string::npos ? m : m.substr(eq + 1);
    DIMKIT_REQUIRE(!name.empty() && !path.empty(), "--mask: expected [NAME=]PATH, got '", m, "'");
    DIMKIT_REQUIRE(!mask_paths.contains(name), "--mask: the name '", name, "' is used twice");
    DIMKIT_REQUIRE(fs::exists(path), path, ": no such file (--mask ", name, ")");
    mask_sources.push_back(io::OpenRasterSource(path));
    masks.push_back({name, mask_sources.back().get()});
    mask_paths[name] = path;
  }
  if (a.auto_masks) {
    if (masks.empty()) masks.push_back({"all", nullptr});
    const RasterF g = clean_gt();
    const double jump = a.auto_mask.disc_threshold > 0 ? a.auto_mask.disc_threshold : 5 * o.gsd;
    mask_sources.push_back(std::make_unique<OwnedRasterSource>(
        MaskToFloat(eval::DiscontinuityMask(g, jump, a.auto_mask.disc_radius)), "auto:discontinuities"));
    masks.push_back({"discontinuities", mask_sources.back().get()});
    if (!a.image.empty()) {
      io::GreyImages grey(a.radiometry);
      const RasterF im = grey.Read(a.image, "image");
      radiometry = grey.Json();
      DIMKIT_REQUIRE(SameSize(im, g), a.image, " is ", im.Width(), "x", im.Height(), " but ", a.gt,
                     " is ", g.Width(), "x", g.Height());
      mask_sources.push_back(std::make_unique<OwnedRasterSource>(
          MaskToFloat(eval::TexturelessMask(im, 4, a.auto_mask.textureless_std)), "auto:textureless"));
      masks.push_back({"textureless", mask_sources.back().get()});
    }
  }
  // Auto masks must pass mask_min whatever the user's files need: they hold 255 or 0.
  EvalResult res;
  res.metrics = eval::Evaluate(*pred, *gt, masks, applied);
  res.options = o;
  const eval::EvalResult& result = res.metrics;

  // Everything is computed: now write the outputs.
  json j = result.ToJson(o, !masks.empty());
  j.update(io::SidecarHeader("eval"));
  j["label"] = a.label.empty() ? fs::path(a.pred).stem().string() : a.label;
  j["tags"] = tags;
  j["inputs"] = {{"pred", fs::absolute(a.pred).string()}, {"gt", fs::absolute(a.gt).string()},
                 {"masks", mask_paths}, {"gt_scale", o.gt_scale}, {"pred_scale", o.pred_scale},
                 {"zero_invalid", o.zero_invalid}, {"mask_min", o.mask_min},
                 {"pred_resampled_to_gt_grid", resampled}};
  json outputs = json::object();
  // Side outputs and the JSON, written together or not at all.
  io::OutputSet files;
  if (!a.error_map.empty() || !a.hillshade.empty()) {
    RasterF p;
    if (clean_pred) {
      p = *clean_pred;
    } else {
      p = io::ReadFloatRaster(a.pred);
      eval::CleanRaster(&p, o.pred_scale, o.zero_invalid);
    }
    if (!a.error_map.empty()) {
      const RasterF g = clean_gt();
      std::optional<Mask> first_mask;
      if (!a.masks.empty()) first_mask = io::ReadMask(mask_paths.begin().value().get<std::string>(), o.mask_min);
      const auto rgb = eval::ErrorColorMap(p, g, first_mask ? &*first_mask : nullptr,
                                           a.error_range && *a.error_range > 0 ? *a.error_range : o.threshold);
      io::WriteRgbPng(files.File(a.error_map), g.Width(), g.Height(), rgb.data());
      outputs["error_map"] = fs::absolute(a.error_map).string();
    }
    if (!a.hillshade.empty()) {
      io::WriteImage8(files.File(a.hillshade), eval::Hillshade(p, o.gsd, /*depth_is_distance=*/true));
      outputs["hillshade"] = fs::absolute(a.hillshade).string();
    }
  }
  if (!a.histogram_csv.empty()) {
    io::WriteTextFile(files.File(a.histogram_csv), HistogramCsv(result.Headline()));
    outputs["histogram_csv"] = fs::absolute(a.histogram_csv).string();
  }
  j["outputs"] = outputs;
  if (!radiometry.is_null()) j["radiometry"] = radiometry;
  if (!a.json_out.empty()) io::WriteSidecar(files.File(a.json_out), j);
  files.Commit();
  res.header = {"eval " + j["label"].get<std::string>() + " (" + a.pred + " vs " + a.gt + ")\n"};
  res.json = std::move(j);
  return res;
}

}  // namespace dimkit::pipelines
