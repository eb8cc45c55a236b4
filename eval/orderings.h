// The claims of MV-DeepSimNets (Chebbi et al.) checked on a set of matching runs, for the demo's
// report: more views give a better D_3xGSD, learned >= NCC, early >= late fusion, the epipolar
// prior >= homography + 90 degrees; each stated yes / partly / no with its numbers.
#pragma once

#include <string>
#include <vector>

#include "eval/report.h"

namespace dimkit::eval {

// One run of the comparison: its name (ncc, cosine_epipolar, mlp_epipolar, cosine_homography90,
// late_ncc), the method as the report names it, its view count and its D_3xGSD (percent).
struct MethodRun {
  std::string name, method;
  int views = 0;
  double d3 = 0;
};

// The section "The paper's orderings, as they fall here"; claims whose runs are missing are left
// out.
ReportSection PaperOrderings(const std::vector<MethodRun>& runs, const std::vector<int>& view_counts);

}  // namespace dimkit::eval
