// dimkit workflow SCENE.json --out DIR [--stages gt,match,eval,report] [--tile W,H] ...
//
// A Snakemake workflow for a block: DIR/Snakefile (one rule per stage, each calling a dimkit
// command; one job per image, per reference, per tile) and DIR/config.yaml (the inputs, and
// per-job threads, memory and runtime from dimkit's own estimates). Snakemake then runs it on a
// laptop (--cores N) or a cluster (--slurm), resumes an interrupted run and redoes only what an
// input change invalidates.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/args.h"
#include "apps/path_checks.h"
#include "apps/flag_util.h"
#include "apps/match_common.h"
#include "apps/workflow_snakefile.h"
#include "core/error.h"
#include "gt/tile_selection.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "matching/geometry.h"
#include "matching/options.h"
#include "matching/pyramid.h"

namespace dimkit::apps {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;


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

// The words a POSIX shell makes of `s` (the Snakefile hands --match-args to one): blanks split,
// '...' and "..." quote, a backslash escapes the next character. An unterminated quote is an
// InputError.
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

// --match-args parsed as `dimkit match` parses its flags and checked as it checks its options:
// an unknown flag or a bad value fails here, once, instead of in every match job. The flags each
// job gets from the workflow itself are refused.
void CheckMatchArgs(const std::string& match_args, const Scene& scene, const std::string& scene_path,
                    const std::string& out_dir) {
  const std::vector<std::string> words = ShellWords(match_args, "--match-args");
  for (const std::string& w : words)
    for (const char* own : {"--ref", "--out", "--tile", "--tile-margin", "--threads", "--sidecar", "--confidence",
                            "-q", "--quiet"})
      DIMKIT_REQUIRE(w != own && w.rfind(StrCat(own, "="), 0) != 0, "--match-args: ", own,
                     " is set for each job by the workflow (use the workflow's own flag, if any, or leave it out)");
  CLI::App app{"match"};
  MatchArgs m;
  AddMatchFlags(&app, &m);
  std::vector<std::string> argv = {scene_path, "--ref", scene.images.front().id, "--out", "checked.tif"};
  argv.insert(argv.end(), words.begin(), words.end());
  std::reverse(argv.begin(), argv.end());  // CLI11 takes the words last first
  try {
    app.parse(argv);
  } catch (const CLI::ParseError& e) {
    throw InputError(StrCat("--match-args '", match_args, "': ", e.what()));
  } catch (const InputError& e) {  // a flag's own check, run as it is parsed
    throw InputError(StrCat("--match-args '", match_args, "': ", e.what()));
  }
  try {
    m.options.Check();
    m.plan.Check();
    m.similarity.Check();
    m.radiometry.Check();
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

}  // namespace

void RunWorkflow(const WorkflowArgs& a, std::ostream& out, std::ostream& /*err*/) {
    DIMKIT_REQUIRE(a.threads >= 1, "--job-threads: expected >= 1, got ", a.threads);
    CheckOutputPaths({{"the scene", a.scene}}, {{"--out", (fs::path(a.out) / "Snakefile").string()},
                                                {"--out", (fs::path(a.out) / "config.yaml").string()}});
    // The jobs' own commands would refuse these, job after job: refuse them here, once.
    DIMKIT_REQUIRE(!a.gsd || (std::isfinite(*a.gsd) && *a.gsd > 0), "--gsd: expected a positive GSD in metres, got ",
                   a.gsd.value_or(0));
    DIMKIT_REQUIRE(a.num_views >= 1, "--num-views: expected at least 1 query per reference, got ", a.num_views);
    DIMKIT_REQUIRE(a.tile_margin >= 0, "--tile-margin: expected >= 0 px, got ", a.tile_margin);
    DIMKIT_REQUIRE(!a.stages.empty(), "--stages: no stage given (expected some of coregister, gt, match, eval, report)");
    if (!a.dimkit.empty())
      DIMKIT_REQUIRE(fs::is_regular_file(a.dimkit) && ::access(a.dimkit.c_str(), X_OK) == 0, "--dimkit ", a.dimkit,
                     ": not an executable file");
    const Scene scene = io::ReadScene(a.scene);
    DIMKIT_REQUIRE(!scene.images.empty(), a.scene, ": no images");
    CheckMatchArgs(a.match_args, scene, a.scene, a.out);
    std::vector<std::string> stages;
    {
      std::stringstream s(a.stages);
      for (std::string x; std::getline(s, x, ',');) {
        DIMKIT_REQUIRE(!x.empty(), "--stages: an empty stage in '", a.stages, "'");
        DIMKIT_REQUIRE(x == "coregister" || x == "gt" || x == "match" || x == "eval" || x == "report",
                       "--stages: unknown stage '", x, "' (expected coregister, gt, match, eval, report)");
        stages.push_back(x);
      }
    }
    auto has = [&](const char* s) { return std::find(stages.begin(), stages.end(), s) != stages.end(); };
    DIMKIT_REQUIRE(!has("eval") || (has("gt") && has("match")), "--stages: eval needs gt and match");
    DIMKIT_REQUIRE(!has("report") || has("eval"), "--stages: report needs eval");
    DIMKIT_REQUIRE(!has("gt") || !scene.lidar.empty(), a.scene, ": the gt stage needs 'lidar' in the scene");
    DIMKIT_REQUIRE(!has("coregister") || !scene.gcp_ground.empty(), a.scene, ": the coregister stage needs 'gcp'");
    const double gsd = a.gsd && *a.gsd > 0 ? *a.gsd : scene.gsd.value_or(0);
    DIMKIT_REQUIRE(!has("eval") || gsd > 0, "--gsd: the scene states no gsd; eval needs one");
    int tw = 0, th = 0;
    if (!a.tile.empty()) {
      const std::vector<int> size = ParseInts(a.tile, 2, "--tile", "W,H");
      tw = size[0];
      th = size[1];
      DIMKIT_REQUIRE(tw >= 64 && th >= 64, "--tile: tiles of at least 64 x 64 px, got ", a.tile);
    }
    // Per image: what it reads (the Lidar tiles its viewing volume meets) sizes its jobs.
    std::vector<gt::Box3> bounds;
    std::vector<uint64_t> counts;
    for (const std::string& l : scene.lidar) {
      const io::CloudHeader h = io::ReadCloudHeader(l);  // header only: a block has thousands
      bounds.push_back(h.bounds.value_or(gt::kUnknownBounds));
      counts.push_back(uint64_t(std::max<int64_t>(0, h.points)));  // unknown (PLY...) counts as 0
    }
    std::vector<std::unique_ptr<Camera>> cams;
    for (const SceneImage& im : scene.images) cams.push_back(io::ReadCamera(im.camera_path, scene.crs, im.image_path));
    matching::MatchOptions mo;
    json images = json::object();
    double gt_minutes = 0, match_minutes = 0;
    int64_t jobs = 0;
    for (size_t i = 0; i < scene.images.size(); ++i) {
      const Camera& c = *cams[i];
      const gt::TileChoice choice = gt::ChooseTiles(c, bounds, 16);
      uint64_t points = 0;
      double zlo = 1e300, zhi = -1e300;
      for (int t : choice.used) {
        points += counts[size_t(t)];
        if (bounds[size_t(t)][0] <= bounds[size_t(t)][3])
          zlo = std::min(zlo, bounds[size_t(t)][2]), zhi = std::max(zhi, bounds[size_t(t)][5]);
      }
      const double mpx = double(c.Width()) * c.Height() / 1e6;
      // GT: ~64 bytes per projected point and ~40 per pixel (dense rasters, Delaunay), plus the
      // process; 7.5 s per 10 M points into 24 Mpx measured on 2 cores (docs/gt.md), x3 margin.
      const double gt_mb = 300 + points * 64e-6 + mpx * 40;
      const double gt_min = std::max(1.0, std::ceil(3 * (points / 1e7 * 7.5 + mpx * 0.2) / 60));
      // Match: the matcher's own estimate for a tile (or the image) with the hypotheses its depth
      // range needs against its nearest image; 175 M cells/s measured for NCC on 2 cores.
      const int mw = tw ? std::min(tw + 2 * a.tile_margin + 512, c.Width()) : c.Width();
      const int mh = th ? std::min(th + 2 * a.tile_margin + 512, c.Height()) : c.Height();
      int hyps = 256;
      size_t nearest = i;
      double best = 1e300;
      const auto* pi = dynamic_cast<const PinholeCamera*>(&c);
      for (size_t k = 0; k < cams.size() && pi; ++k) {
        const auto* pk = dynamic_cast<const PinholeCamera*>(cams[k].get());
        if (k == i || !pk) continue;
        const double d = (pk->center() - pi->center()).norm();
        if (d < best) best = d, nearest = k;
      }
      if (pi && nearest != i && zlo < zhi) {
        // Header bounds hold the noise points too: the nearest depth is kept to >= 30 % of the
        // farthest, as an aerial block's relief is.
        const double dmax = std::max(2.0, pi->center().z() - zlo);
        const double dmin = std::clamp(pi->center().z() - zhi, 0.3 * dmax, dmax - 1);
        try {
          hyps = matching::MakeHypotheses(c, {cams[nearest].get()}, dmin, dmax, mo.hypotheses).count;
        } catch (const InputError&) {
          hyps = mo.hypotheses.max_hypotheses;
        }
      }
      const double match_mb = 300 + double(matching::EstimateMatchBytes(mw, mh, a.num_views, hyps, mo)) / 1e6;
      const double cells = double(mw) * mh * hyps * a.num_views * 1.5;  // the pyramid adds a half
      const double match_min = std::max(1.0, std::ceil(3 * cells / 175e6 / 60));
      json e = {{"gt", {{"mem_mb", int64_t(std::ceil(gt_mb))}, {"runtime", int64_t(gt_min)},
                        {"lidar_tiles", choice.used.size()}, {"lidar_points", points}}},
                {"match", {{"mem_mb", int64_t(std::ceil(match_mb))}, {"runtime", int64_t(match_min)},
                           {"hypotheses", hyps}}}};
      const std::vector<std::string> tiles = tw ? TileSpecs(c.Width(), c.Height(), tw, th) : std::vector<std::string>{};
      e["tiles"] = tiles;
      images[scene.images[i].id] = e;
      gt_minutes += gt_min / 3;
      match_minutes += match_min / 3 * std::max<size_t>(1, tiles.size());
      jobs += (has("gt") ? 1 : 0) + (has("match") ? int64_t(std::max<size_t>(1, tiles.size())) : 0) + has("eval");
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
    out << "workflow: " << scene.images.size() << " images, " << jobs << " jobs (" << a.stages << ")"
         << (tw ? StrCat(", tiles of ", tw, " x ", th) : std::string()) << "; expected work "
         << std::setprecision(3) << (gt_minutes + match_minutes) / 60 << " core-hours at " << a.threads
         << " threads per job -> " << (dir / "Snakefile").string() << "\n"
         << "  run: cd " << dir.string() << " && snakemake --cores " << a.threads << "\n";
}

}  // namespace dimkit::apps
