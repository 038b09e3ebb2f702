#pragma once
// The trim line: where the formed part meets the base plate (or any height on the part), as
// closed loops on the flat sheet, so that it can be printed as a thin cut line and written as
// an SVG path for a cutter. It is the level set {formed z = plate_z + height} of the formed
// sheet, found per sheet triangle (marching triangles, linear along edges) and carried to the
// flat sheet through the same barycentric correspondence the print uses, so the printed line
// lands on the formed sheet at that height.
//
// Which loops: each loop is oriented with the raised sheet on its left. A part's outline (the
// sheet raised inside) runs counter-clockwise on the flat sheet; the outline of a hole in a
// part (a pit that goes down to the plate) runs clockwise inside a counter-clockwise one. The
// clockwise loop around everything, where the sheet comes down from the clamp frame to the
// plate near the vacuum box walls, is not a part's and is left out, as are open pieces that
// run into the sheet's border.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "tf/sim/print/invert.hpp"

namespace tf::sim {

struct TrimLoop {
  std::vector<Eigen::Vector2d> flat_mm;   // closed: the last point joins the first
  std::vector<Eigen::Vector3d> formed_m;  // the same points on the formed sheet
  bool hole = false;                      // clockwise: a hole's outline inside a part
};

struct TrimLine {
  std::vector<TrimLoop> loops;
  double level_z_m = 0;       // plate_z + height
  double flat_length_mm = 0;  // on the flat sheet (the printed line)
  double formed_length_mm = 0;
  int dropped_pieces = 0;     // open pieces and the outer loop, left out
};

// plate_z_m: the base plate's height in the sheet's coordinates (the placed model's lowest z);
// height_m > 0 above it. Throws tf::sim::Error for an inconsistent sheet or height <= 0.
TrimLine trim_line(const SheetCorrespondence& sheet, double plate_z_m, double height_m);

// SVG of the loops on the flat sheet seen from above (unmirrored), in millimetres: the page is
// the sheet (width x length), origin at its top-left corner (the -x, +y corner), y down; one
// <path> per loop in the group "trim", the sheet's outline in the group "sheet". Throws
// tf::sim::Error naming the path when it cannot be written.
void write_trim_svg(const TrimLine& line, double sheet_width_mm, double sheet_length_mm, const std::string& path);

}  // namespace tf::sim
