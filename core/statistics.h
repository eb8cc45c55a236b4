// Robust statistics shared by eval's metrics and gt's quality figures, so that both report the
// same NMAD for the same errors.
#pragma once

#include <vector>

namespace dimkit {

// The median (the mean of the two middle values for an even count); reorders *v. NaN for none.
double MedianInPlace(std::vector<float>* v);

// 1.4826 x the median absolute deviation from the median (metrics.md's NMAD); NaN for none.
double Nmad(std::vector<float> errors);

}  // namespace dimkit
