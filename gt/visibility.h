// Stage 2: hidden-point removal after Biasutti et al. 2019, with dimkit's guards (docs/gt.md).
//
// For each point p: N_p = its K nearest neighbours in the image plane (p excluded), dmin/dmax
// the smallest and largest range over N_p and p, V = exp(-(d_p - dmin)^2 / (dmax - dmin)^2),
// and p is removed when V < V_th. Iterated on the survivors.
//
// With the guards on, N_p's range interval leaves out neighbours behind p by more than gap_m:
// they cannot hide p, and a third layer (ground beyond a building) would stretch dmax - dmin
// until a hidden facade point between roof and ground scores as visible.
//
// The score alone erodes every surface: on any neighbourhood without an occlusion its far half
// scores low. dimkit removes p only when, in addition,
//   (a) walking down N_p's sorted ranges from d_p, a step > gap_m ends p's own surface: the
//       points beyond it are the front group (something really is in front),
//   (b) the points in front of that gap surround p in the image plane (their directions from p
//       leave no angular gap >= surround_deg): p lies inside the foreground's image region, not
//       beside its outline. Visible ground next to a roof edge fails (b) and is kept;
//   or (c) a point of that front group lies within near_front_px of p in the image (a nearer
//       surface through p's pixel neighbourhood, even at the foreground's border).
#pragma once

#include <cstdint>
#include <vector>

#include "gt/gt_options.h"
#include "gt/reproject.h"

namespace dimkit::gt {

struct VisibilityPass {
  // evaluated: points decided in this pass (all in the first, then those whose neighbourhood
  // changed); searched: of those, the ones that needed a K-NN search (the rest were settled by
  // the exact pre-test: nothing near enough in front); removed: found hidden.
  uint64_t evaluated = 0, searched = 0, removed = 0;
  double seconds = 0;
};

struct VisibilityResult {
  std::vector<uint8_t> keep;  // per projected point: 1 = visible
  std::vector<VisibilityPass> passes;
  uint64_t kept = 0, removed = 0;
};

VisibilityResult FilterVisibility(const ProjectedPoints& points, const VisibilityOptions& options);

// Reference implementation (tests, small inputs only: O(n^2) per pass): every pass evaluates
// every survivor with brute-force K-NN. FilterVisibility must return the same keep mask and the
// same removed count per pass (neighbour ties aside, which random positions do not have).
VisibilityResult FilterVisibilityReference(const ProjectedPoints& points, const VisibilityOptions& options);

// The decision for one point, given its neighbours' ranges and image offsets (exposed for unit
// tests on hand-made neighbourhoods). Returns true when the point is hidden.
bool IsHidden(float range, const std::vector<float>& neighbour_range,
              const std::vector<float>& du, const std::vector<float>& dv,
              const VisibilityOptions& options);

// Guard (b): whether the directions (x[i], y[i]) from a point, none of them zero, leave no
// angular gap of limit_deg or more between consecutive ones. False for fewer than 3 directions
// or a single one repeated. For limits above 180 degrees (the default 220) in one pass: a gap
// that large exists only when all directions fit in an arc narrower than 180 degrees, so the
// extreme directions relative to any one of them decide.
bool Surrounds(const std::vector<float>& x, const std::vector<float>& y, double limit_deg);
// The same by sorting the directions and testing every gap (reference for tests).
bool SurroundsReference(const std::vector<float>& x, const std::vector<float>& y, double limit_deg);

}  // namespace dimkit::gt
