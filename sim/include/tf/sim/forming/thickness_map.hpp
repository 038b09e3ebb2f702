#pragma once
// A picture of the formed sheet's thickness over the flat (printed) sheet: each face filled
// with a colour for its thickness (OpenCV's "turbo" map, thin = dark blue, thick = red), the
// clamped border grey, and a legend bar labelled in millimetres. OpenCV stays in the .cpp.
#include <string>
#include <vector>

#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// The colour bar's range: from the thinnest face up to the thickest, or, when a few faces
// (at most 0.5 %) lie far beyond the rest (more than twice the range of the others), up to
// the thickest of the others; those few are drawn in the top colour and counted in the legend.
struct ThicknessScale {
  double min_mm = 0;
  double top_mm = 0;   // the bar's top
  double max_mm = 0;   // the thickest face
  int clipped_faces = 0;
};
ThicknessScale thickness_scale(const Eigen::VectorXd& thickness_m);

// A region to mark on the map (a web, a fold, a thin wall): its faces hatched in `rgb`
// ([0,1]), ringed, and labelled.
struct ThicknessMark {
  std::vector<int> faces;
  Eigen::Vector3d rgb{1, 0, 1};
  std::string label;  // "" for none
};

// width_px: width of the sheet area of the picture (the legend is added on the right).
Image render_thickness_map(const FormingResult& result, int width_px = 900,
                           const std::vector<ThicknessMark>& marks = {});

}  // namespace tf::sim
