// dimkit demo --quick end to end: the report exists, every number in it equals a fresh
// `dimkit eval` of the same files, commands.sh lists every stage, and the HTML renders in a real
// headless browser (Debian's chromium; skipped with a message when it is absent).
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/report.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(f, line);) {
    std::vector<std::string> row;
    std::string cell;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) row.push_back(cell), cell.clear();
      else cell += c;
    }
    row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

class DemoQuick : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::ScratchDir;
    result_ = new testing::CliResult(testing::RunCli({"demo", "--quick", "--out", dir_->Path("demo")}));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string Out(const std::string& p) { return dir_->Path("demo/" + p); }
  static testing::ScratchDir* dir_;
  static testing::CliResult* result_;
};
testing::ScratchDir* DemoQuick::dir_ = nullptr;
testing::CliResult* DemoQuick::result_ = nullptr;

TEST_F(DemoQuick, ReportNumbersEqualAFreshEval) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  EXPECT_NE(result_->out.find("report.html"), std::string::npos) << result_->out;
  for (const char* f : {"report/report.html", "report/report.md", "report/results.csv", "commands.sh"})
    ASSERT_TRUE(fs::exists(Out(f))) << f;
  const auto rows = ReadCsv(Out("report/results.csv"));
  ASSERT_GE(rows.size(), 4u);  // NCC 2 and 3 views, late fusion, the GT row (+ learned when shipped)
  const auto& head = rows[0];
  auto col = [&](const std::string& name) {
    return int(std::find(head.begin(), head.end(), name) - head.begin());
  };
  const int source = col("source"), d3 = col("d_3"), mae = col("mae"), compl_ = col("completeness");
  ASSERT_LT(d3, int(head.size()));
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto ej = io::ReadJsonFile(rows[i][source]);
    const std::string fresh = dir_->Path("fresh.json");
    const auto r = testing::RunCli({"eval", "--pred", ej["inputs"]["pred"], "--gt", ej["inputs"]["gt"], "--gsd",
                                    std::to_string(ej["gsd"].get<double>()), "--json", fresh});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto m = io::ReadJsonFile(fresh)["metrics"];
    EXPECT_NEAR(std::stod(rows[i][d3]), m["d_3"].get<double>(), 1e-4) << rows[i][0];
    EXPECT_NEAR(std::stod(rows[i][mae]), m["mae"].get<double>(), 1e-6) << rows[i][0];
    EXPECT_NEAR(std::stod(rows[i][compl_]), m["completeness"].get<double>(), 1e-4) << rows[i][0];
  }
  // The orderings are stated with numbers, and the timings are there.
  const std::string md = Slurp(Out("report/report.md"));
  EXPECT_NE(md.find("More views, better D_3xGSD"), std::string::npos);
  EXPECT_NE(md.find("Early >= late fusion"), std::string::npos);
  EXPECT_NE(md.find("Time per stage"), std::string::npos);
  // The DSMs of the 3-view runs against the Lidar's, with their shifts (issue #27): the cameras
  // were corrected on the GCPs, so what is left is well below a cell.
  EXPECT_NE(md.find("DSMs against the Lidar's DSM"), std::string::npos);
  EXPECT_NE(md.find("| NCC, 3 views |"), std::string::npos);
  const auto dsm = io::ReadJsonFile(Out("dsm/3v_ncc.eval.json"));
  EXPECT_LT(std::hypot(dsm["dsm"]["coregistration"]["dx_px"].get<double>(),
                       dsm["dsm"]["coregistration"]["dy_px"].get<double>()),
            0.5);
  EXPECT_LT(dsm["metrics"]["nmad"].get<double>(), 0.5);
  // Every stage's command can be rerun by hand.
  const std::string sh = Slurp(Out("commands.sh"));
  for (const char* c : {" gt ", " coregister ", " match ", " fuse ", " eval ", " dsm "})
    EXPECT_NE(sh.find(c), std::string::npos) << c;
}

// Issue #26: the plots as small multiples (a panel per view count) and the pictures as a grid
// whose captions name run, view count and image.
TEST_F(DemoQuick, ReportShowsRunsAsSmallMultiplesAndAGrid) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string html = Slurp(Out("report/report.html"));
  EXPECT_NE(html.find("class=\"panels\""), std::string::npos);
  for (const char* v : {"views = 2", "views = 3", "views = GT"}) EXPECT_NE(html.find(v), std::string::npos) << v;
  EXPECT_NE(html.find("<table class=\"grid\">"), std::string::npos);
  EXPECT_NE(html.find("NCC, views 3, image v02: error map"), std::string::npos);
  EXPECT_NE(html.find("learned cosine, epipolar, views 2, image v02: hillshade"), std::string::npos);
}

TEST_F(DemoQuick, ReportRendersInHeadlessChromium) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const char* candidates[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser"};
  std::string chromium;
  for (const char* c : candidates)
    if (fs::exists(c)) chromium = c;
  if (chromium.empty()) GTEST_SKIP() << "chromium is absent (apt-get install chromium): not rendering the report";
  // Every embedded picture is a real PNG (a broken data URI would render as a broken image).
  const std::string html = Slurp(Out("report/report.html"));
  int images = 0;
  for (size_t p = html.find("data:image/png;base64,"); p != std::string::npos;
       p = html.find("data:image/png;base64,", p + 1)) {
    ++images;
    EXPECT_EQ(html.substr(p + 22, 8), "iVBORw0K") << "image " << images << " is not a PNG";
  }
  EXPECT_GE(images, 4);
  const std::string shot = dir_->Path("shot.png"), log = dir_->Path("chromium.log");
  const std::string cmd = chromium + " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                          "--disable-background-networking --disable-component-update --disable-sync "
                          "--user-data-dir=" + dir_->Path("profile") + " --enable-logging=stderr --v=0 "
                          "--window-size=1280,2400 --screenshot=" + shot + " file://" + Out("report/report.html") +
                          " > " + log + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << Slurp(log);
  ASSERT_TRUE(fs::exists(shot)) << Slurp(log);
  EXPECT_GT(fs::file_size(shot), 20000u) << "a blank page compresses to almost nothing";
  // Console errors of the page (chromium logs them as CONSOLE lines).
  const std::string l = Slurp(log);
  for (size_t p = l.find("CONSOLE"); p != std::string::npos; p = l.find("CONSOLE", p + 1))
    EXPECT_EQ(l.substr(p, 200).find("rror"), std::string::npos) << l.substr(p, 200);
}

}  // namespace
}  // namespace dimkit
