#include "pipelines/demo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include "core/error.h"
#include "eval/dsm.h"
#include "eval/orderings.h"
#include "eval/report.h"
#include "io/atomic_file.h"
#include "io/cloud_io.h"
#include "io/raster_io.h"
#include "io/scene_io.h"

namespace dimkit::pipelines {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {


struct MatchRun {
  std::string name, method, similarity, prior, fusion;
  int views;
  std::string eval_json;
};

double Metric(const std::string& eval_json, const std::string& key) {
  return io::ReadJsonFile(eval_json)["metrics"].value(key, std::nan(""));
}

}  // namespace

DemoResult RunDemo(const DemoOptions& a, const CommandRunner& run, const Log& log) {
    a.Check();
    std::ostream& out = log.Out();
    const auto t_start = std::chrono::steady_clock::now();
    const fs::path o = fs::absolute(a.out);
    fs::create_directories(o);
    Stages st(o, run, out);
    std::string scene = a.scene;
    if (scene.empty()) {
      const fs::path embedded = fs::path(DIMKIT_SOURCE_DIR) / "data-samples" / "default" / "scene.json";
      if (fs::exists(embedded)) {
        scene = embedded.string();
        out << "demo: the embedded sample " << scene << "\n";
      } else {
        st.Run("synth", "synth", {"synth", "--out", (o / "scene").string()});
        st.Done("synth", "synthetic scene");
        scene = (o / "scene" / "scene.json").string();
      }
    }
    const Scene s = io::ReadScene(scene);
    const fs::path truth = fs::path(scene).parent_path() / "truth";
    DIMKIT_REQUIRE(fs::exists(truth / "depth"), scene, ": the demo needs a synthetic scene with its truth/ folder");
    const std::string gsd = StrCat(s.gsd.value_or(0.08));
    std::string model = a.model;
    if (model.empty()) model = (fs::path(DIMKIT_SOURCE_DIR) / "data-samples" / "models" / "dimkit-small" / "model.json").string();
    const bool have_model = fs::exists(model);

    // ---- GT and co-registration ----------------------------------------------------------
    st.Run("gt-given", "gt_given", {"gt", scene, "--out", (o / "gt-given").string(), "--report", "--truth", truth.string()});
    st.Done("gt-given", "GT on the given cameras");
    const std::string corrected = (o / "corrected" / "scene.json").string();
    st.Run("coregister", "coregister", {"coregister", scene, "--out", corrected, "--report", (o / "corrected").string()});
    st.Done("coregister", "co-registration on the GCPs");
    st.Run("gt", "gt_corrected", {"gt", corrected, "--out", (o / "gt-corrected").string(), "--report", "--truth", truth.string()});
    st.Done("gt", "GT on the corrected cameras");
    std::vector<std::string> gt_runs;
    for (const char* run : {"given", "corrected"})
      for (const auto& im : s.images) {
        const std::string name = StrCat("gt_", run, "_", im.id);
        const std::string j = (o / "eval" / (name + ".json")).string();
        st.Run("eval-gt", "eval_" + name,
               {"eval", "--pred", (o / (std::string("gt-") + run) / im.id / "depth.tif").string(), "--gt",
                (truth / "depth" / (im.id + ".tif")).string(), "--gsd", gsd, "--mask",
                "lidar_seen=" + (truth / "masks" / (im.id + "_lidar_seen.png")).string(), "--label",
                StrCat("GT ", run, " cameras"), "--tag", StrCat("cameras=", run), "--tag", "image=" + im.id,
                "--error-map", (o / "eval" / (name + "_error.png")).string(), "--error-range", "0.5", "--json", j});
        gt_runs.push_back(j);
      }
    st.Done("eval-gt", "eval of the GT against the exact truth");

    // ---- Matching: 2-5 views x similarity x prior, and late fusion ------------------------
    const std::string ref = s.FindImage("v02") >= 0 ? "v02" : s.images[s.images.size() / 2].id;
    const int max_views = std::min<int>(5, int(s.images.size()));
    std::vector<int> view_counts;
    for (int n = 2; n <= (a.quick ? std::min(3, max_views) : max_views); ++n) view_counts.push_back(n);
    const std::string ref_gt = (o / "gt-corrected" / ref / "depth.tif").string();
    std::vector<MatchRun> runs;
    if (!have_model) st.Skip("learned similarities", StrCat("no model at ", model, " (give --model)"));
    for (int n : view_counts) {
      std::vector<MatchRun> todo = {{"ncc", "NCC", "ncc", "none", "early", n, ""}};
      if (have_model) {
        todo.push_back({"cosine_epipolar", "learned cosine, epipolar", "cosine", "epipolar", "early", n, ""});
        if (!a.quick) {
          todo.push_back({"cosine_homography90", "learned cosine, homography + 90", "cosine", "homography", "early", n, ""});
          todo.push_back({"mlp_epipolar", "learned MLP, epipolar", "mlp", "epipolar", "early", n, ""});
        }
      }
      if (n >= 3) todo.push_back({"late_ncc", "late fusion (NCC)", "ncc", "none", "late", n, ""});
      const auto tn = std::chrono::steady_clock::now();
      for (MatchRun& r : todo) {
        const std::string base = (o / "match" / StrCat(r.views, "v_", r.name)).string();
        std::vector<std::string> args = r.fusion == "late"
            ? std::vector<std::string>{"fuse", corrected, "--ref", ref, "--num-views", StrCat(n - 1), "--out", base + ".tif"}
            : std::vector<std::string>{"match", corrected, "--ref", ref, "--num-views", StrCat(n - 1), "--out", base + ".tif"};
        if (r.similarity != "ncc") {
          args.insert(args.end(), {"--similarity", r.similarity, "--model", model, "--prior", r.prior});
          if (r.prior == "homography") args.insert(args.end(), {"--rotate", "90"});
        }
        st.Run(r.fusion == "late" ? "late" : "match-" + r.similarity, StrCat("match_", n, "v_", r.name), args);
        r.eval_json = base + ".eval.json";
        st.Run("eval-match", StrCat("eval_", n, "v_", r.name),
               {"eval", "--pred", base + ".tif", "--gt", ref_gt, "--gsd", gsd, "--label", r.method, "--tag",
                StrCat("views=", n), "--tag", "image=" + ref, "--tag", "similarity=" + r.similarity, "--tag",
                "prior=" + r.prior, "--tag", "fusion=" + r.fusion, "--error-map", base + "_error.png",
                "--error-range", "1.0", "--hillshade", base + "_hillshade.png", "--json", r.eval_json});
        runs.push_back(r);
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - tn).count();
      out << "demo: " << std::left << std::setw(46) << StrCat("match + eval ", ref, ", ", n, " views (", todo.size(), " runs)")
           << std::right << std::setw(8) << Fixed(secs, 1) << " s\n" << std::flush;
    }
    // The GT of the reference against the exact truth, in the same table.
    const std::string gt_ref_eval = (o / "eval" / "gt_reference.json").string();
    st.Run("eval-match", "eval_gt_reference",
           {"eval", "--pred", ref_gt, "--gt", (truth / "depth" / (ref + ".tif")).string(), "--gsd", gsd, "--label",
            "GT (corrected cameras) vs exact truth", "--tag", "views=GT", "--tag", "image=" + ref, "--hillshade",
            (o / "eval" / "gt_reference_hillshade.png").string(), "--error-map",
            (o / "eval" / "gt_reference_error.png").string(), "--error-range", "1.0", "--json", gt_ref_eval});

    // ---- DSMs: the largest view count's NCC and learned depth maps against the Lidar's DSM ----
    // (docs/dsm.md): on the map grid, co-registered, by slope class.
    eval::ReportSection dsm_table{"DSMs against the Lidar's DSM (dimkit dsm, eval --dsm)",
                                  {"Each depth map of the largest view count lifted through its (corrected) camera, "
                                   "median per cell; the Lidar's highest return per cell on the same grid, holes of "
                                   "up to 3 x 3 cells filled. Nuth & Kaab shift: pred(x + dx, y + dy) = lidar(x, y) + dz."},
                                  {"DSM", "dx m", "dy m", "dz m", "NMAD before m", "NMAD after m", "MAE m",
                                   "D_1 %", "completeness %"},
                                  {}};
    if (!s.lidar.empty() && !runs.empty()) {
      // Cells of twice the GSD, but at least 1.5 Lidar point spacings (eval::DsmCellSize), the
      // spacing from the headers' counts and bounds.
      double points = 0, area = 0;
      for (const std::string& f : s.lidar) {
        const io::CloudHeader h = io::ReadCloudHeader(f);
        if (h.points > 0 && h.bounds) {
          points += static_cast<double>(h.points);
          area += ((*h.bounds)[3] - (*h.bounds)[0]) * ((*h.bounds)[4] - (*h.bounds)[1]);
        }
      }
      const double spacing = eval::PointSpacing(points, area);
      const double cell = eval::DsmCellSize(std::stod(gsd), spacing);
      const std::string res = Fixed(cell, 2);
      dsm_table.paragraphs.push_back(StrCat("Grid: ", res, " m cells (twice the GSD, at least 1.5 Lidar point spacings of ",
                                            Fixed(spacing, 2), " m)."));
      std::vector<const MatchRun*> picks;
      for (const MatchRun& r : runs)
        if (r.views == view_counts.back() && r.fusion == "early" && (r.name == "ncc" || r.name == "cosine_epipolar"))
          picks.push_back(&r);
      const std::string lidar_dsm = (o / "dsm" / "lidar.tif").string();
      bool lidar_done = false;
      for (const MatchRun* r : picks) {
        const std::string base = (o / "dsm" / StrCat(r->views, "v_", r->name)).string();
        st.Run("dsm", "dsm_" + r->name,
               {"dsm", (o / "match" / StrCat(r->views, "v_", r->name)).string() + ".tif", "--out", base + ".tif",
                "--resolution", res});
        if (!lidar_done) {
          std::vector<std::string> args = {"dsm", "--lidar"};
          args.insert(args.end(), s.lidar.begin(), s.lidar.end());
          args.insert(args.end(), {"--out", lidar_dsm, "--like", base + ".tif", "--fill", "3"});
          st.Run("dsm", "dsm_lidar", args);
          lidar_done = true;
        }
        st.Run("dsm", "eval_dsm_" + r->name,
               {"eval", "--dsm", "--pred", base + ".tif", "--gt", lidar_dsm, "--label", r->method + " DSM", "--tag",
                StrCat("views=", r->views), "--error-map", base + "_error.png", "--error-range", "1.0", "--diff",
                base + "_diff.tif", "--json", base + ".eval.json"});
        const nlohmann::json j = io::ReadJsonFile(base + ".eval.json");
        const nlohmann::json& c = j["dsm"]["coregistration"];
        const nlohmann::json& m = j["metrics"];
        auto num = [](const nlohmann::json& v, int digits) { return v.is_number() ? Fixed(v.get<double>(), digits) : "-"; };
        dsm_table.rows.push_back({StrCat(r->method, ", ", r->views, " views"), num(c["dx_m"], 3), num(c["dy_m"], 3),
                                  num(c["dz_m"], 3), num(c["nmad_before"], 3), num(c["nmad_after"], 3),
                                  num(m["mae"], 3), num(m["d_1"], 1), num(m["completeness"], 1)});
      }
      if (!picks.empty()) {
        // Their curves and histograms, and the error maps, in a report of their own (metres on
        // the map grid: not comparable with the depth runs' table).
        std::vector<std::string> rep = {"report", "--out", (o / "report-dsm").string(), "--title",
                                        "dimkit demo: DSMs of the matches against the Lidar's DSM"};
        for (const MatchRun* r : picks) rep.push_back((o / "dsm" / StrCat(r->views, "v_", r->name)).string() + ".eval.json");
        st.Run("dsm", "report_dsm", rep);
        st.Done("dsm", StrCat("DSMs of ", picks.size(), " matches against the Lidar's"));
        dsm_table.paragraphs.push_back("Curves, histograms and error maps: " + (o / "report-dsm" / "report.html").string());
      }
    }

    // ---- The paper's orderings, stated with their numbers ---------------------------------
    std::vector<eval::MethodRun> scored;
    for (const MatchRun& r : runs) scored.push_back({r.name, r.method, r.views, Metric(r.eval_json, "d_3")});
    std::vector<eval::ReportSection> sections = {eval::PaperOrderings(scored, view_counts)};
    for (const std::string& s_ : st.Skipped()) sections.front().paragraphs.push_back("Skipped: " + s_);
    if (!dsm_table.rows.empty()) sections.push_back(dsm_table);

    // ---- Report ---------------------------------------------------------------------------
    std::vector<eval::ReportRun> report_runs;
    for (const MatchRun& r : runs) report_runs.push_back({r.eval_json, io::ReadJsonFile(r.eval_json)});
    report_runs.push_back({gt_ref_eval, io::ReadJsonFile(gt_ref_eval)});
    {
      eval::ReportSection t{"Time per stage (seconds, 2 cores)", {}, {"stage", "seconds"}, {}};
      for (const std::string& g : st.Order()) t.rows.push_back({g, Fixed(st.Seconds(g), 1)});
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      t.rows.push_back({"total", Fixed(total, 1)});
      sections.push_back(t);
    }
    eval::ReportOptions ro;
    ro.title = StrCat("dimkit demo: depth of ", ref, " by number of views, similarity, prior and fusion");
    ro.group_by = "views";
    ro.sections = sections;
    const eval::ReportFiles files =
        eval::BuildReport(report_runs, ro, [](const std::string& p) { return io::PngThumbnail(p, 220); });
    const fs::path rep = o / "report";
    {
      // The three files together or not at all, as `dimkit report` writes them.
      io::OutputSet report_files;
      io::WriteTextFile(report_files.File((rep / "report.html").string()), files.html);
      io::WriteTextFile(report_files.File((rep / "report.md").string()), files.markdown);
      io::WriteTextFile(report_files.File((rep / "results.csv").string()), files.csv);
      report_files.Commit();
    }
    // The GT report of the first demo (before / after co-registration), as before.
    std::vector<std::string> gt_rep = {"report", "--out", (o / "report-gt").string(), "--group-by", "image", "--title",
                                       "dimkit demo: Lidar GT against exact truth, before and after co-registration"};
    gt_rep.insert(gt_rep.end(), gt_runs.begin(), gt_runs.end());
    st.Run("report", "report_gt", gt_rep);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    DemoResult r;
    r.report = (rep / "report.html").string();
    r.gt_report = (o / "report-gt" / "report.html").string();
    r.commands = (o / "commands.sh").string();
    r.seconds = total;
    return r;
}

void DemoOptions::Check() const { DIMKIT_REQUIRE(!out.empty(), "--out: required (the demo's folder)"); }

std::string DemoResult::Brief() const {
  return StrCat("demo: done in ", Fixed(seconds, 0), " s. Report: ", report, "\n", "      GT report: ", gt_report,
                "; every command: ", commands, "\n");
}

}  // namespace dimkit::pipelines
