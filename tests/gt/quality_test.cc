// gt::EvaluateGtAgainstTruth on the tiny synthetic scene (sim/, exact truth): the figures must
// say what the GT's construction guarantees, and tell the z-buffer peer apart.
#include "gt/quality.h"

#include <gtest/gtest.h>

#include "core/point_cloud.h"
#include "gt/pipeline.h"
#include "io/scene_io.h"
#include "sim/synth_options.h"
#include "sim/synthetic_scene.h"

namespace dimkit::gt {
namespace {

TEST(GtQuality, ScoresTheGtOfTheTrueCameraAgainstItsTruth) {
  const sim::SynthOptions o =
      sim::SynthOptionsFromJson(io::ReadJsonFile(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json"), "tiny");
  const sim::SyntheticScene s = sim::GenerateSyntheticScene(o);
  ASSERT_GE(s.views.size(), 2u);
  std::vector<std::pair<std::string, GtQuality>> all;
  for (size_t k = 0; k < 2; ++k) {
    const sim::SyntheticView& v = s.views[k];
    MemoryPointStream lidar(&s.lidar);
    const GtOptions options;
    const ImageGt g = ComputeImageGt(&lidar, *v.true_camera, options, /*keep_xyz=*/true);
    const GtQuality q = EvaluateGtAgainstTruth(g, *v.true_camera, {v.true_camera.get(), &v.depth, &v.lidar_seen}, options);
    SCOPED_TRACE(v.id);
    EXPECT_GT(q.hidden, 0);
    EXPECT_GE(q.HiddenRemovedPct(), 80);
    EXPECT_GE(q.VisibleKeptPct(), 80);
    EXPECT_LT(q.dense.nmad_m, 0.1);
    EXPECT_GT(q.dense.coverage_pct, 85);
    // The naive z-buffer keeps hidden points the filter removed.
    EXPECT_GT(q.zbuffer_hidden, q.sparse_hidden);
    EXPECT_LE(q.dense.over_half_m_pct, q.zbuffer_dense.over_half_m_pct);
    EXPECT_FALSE(q.rpc);
    all.emplace_back(v.id, q);
  }
  const std::string md = QualityReportMarkdown(all);
  EXPECT_NE(md.find(s.views[0].id), std::string::npos);
  EXPECT_EQ(QualityReportJson(all).size(), 2u) << QualityReportJson(all).dump();
}

}  // namespace
}  // namespace dimkit::gt
