// The paper's claims as the demo states them: yes, partly or no, with the numbers.
#include <gtest/gtest.h>

#include "eval/orderings.h"

namespace dimkit::eval {
namespace {

bool Says(const ReportSection& s, const std::string& text) {
  for (const std::string& p : s.paragraphs)
    if (p.find(text) != std::string::npos) return true;
  return false;
}

TEST(PaperOrderings, StatesEachClaimWithItsNumbers) {
  const std::vector<MethodRun> runs = {
      {"ncc", "NCC", 2, 50.0},          {"ncc", "NCC", 3, 55.0},
      {"cosine_epipolar", "cosine", 2, 52.0}, {"cosine_epipolar", "cosine", 3, 54.0},
      {"late_ncc", "late", 3, 56.0},
  };
  const ReportSection s = PaperOrderings(runs, {2, 3});
  EXPECT_TRUE(Says(s, "More views, better D_3xGSD (NCC): yes - 2 views 50.0 %, 3 views 55.0 %."));
  EXPECT_TRUE(Says(s, "Learned >= NCC (learned cosine with the epipolar prior vs NCC): partly (1 of 2 view counts)"));
  EXPECT_TRUE(Says(s, "Early >= late fusion (NCC, multi-view sweep vs fused pairwise stereo): no (0 of 1"));
  // Claims without runs are left out.
  EXPECT_FALSE(Says(s, "MLP"));
  EXPECT_FALSE(Says(s, "homography"));
}

}  // namespace
}  // namespace dimkit::eval
