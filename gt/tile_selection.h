// Which Lidar tiles an image needs: a block of 10^4 images and thousands of tiles is streamed
// tile by tile, and each image reads only the tiles whose bounds can hold a point it sees.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/camera.h"

namespace dimkit::gt {

// An axis-aligned box in world metres: min x, y, z, then max x, y, z (a LAS header's bounds).
using Box3 = std::array<double, 6>;
// A file without header bounds (PLY, PCD, XYZ): min > max, never skipped.
constexpr Box3 kUnknownBounds{1, 1, 1, 0, 0, 0};

// True when some point of `box` may project into the image grown by `margin_px`. Conservative:
// never false for a box holding a visible point. The box's value range (pinhole: the depths of
// its corners, clipped in front of the camera; RPC: its heights) bounds the part of the viewing
// volume that matters; that part's world bounds, from the image border unprojected at both ends
// of the range (16 samples per side, so distortion is followed), must meet the box.
bool BoxMeetsImage(const Camera& camera, const Box3& box, double margin_px);

struct TileChoice {
  std::vector<int> used;     // indices into the tiles given, in order
  std::vector<int> skipped;
};
// Tiles whose bounds are unknown (kUnknownBounds, or any min > max) are always used.
TileChoice ChooseTiles(const Camera& camera, const std::vector<Box3>& tiles, double margin_px);

}  // namespace dimkit::gt
