#include "eval/orderings.h"

#include <iomanip>
#include <sstream>

#include "core/error.h"

namespace dimkit::eval {
namespace {

std::string Fixed(double v, int d) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(d) << v;
  return s.str();
}

}  // namespace

ReportSection PaperOrderings(const std::vector<MethodRun>& runs, const std::vector<int>& view_counts) {
  auto find = [&](const std::string& name, int n) -> const MethodRun* {
    for (const MethodRun& r : runs)
      if (r.name == name && r.views == n) return &r;
    return nullptr;
  };
  auto d3 = [](const MethodRun* r) { return r->d3; };

  ReportSection sec{"The paper's orderings, as they fall here", {}, {}, {}};
  // More views, better D_3xGSD.
  for (const std::string& name : {std::string("ncc"), std::string("cosine_epipolar")}) {
    std::string line;
    bool rising = true;
    double prev = -1;
    int count = 0;
    for (int n : view_counts)
      if (const MethodRun* r = find(name, n)) {
        const double v = d3(r);
        line += StrCat(count++ ? ", " : "", n, " views ", Fixed(v, 1), " %");
        rising &= v > prev;
        prev = v;
      }
    if (count > 1)
      sec.paragraphs.push_back(StrCat("More views, better D_3xGSD (", find(name, view_counts[0])->method, "): ",
                                      rising ? "yes" : "no", " - ", line, "."));
  }
  auto compare = [&](const std::string& claim, const std::string& a_name, const std::string& b_name) {
    std::string line;
    int holds = 0, total = 0;
    for (int n : view_counts) {
      const MethodRun* x = find(a_name, n);
      const MethodRun* y = find(b_name, n);
      if (!x || !y) continue;
      const double vx = d3(x), vy = d3(y);
      line += StrCat(total ? "; " : "", n, " views ", Fixed(vx, 1), " vs ", Fixed(vy, 1));
      holds += vx >= vy;
      ++total;
    }
    if (total)
      sec.paragraphs.push_back(StrCat(claim, ": ", holds == total ? "yes" : holds ? "partly" : "no", " (", holds,
                                      " of ", total, " view counts) - D_3xGSD % ", line, "."));
  };
  compare("Learned >= NCC (learned cosine with the epipolar prior vs NCC)", "cosine_epipolar", "ncc");
  compare("Learned MLP >= NCC", "mlp_epipolar", "ncc");
  compare("Early >= late fusion (NCC, multi-view sweep vs fused pairwise stereo)", "ncc", "late_ncc");
  compare("Epipolar >= homography + 90 degrees (learned cosine)", "cosine_epipolar", "cosine_homography90");
  sec.paragraphs.push_back(
      "Every matching run is evaluated against dimkit's own GT (corrected cameras), as the paper evaluates "
      "against Lidar GT; the row 'GT (corrected cameras) vs exact truth' gives the GT's own error.");
  return sec;
}

}  // namespace dimkit::eval
