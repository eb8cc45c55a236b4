// dimkit eval --pred P --gt G --gsd M [--mask [NAME=]PATH]... [--json OUT.json] ...
#include <filesystem>
#include <sstream>

#include "apps/args.h"
#include "apps/path_checks.h"
#include "core/error.h"
#include "core/version.h"
#include "eval/masks.h"
#include "eval/metrics.h"
#include "eval/resample.h"
#include "eval/visualize.h"
#include "io/atomic_file.h"
#include "io/grey_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Reads a whole raster with the options' scale and zero-invalid applied (for pictures and
// derived masks, which need the full grid).
RasterF ReadClean(const std::string& path, double scale, bool zero_invalid) {
  RasterF r = io::ReadFloatRaster(path);
  for (float& v : r.Vector())
    if (!IsValid(v) || (zero_invalid && v == 0)) v = kInvalidDepth;
    else v = static_cast<float>(v / scale);
  return r;
}

RasterF MaskToFloat(const Mask& m) {
  RasterF r(m.Width(), m.Height());
  for (size_t i = 0; i < m.Size(); ++i) r.Data()[i] = m.Data()[i];
  return r;
}

}  // namespace

void RunEval(const EvalArgs& a, std::ostream& out, std::ostream& /*err*/) {
  const eval::EvalOptions& o = a.options;
  o.Check();
  json tags = json::object();
  for (const std::string& t : a.tags) {
    const size_t eq = t.find('=');
    DIMKIT_REQUIRE(eq != std::string::npos && eq > 0, "--tag: expected KEY=VALUE, got '", t, "'");
    tags[t.substr(0, eq)] = t.substr(eq + 1);
  }
  for (const std::string* p : {&a.pred, &a.gt})
    DIMKIT_REQUIRE(fs::exists(*p), *p, ": no such file");
  {
    NamedPaths inputs = {{"--pred", a.pred}, {"--gt", a.gt}, {"--image", a.image}};
    for (const std::string& m : a.masks) inputs.emplace_back("--mask", m);
    CheckOutputPaths(inputs, {{"--json", a.json_out}, {"--error-map", a.error_map}, {"--histogram", a.histogram_csv},
                              {"--hillshade", a.hillshade}});
  }

  // Georeferenced rasters on different grids: resample the prediction onto the GT grid.
  const io::RasterInfo pi = io::ReadRasterInfo(a.pred), gi = io::ReadRasterInfo(a.gt);
  std::unique_ptr<RasterSource> pred, gt = io::OpenRasterSource(a.gt);
  bool resampled = false;
  if (pi.geo && gi.geo && (pi.width != gi.width || pi.height != gi.height ||
                           pi.geo->transform != gi.geo->transform)) {
    DIMKIT_REQUIRE(io::SameCrs(pi.geo->crs_wkt, gi.geo->crs_wkt), a.pred, " and ", a.gt,
                   " are in different CRSs: reproject one of them first");
    const RasterF p = io::ReadFloatRaster(a.pred);
    pred = std::make_unique<OwnedRasterSource>(
        eval::ResampleBilinear(p, pi.geo->transform, gi.geo->transform, gi.width, gi.height), a.pred);
    resampled = true;
  } else {
    DIMKIT_REQUIRE(pi.width == gi.width && pi.height == gi.height, a.pred, " is ", pi.width, "x",
                   pi.height, " but ", a.gt, " is ", gi.width, "x", gi.height,
                   ": sizes must match in image geometry");
    pred = io::OpenRasterSource(a.pred);
  }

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
    const RasterF g = ReadClean(a.gt, o.gt_scale, o.zero_invalid);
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
  eval::EvalResult result = eval::Evaluate(*pred, *gt, masks, o);

  // Everything is computed: now write the outputs.
  json j = result.ToJson(o, !masks.empty());
  j["dimkit"] = "eval";
  j["version"] = Version();
  j["label"] = a.label.empty() ? fs::path(a.pred).stem().string() : a.label;
  j["tags"] = tags;
  j["inputs"] = {{"pred", fs::absolute(a.pred).string()}, {"gt", fs::absolute(a.gt).string()},
                 {"masks", mask_paths}, {"gt_scale", o.gt_scale}, {"pred_scale", o.pred_scale},
                 {"zero_invalid", o.zero_invalid}, {"mask_min", o.mask_min},
                 {"pred_resampled_to_gt_grid", resampled}};
  const eval::Metrics& head = result.Headline();
  json outputs = json::object();
  // Side outputs and the JSON, written together or not at all.
  io::OutputSet files;

  if (!a.error_map.empty() || !a.hillshade.empty()) {
    const RasterF p = resampled ? [&] {
      RasterF r(gi.width, gi.height);
      pred->ReadRows(0, gi.height, r.Data());
      for (float& v : r.Vector())
        if (!IsValid(v) || (o.zero_invalid && v == 0)) v = kInvalidDepth; else v = static_cast<float>(v / o.pred_scale);
      return r;
    }() : ReadClean(a.pred, o.pred_scale, o.zero_invalid);
    if (!a.error_map.empty()) {
      const RasterF g = ReadClean(a.gt, o.gt_scale, o.zero_invalid);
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
    std::ostringstream csv;
    csv << "bin_start,bin_end,count,percent_of_evaluated,cumulative_percent\n";
    for (size_t b = 0; b < head.histogram.size(); ++b)
      csv << b * head.bin_width << "," << (b + 1) * head.bin_width << "," << head.histogram[b] << ","
          << 100.0 * head.histogram[b] / head.n_evaluated << "," << head.cumulative[b] << "\n";
    io::WriteTextFile(files.File(a.histogram_csv), csv.str());
    outputs["histogram_csv"] = fs::absolute(a.histogram_csv).string();
  }
  j["outputs"] = outputs;
  if (!radiometry.is_null()) j["radiometry"] = radiometry;
  if (!a.json_out.empty()) io::WriteJsonFile(files.File(a.json_out), j);
  files.Commit();

  out << "eval " << j["label"].get<std::string>() << " (" << a.pred << " vs " << a.gt << ")\n"
      << result.Brief(o);
}

}  // namespace dimkit::apps
