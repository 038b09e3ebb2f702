#pragma once
// Putting a model on the platform: turn the chosen axis up, scale uniformly to a target size,
// then base at z = 0 and centred on the sheet (x = y = 0, the sheet's centre), and check the
// result against the sheet's forming area (the sheet minus the clamp overlap on each side).
#include <Eigen/Core>
#include <optional>
#include <string>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/params.hpp"

namespace tf::sim {

// Axis of the model that should point up: "z" (no rotation), "y" (Collada, glTF: as assimp
// gives them), "x", or one of them negated ("-y"). Proper rotations only, so windings keep.
// Throws tf::sim::Error for anything else.
Eigen::Matrix3d up_axis_rotation(const std::string& up);

struct PlacementOptions {
  std::string up = "z";
  std::optional<double> fit_m;    // target size, metres; none: keep the model's size
  char fit_axis = 'h';            // 'h': largest horizontal extent (x or y); 'x', 'y', 'z'
};

struct Placement {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 1.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // metres, applied after rotation and scale
  Bounds before;  // of the model as loaded
  Bounds after;   // of the placed model
};

// x' = scale * rotation * x + translation for every vertex of the mesh. Throws tf::sim::Error
// for an empty mesh, non-finite vertices, a non-positive target or a zero extent along the
// fit axis.
Placement place_on_platform(Mesh& mesh, const PlacementOptions& options);

struct SheetFit {
  double usable_x_m = 0, usable_y_m = 0;   // sheet minus clamp overlap on both sides
  double model_x_m = 0, model_y_m = 0, model_z_m = 0;
  double over_x_m = 0, over_y_m = 0;       // how much the model exceeds the usable area (>= 0)
  double over_z_m = 0;                     // how much it exceeds the chamber depth (>= 0)
  bool fits = true;
  double largest_fitting_horizontal_m = 0; // the --fit-mm value (largest horizontal extent) that fits
  std::string message;                     // "" when it fits
};
SheetFit check_sheet_fit(const Bounds& placed, const Params& params);

}  // namespace tf::sim
