// The report's plots and pictures: with groups (view counts), small multiples (one panel per
// group, one colour per method in every panel, one legend) and a grid of pictures with one row
// per group and one column per method, every caption naming run, group and image.
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include "eval/report.h"

namespace dimkit::eval {
namespace {

using nlohmann::json;

ReportRun EvalRun(const std::string& label, const std::string& views, double shift) {
  json j = {{"dimkit", "eval"},
            {"label", label},
            {"gsd", 0.1},
            {"tags", {{"views", views}, {"image", "v02"}}},
            {"metrics", {{"mae", 0.1 + shift}, {"sigma", 0.2}, {"nmad", 0.1}, {"completeness", 90}, {"n_evaluated", 100}, {"d_1", 50}}},
            {"histogram", {{"bin_width", 0.025}, {"cumulative", {10 + shift, 40, 90}}, {"counts", {10, 30, 50}}}},
            {"outputs", {{"error_map", label + views + "_error.png"}, {"hillshade", label + views + "_hill.png"}}}};
  return {label + views + ".json", j};
}

size_t Count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(Report, GroupsGiveSmallMultiplesAndAPictureGrid) {
  std::vector<ReportRun> runs;
  for (const char* v : {"2", "3", "4"})
    for (const char* m : {"NCC", "learned cosine"}) runs.push_back(EvalRun(m, v, v[0] - '0'));
  runs.push_back(EvalRun("late fusion", "4", 0));  // a method in one group only
  ReportOptions o;
  o.group_by = "views";
  const std::string html = BuildReport(runs, o, [](const std::string& p) { return "png:" + p; }).html;
  // Two plots (cumulative, histogram) x 3 panels, and a legend above each.
  EXPECT_EQ(Count(html, "<svg xmlns="), 6u);
  EXPECT_EQ(Count(html, "class=\"legend\""), 2u);
  EXPECT_EQ(Count(html, ">views = 2</text>"), 2u);
  // Each method keeps its colour in every panel: one stroke colour per label across panels.
  const std::regex line("<polyline fill=\"none\" stroke=\"(#[0-9a-f]+)\"");
  std::set<std::string> used;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), line); it != std::sregex_iterator(); ++it)
    used.insert((*it)[1]);
  EXPECT_EQ(used.size(), 3u);  // three methods, three colours
  // Picture grid: rows per view count, columns per method; captions with view count and image.
  EXPECT_EQ(Count(html, "<table class=\"grid\">"), 2u);  // error maps, hillshades
  EXPECT_NE(html.find("<th>learned cosine</th>"), std::string::npos);
  EXPECT_NE(html.find("NCC, views 3, image v02: error map"), std::string::npos);
  EXPECT_NE(html.find("late fusion, views 4, image v02: hillshade"), std::string::npos);
  // Row order: the group's rows of the error-map grid are 2, 3, 4.
  const size_t grid = html.find("<table class=\"grid\">");
  EXPECT_LT(html.find("<tr><th>2</th>", grid), html.find("<tr><th>3</th>", grid));
  EXPECT_LT(html.find("<tr><th>3</th>", grid), html.find("<tr><th>4</th>", grid));
}

TEST(Report, WithoutGroupsOnePlotWithItsLegend) {
  std::vector<ReportRun> runs = {EvalRun("NCC", "2", 0), EvalRun("learned cosine", "2", 1)};
  for (auto& r : runs) r.eval["tags"].erase("views");
  const std::string html = BuildReport(runs, ReportOptions(), [](const std::string& p) { return p; }).html;
  EXPECT_EQ(Count(html, "<svg xmlns="), 2u);
  EXPECT_EQ(Count(html, "class=\"legend\""), 0u);
  EXPECT_EQ(Count(html, "<table class=\"grid\">"), 0u);
  EXPECT_NE(html.find("learned cosine, image v02: hillshade"), std::string::npos);
}

}  // namespace
}  // namespace dimkit::eval
