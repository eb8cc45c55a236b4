#include "pipelines/workflow.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <unistd.h>

#include "core/error.h"
#include "core/parse.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/scene_io.h"
#include "matching/geometry.h"
#include "matching/pyramid.h"
#include "matching/views.h"
#include "pipelines/output_checks.h"
#include "pipelines/workflow_snakefile.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string SelfPath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("dimkit") : p.string();
}

std::vector<std::string> TileSpecs(int width, int height, int tw, int th) {
  std::vector<std::string> tiles;
  for (int y = 0; y < height; y += th)
    for (int x = 0; x < width; x += tw)
      tiles.push_back(StrCat(x, "_", y, "_", std::min(tw, width - x), "_", std::min(th, height - y)));
  return tiles;
}

// --match-args checked as `dimkit match` checks its options: an unknown flag or a bad value
// fails here, once, instead of in every match job. The flags each job gets from the workflow
// itself are refused.
void CheckMatchArgs(const std::string& match_args, const MatchArgsParser& parse, const Scene& scene,
                    const std::string& scene_path, const std::string& out_dir) {
  const std::vector<std::string> words = ShellWords(match_args, "--match-args");
  for (const std::string& w : words)
    for (const char* own : {"--ref", "--out", "--tile", "--tile-margin", "--threads", "--sidecar", "--confidence",
                            "-q", "--quiet"})
      DIMKIT_REQUIRE(w != own && w.rfind(StrCat(own, "="), 0) != 0, "--match-args: ", own,
                     " is set for each job by the workflow (use the workflow's own flag, if any, or leave it out)");
  if (!parse) return;
  std::vector<std::string> argv = {scene_path, "--ref", scene.images.front().id, "--out", "checked.tif"};
  argv.insert(argv.end(), words.begin(), words.end());
  MatchOptions m;
  try {
    m = parse(argv);
    m.Check();
  } catch (const InputError& e) {
    throw InputError(StrCat("--match-args '", match_args, "': ", e.what()));
  }
  for (const std::string& id : m.plan.views)
    DIMKIT_REQUIRE(scene.FindImage(id) >= 0, "--match-args: --views: '", id, "' is not an image of ", scene_path);
  // The jobs run in the workflow's folder: a relative path is read from there.
  for (const std::string& f : {m.similarity.model, m.dem, m.dem_geoid, m.consistency_dir}) {
    if (f.empty()) continue;
    const fs::path where = fs::path(f).is_absolute() ? fs::path(f) : fs::absolute(out_dir) / f;
    DIMKIT_REQUIRE(fs::exists(where), "--match-args: ", f, ": no such file",
                   fs::path(f).is_absolute() ? "" : StrCat(" in ", fs::absolute(out_dir).string(),
                                                           ", where the jobs run (give an absolute path)"));
  }
}

std::vector<std::string> ParseStages(const std::string& list) {
  DIMKIT_REQUIRE(!list.empty(), "--stages: no stage given (expected some of coregister, gt, match, eval, report)");
  std::vector<std::string> stages;
  std::stringstream s(list);
  for (std::string x; std::getline(s, x, ',');) {
    DIMKIT_REQUIRE(!x.empty(), "--stages: an empty stage in '", list, "'");
    DIMKIT_REQUIRE(x == "coregister" || x == "gt" || x == "match" || x == "eval" || x == "report",
                   "--stages: unknown stage '", x, "' (expected coregister, gt, match, eval, report)");
    stages.push_back(x);
  }
  auto has = [&](const char* st) { return std::find(stages.begin(), stages.end(), st) != stages.end(); };
  DIMKIT_REQUIRE(!has("eval") || (has("gt") && has("match")), "--stages: eval needs gt and match");
  DIMKIT_REQUIRE(!has("report") || has("eval"), "--stages: report needs eval");
  return stages;
}

std::pair<int, int> ParseTile(const std::string& tile) {
  if (tile.empty()) return {0, 0};
  const std::vector<int> v = ParseInts(tile, 2, "--tile", "W,H");
  DIMKIT_REQUIRE(v[0] >= 64 && v[1] >= 64, "--tile: tiles of at least 64 x 64 px, got ", tile);
  return {v[0], v[1]};
}

}  // namespace

std::vector<std::string> ShellWords(const std::string& s, const std::string& flag) {
  std::vector<std::string> words;
  std::string w;
  bool in_word = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) words.push_back(w), w.clear(), in_word = false;
    } else if (c == '\'' || c == '"') {
      const size_t end = s.find(c, i + 1);
      DIMKIT_REQUIRE(end != std::string::npos, flag, ": unterminated ", c, " in '", s, "'");
      w += s.substr(i + 1, end - i - 1);
      i = end;
      in_word = true;
    } else if (c == '\\' && i + 1 < s.size()) {
      w += s[++i];
      in_word = true;
    } else {
      w += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(w);
  return words;
}

void WorkflowOptions::Check() const {
  DIMKIT_REQUIRE(threads >= 1, "--job-threads: expected >= 1, got ", threads);
  // The jobs' own commands would refuse these, job after job: refuse them here, once.
  DIMKIT_REQUIRE(!gsd || (std::isfinite(*gsd) && *gsd > 0), "--gsd: expected a positive GSD in metres, got ",
                 gsd.value_or(0));
  DIMKIT_REQUIRE(num_views >= 1, "--num-views: expected at least 1 query per reference, got ", num_views);
  DIMKIT_REQUIRE(tile_margin >= 0, "--tile-margin: expected >= 0 px, got ", tile_margin);
  ParseStages(stages);
  ParseTile(tile);
  if (!dimkit.empty())
    DIMKIT_REQUIRE(fs::is_regular_file(dimkit) && ::access(dimkit.c_str(), X_OK) == 0, "--dimkit ", dimkit,
                   ": not an executable file");
}

json WorkflowOptions::ToJson() const {
  json j = {{"scene", scene}, {"out", out}, {"tile", tile}, {"match_args", match_args}, {"dimkit", dimkit},
            {"stages", stages}, {"threads", threads}, {"num_views", num_views}, {"tile_margin", tile_margin}};
  j["gsd"] = gsd ? json(*gsd) : json(nullptr);
  return j;
}

ImageJobs EstimateJobs(int image, const std::vector<const Camera*>& cameras, const std::vector<gt::Box3>& bounds,
                       const std::vector<uint64_t>& counts, int tw, int th, int tile_margin, int num_views) {
  const Camera& c = *cameras[size_t(image)];
  ImageJobs e;
  const gt::TileChoice choice = gt::ChooseTiles(c, bounds, 16);
  double zlo = 1e300, zhi = -1e300;
  for (int t : choice.used) {
    e.lidar_points += counts[size_t(t)];
    if (bounds[size_t(t)][0] <= bounds[size_t(t)][3])
      zlo = std::min(zlo, bounds[size_t(t)][2]), zhi = std::max(zhi, bounds[size_t(t)][5]);
  }
  e.lidar_tiles = choice.used.size();
  const double mpx = double(c.Width()) * c.Height() / 1e6;
  const double gt_mb = 300 + double(e.lidar_points) * 64e-6 + mpx * 40;
  e.gt = {int64_t(std::ceil(gt_mb)),
          int64_t(std::max(1.0, std::ceil(3 * (double(e.lidar_points) / 1e7 * 7.5 + mpx * 0.2) / 60)))};
  const int mw = tw ? std::min(tw + 2 * tile_margin + 512, c.Width()) : c.Width();
  const int mh = th ? std::min(th + 2 * tile_margin + 512, c.Height()) : c.Height();
  const matching::MatchOptions mo;
  e.hypotheses = mo.hypotheses.max_hypotheses;
  e.hypotheses_basis = "the matcher's upper bound (no Lidar heights in the tiles' headers)";
  const auto* pi = dynamic_cast<const PinholeCamera*>(&c);
  if (!pi) e.hypotheses_basis = "the matcher's upper bound (not a pinhole camera)";
  if (pi && zlo < zhi) {
    // Header bounds hold the noise points too: the nearest depth is kept to >= 30 % of the
    // farthest, as an aerial block's relief is.
    const double dmax = std::max(2.0, pi->center().z() - zlo);
    const double dmin = std::clamp(pi->center().z() - zhi, 0.3 * dmax, dmax - 1);
    std::vector<const Camera*> others;
    std::vector<int> index;
    for (size_t k = 0; k < cameras.size(); ++k)
      if (int(k) != image) others.push_back(cameras[k]), index.push_back(int(k));
    matching::ViewSelectionOptions vs;
    vs.count = num_views;
    std::vector<const Camera*> queries;
    for (const matching::ViewCandidate& v : matching::ChooseViews(c, others, 0.5 * (dmin + dmax), vs))
      if (v.chosen) queries.push_back(others[size_t(v.index)]);
    if (queries.empty()) {
      e.hypotheses_basis = "the matcher's upper bound (no view qualifies at the Lidar's mid depth)";
    } else {
      try {
        e.hypotheses = matching::MakeHypotheses(c, queries, dmin, dmax, mo.hypotheses).count;
        e.hypotheses_basis = StrCat("depths ", dmin, "-", dmax, " m from the Lidar headers against ", queries.size(),
                                    " chosen view(s)");
      } catch (const InputError& err) {
        e.hypotheses_basis = StrCat("the matcher's upper bound (", err.what(), ")");
      }
    }
  }
  const double match_mb = 300 + double(matching::EstimateMatchBytes(mw, mh, num_views, e.hypotheses, mo)) / 1e6;
  const double cells = double(mw) * mh * e.hypotheses * num_views * 1.5;  // the pyramid adds a half
  e.match = {int64_t(std::ceil(match_mb)), int64_t(std::max(1.0, std::ceil(3 * cells / 175e6 / 60)))};
  if (tw) e.tiles = TileSpecs(c.Width(), c.Height(), tw, th);
  return e;
}

std::string WorkflowResult::Brief() const {
  std::ostringstream s;
  s << "workflow: " << images << " images, " << jobs << " jobs (" << stages << ")"
    << (tile_w ? StrCat(", tiles of ", tile_w, " x ", tile_h) : std::string()) << "; expected work "
    << std::setprecision(3) << core_hours << " core-hours at " << threads << " threads per job -> " << snakefile
    << "\n"
    << "  run: cd " << dir << " && snakemake --cores " << threads << "\n";
  return s.str();
}

WorkflowResult RunWorkflow(const WorkflowOptions& a, const MatchArgsParser& parse_match_args, const Log& /*log*/) {
  DIMKIT_REQUIRE(a.threads >= 1, "--job-threads: expected >= 1, got ", a.threads);
  CheckOutputPaths({{"the scene", a.scene}}, {{"--out", (fs::path(a.out) / "Snakefile").string()},
                                              {"--out", (fs::path(a.out) / "config.yaml").string()}});
  a.Check();
  const Scene scene = io::ReadScene(a.scene);
  DIMKIT_REQUIRE(!scene.images.empty(), a.scene, ": no images");
  CheckMatchArgs(a.match_args, parse_match_args, scene, a.scene, a.out);
  const std::vector<std::string> stages = ParseStages(a.stages);
  auto has = [&](const char* s) { return std::find(stages.begin(), stages.end(), s) != stages.end(); };
  DIMKIT_REQUIRE(!has("gt") || !scene.lidar.empty(), a.scene, ": the gt stage needs 'lidar' in the scene");
  DIMKIT_REQUIRE(!has("coregister") || !scene.gcp_ground.empty(), a.scene, ": the coregister stage needs 'gcp'");
  const double gsd = a.gsd && *a.gsd > 0 ? *a.gsd : scene.gsd.value_or(0);
  DIMKIT_REQUIRE(!has("eval") || gsd > 0, "--gsd: the scene states no gsd; eval needs one");
  const auto [tw, th] = ParseTile(a.tile);
  // Per image: what it reads (the Lidar tiles its viewing volume meets) sizes its jobs.
  std::vector<gt::Box3> bounds;
  std::vector<uint64_t> counts;
  for (const std::string& l : scene.lidar) {
    const io::CloudHeader h = io::ReadCloudHeader(l);  // header only: a block has thousands
    bounds.push_back(h.bounds.value_or(gt::kUnknownBounds));
    counts.push_back(uint64_t(std::max<int64_t>(0, h.points)));  // unknown (PLY...) counts as 0
  }
  std::vector<std::unique_ptr<Camera>> cams;
  std::vector<const Camera*> ptrs;
  for (const SceneImage& im : scene.images) {
    cams.push_back(io::ReadCamera(im.camera_path, scene.crs, im.image_path));
    ptrs.push_back(cams.back().get());
  }
  json images = json::object();
  double gt_minutes = 0, match_minutes = 0;
  int64_t jobs = 0;
  for (size_t i = 0; i < scene.images.size(); ++i) {
    const ImageJobs e = EstimateJobs(int(i), ptrs, bounds, counts, tw, th, a.tile_margin, a.num_views);
    images[scene.images[i].id] = {
        {"gt", {{"mem_mb", e.gt.mem_mb}, {"runtime", e.gt.runtime_min}, {"lidar_tiles", e.lidar_tiles},
                {"lidar_points", e.lidar_points}}},
        {"match", {{"mem_mb", e.match.mem_mb}, {"runtime", e.match.runtime_min}, {"hypotheses", e.hypotheses},
                   {"hypotheses_basis", e.hypotheses_basis}}},
        {"tiles", e.tiles}};
    gt_minutes += double(e.gt.runtime_min) / 3;
    match_minutes += double(e.match.runtime_min) / 3 * double(std::max<size_t>(1, e.tiles.size()));
    jobs += (has("gt") ? 1 : 0) + (has("match") ? int64_t(std::max<size_t>(1, e.tiles.size())) : 0) + has("eval");
  }
  std::string match_args = a.match_args;
  if (match_args.find("--num-views") == std::string::npos && match_args.find("--views") == std::string::npos)
    match_args += StrCat(match_args.empty() ? "" : " ", "--num-views ", a.num_views);
  json config = {{"dimkit", a.dimkit.empty() ? SelfPath() : fs::absolute(a.dimkit).string()},
                 {"scene", fs::absolute(a.scene).string()},
                 {"stages", stages},
                 {"gsd", gsd},
                 {"tiles", tw > 0},
                 {"tile_margin", a.tile_margin},
                 {"match_args", match_args},
                 {"jobs", {{"threads", a.threads},
                           {"coregister", {{"threads", a.threads}, {"mem_mb", 2000}, {"runtime", 30}}},
                           // mosaic, eval, report: one image's rasters, seconds.
                           {"light", {{"mem_mb", 1000}, {"runtime", 5}}}}},
                 {"images", images}};
  const fs::path dir = fs::absolute(a.out);
  // YAML is a superset of JSON: the config is JSON under a comment, readable by both.
  // The two files together or not at all (the folder keeps what Snakemake wrote in it).
  io::OutputSet files;
  io::WriteTextFile(files.File((dir / "config.yaml").string()),
                    "# Written by `dimkit workflow " + a.scene + "`: the block's inputs and each job's "
                    "threads, memory (MB) and runtime (minutes, 3x the measured rates).\n" + config.dump(2) + "\n");
  io::WriteTextFile(files.File((dir / "Snakefile").string()), kWorkflowSnakefile);
  files.Commit();
  WorkflowResult r;
  r.dir = dir.string();
  r.snakefile = (dir / "Snakefile").string();
  r.config = (dir / "config.yaml").string();
  r.images = scene.images.size();
  r.jobs = jobs;
  r.stages = a.stages;
  r.tile_w = tw, r.tile_h = th, r.threads = a.threads;
  r.core_hours = (gt_minutes + match_minutes) / 60;
  r.config_json = std::move(config);
  return r;
}

}  // namespace dimkit::pipelines
