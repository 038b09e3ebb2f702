#pragma once
// A picture of the formed sheet's thickness over the flat (printed) sheet: each face filled
// with a colour for its thickness (OpenCV's "turbo" map, thin = dark blue, thick = red), the
// clamped border grey, and a legend bar labelled in millimetres. OpenCV stays in the .cpp.
#include "tf/sim/forming.hpp"
#include "tf/sim/mesh.hpp"

namespace tf::sim {

// width_px: width of the sheet area of the picture (the legend is added on the right).
Image render_thickness_map(const FormingResult& result, int width_px = 900);

}  // namespace tf::sim
