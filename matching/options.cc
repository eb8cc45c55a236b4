#include "matching/options.h"

#include "core/error.h"

namespace dimkit::matching {

std::string ToString(Aggregation a) { return a == Aggregation::kMean ? "mean" : "best-k"; }

Aggregation ParseAggregation(const std::string& s) {
  if (s == "mean") return Aggregation::kMean;
  if (s == "best-k") return Aggregation::kBestK;
  throw InputError(StrCat("--aggregation: expected 'mean' or 'best-k', got '", s, "'"));
}

std::string ToString(SimilarityKind k) {
  return k == SimilarityKind::kNcc ? "ncc" : k == SimilarityKind::kCosine ? "cosine" : "mlp";
}

SimilarityKind ParseSimilarityKind(const std::string& s) {
  if (s == "ncc") return SimilarityKind::kNcc;
  if (s == "cosine") return SimilarityKind::kCosine;
  if (s == "mlp") return SimilarityKind::kMlp;
  throw InputError(StrCat("--similarity: expected ncc, cosine or mlp, got '", s, "'"));
}

std::string ToString(PriorKind p) {
  return p == PriorKind::kNone ? "none" : p == PriorKind::kEpipolar ? "epipolar" : "homography";
}

PriorKind ParsePriorKind(const std::string& s) {
  if (s == "none") return PriorKind::kNone;
  if (s == "epipolar") return PriorKind::kEpipolar;
  if (s == "homography") return PriorKind::kHomography;
  throw InputError(StrCat("--prior: expected epipolar, homography or none, got '", s, "'"));
}

std::string ToString(Rotate r) { return r == Rotate::kAuto ? "auto" : r == Rotate::kNone ? "0" : "90"; }

Rotate ParseRotate(const std::string& s) {
  if (s == "auto") return Rotate::kAuto;
  if (s == "0") return Rotate::kNone;
  if (s == "90") return Rotate::kQuarter;
  throw InputError(StrCat("--rotate: expected auto, 0 or 90, got '", s, "'"));
}

std::string ToString(Blend b) { return b == Blend::kCore ? "core" : "feather"; }

Blend ParseBlend(const std::string& s) {
  if (s == "core") return Blend::kCore;
  if (s == "feather") return Blend::kFeather;
  throw InputError(StrCat("--blend: expected core or feather, got '", s, "'"));
}

void CheckLearnedFromScale(int scale) {
  DIMKIT_REQUIRE(scale >= 1 && (scale & (scale - 1)) == 0,
                 "--learned-from-scale: expected a power of two (1, 2, 4, ...), got ", scale);
}

void SimilarityOptions::Check() const {
  DIMKIT_REQUIRE(!Learned() || !model.empty(), "--similarity ", ToString(kind),
                 " needs --model model.json (see docs/matching.md: converting the published MS-AFF)");
  CheckLearnedFromScale(learned_from_scale);
}

void NccOptions::Check() const {
  DIMKIT_REQUIRE(radius >= 1 && radius <= 15, "--window: expected an odd size from 3 to 31, got ",
                 2 * radius + 1);
  DIMKIT_REQUIRE(min_std >= 0, "--min-std: expected >= 0, got ", min_std);
}

void SweepOptions::Check() const {
  DIMKIT_REQUIRE(best_k >= 1, "--best-k: expected >= 1, got ", best_k);
  DIMKIT_REQUIRE(tile >= 8 && tile <= 1024, "tile: expected 8..1024, got ", tile);
  DIMKIT_REQUIRE(grid_step >= 1 && grid_step <= 256, "--grid-step: expected 1..256, got ", grid_step);
}

void SgmOptions::Check() const {
  DIMKIT_REQUIRE(paths == 8 || paths == 16, "--paths: expected 8 or 16, got ", paths);
  DIMKIT_REQUIRE(p1 >= 0 && p1 <= 1, "--p1: expected a cost in [0, 1], got ", p1);
  DIMKIT_REQUIRE(p2 >= p1 && p2 <= 2, "--p2: expected a cost in [P1, 2], got ", p2);
  DIMKIT_REQUIRE(p2_gamma > 0, "--p2-gamma: expected > 0, got ", p2_gamma);
  DIMKIT_REQUIRE(uniqueness >= 0 && uniqueness < 1, "--uniqueness: expected [0, 1), got ", uniqueness);
}

void CostFilterOptions::Check() const {
  DIMKIT_REQUIRE(radius >= 0 && radius <= 7, "--learned-window: expected an odd size 1..15, got ",
                 2 * radius + 1);
  DIMKIT_REQUIRE(gamma >= 0, "--learned-window-gamma: expected >= 0 (0 = box), got ", gamma);
}

void PyramidOptions::Check() const {
  DIMKIT_REQUIRE(levels >= 1 && levels <= 10, "--levels: expected 1..10, got ", levels);
  DIMKIT_REQUIRE(min_side >= 8, "--min-side: expected >= 8, got ", min_side);
  DIMKIT_REQUIRE(envelope_steps >= 0, "--envelope-steps: expected >= 0, got ", envelope_steps);
  DIMKIT_REQUIRE(envelope_radius >= 0 && envelope_radius <= 64,
                 "--envelope-radius: expected 0..64, got ", envelope_radius);
}

void HypothesisOptions::Check() const {
  DIMKIT_REQUIRE(step_px > 0 && step_px <= 16, "--step-px: expected (0, 16], got ", step_px);
  DIMKIT_REQUIRE(max_hypotheses >= 2, "--max-hypotheses: expected >= 2, got ", max_hypotheses);
}

void MatchOptions::Check() const {
  ncc.Check();
  sweep.Check();
  sgm.Check();
  learned_filter.Check();
  pyramid.Check();
  hypotheses.Check();
}

nlohmann::json MatchOptions::ToJson() const {
  return {
      {"ncc", {{"window", 2 * ncc.radius + 1}, {"min_std", ncc.min_std}}},
      {"sweep", {{"aggregation", ToString(sweep.aggregation)}, {"best_k", sweep.best_k},
                 {"tile", sweep.tile}, {"grid_step", sweep.grid_step}}},
      {"sgm", {{"paths", sgm.paths}, {"p1", sgm.p1}, {"p2", sgm.p2},
               {"adaptive_p2", sgm.adaptive_p2}, {"p2_gamma", sgm.p2_gamma},
               {"uniqueness", sgm.uniqueness}, {"subpixel", sgm.subpixel}}},
      {"learned_window", {{"size", 2 * learned_filter.radius + 1}, {"gamma", learned_filter.gamma}}},
      {"pyramid", {{"levels", pyramid.levels}, {"min_side", pyramid.min_side},
                   {"envelope_steps", pyramid.envelope_steps},
                   {"envelope_radius", pyramid.envelope_radius}}},
      {"hypotheses", {{"step_px", hypotheses.step_px}, {"max_hypotheses", hypotheses.max_hypotheses}}},
      {"lr_tolerance", lr_tolerance},
      {"fill_holes", fill_holes},
  };
}

}  // namespace dimkit::matching
