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
//       beside its outline. Visible ground next to a roof edge fails (b) and is kept.
#pragma once

#include <cstdint>
#include <vector>

#include "gt/gt_options.h"
#include "gt/reproject.h"

namespace dimkit::gt {

struct VisibilityPass {
  uint64_t evaluated = 0, removed = 0;
  double seconds = 0;
};

struct VisibilityResult {
  std::vector<uint8_t> keep;  // per projected point: 1 = visible
  std::vector<VisibilityPass> passes;
  uint64_t kept = 0, removed = 0;
};

VisibilityResult FilterVisibility(const ProjectedPoints& points, const VisibilityOptions& options);

// The decision for one point, given its neighbours' ranges and image offsets (exposed for unit
// tests on hand-made neighbourhoods). Returns true when the point is hidden.
bool IsHidden(float range, const std::vector<float>& neighbour_range,
              const std::vector<float>& du, const std::vector<float>& dv,
              const VisibilityOptions& options);

}  // namespace dimkit::gt
