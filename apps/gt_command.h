// `dimkit gt` as a library call, for tests that read its quality figures.
#pragma once

#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "apps/args.h"
#include "gt/quality.h"

namespace dimkit::apps {

using GtQualityList = std::vector<std::pair<std::string, gt::GtQuality>>;

// RunGt, returning each image's quality against the truth (with --report; else empty).
GtQualityList MakeGt(const GtArgs& args, std::ostream& out, std::ostream& err);

}  // namespace dimkit::apps
