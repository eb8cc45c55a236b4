// Robust statistics shared by eval's metrics and gt's quality figures, so that both report the
// same NMAD for the same errors.
#pragma once

#include <vector>

namespace dimkit {

// The one median of dimkit: for an even count, the mean of the two middle values (numpy's and
// metrics.md's convention; not the upper or lower middle). Reorders *v in O(n); NaN for none.
// Every median a figure reports goes through here (eval's metrics, the DSM cells, Nuth & Kaab,
// gt's quality, the training pairs' B/H depth, the SIFT range's tolerance).
double MedianInPlace(std::vector<float>* v);
double MedianInPlace(std::vector<double>* v);

// 1.4826 x the median absolute deviation from the median (metrics.md's NMAD), both medians as
// above; NaN for none.
double Nmad(std::vector<float> errors);

}  // namespace dimkit
