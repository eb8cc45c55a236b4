// dimkit_matching: multi-view depth of a reference image after MV-DeepSimNets (geometry priors,
// plane sweep, NCC or learned similarities, SGM, coarse-to-fine). The module has no code yet:
// this header only reserves the namespace and the target, so that the layering
// core <- matching <- apps is in place when the matching issue lands.
#pragma once

namespace dimkit::matching {}
