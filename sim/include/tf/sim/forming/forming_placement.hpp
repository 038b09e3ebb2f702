#pragma once
// Where the mold goes in the machine, and whether it can be formed at all: the mold is
// translated (never rotated or scaled: the result must overlay the MOLD file) so that its
// base is on the platform top (z = 0) and its x-y bounding box is centred on the sheet.
#include <Eigen/Core>
#include <string_view>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/params.hpp"

namespace tf::sim {

struct MoldPlacement {
  Vertices V;                      // placed mold, metres, base at z = 0, centred on the sheet
  Eigen::Vector3d translation;     // placed = file coordinates + translation
  Eigen::Vector3d size;            // bounding-box extent (metres)
};

// Checks the mold (non-empty, finite, valid indices, no degenerate faces) and the parameters
// (tf::sim::validate), places the mold and checks that it fits inside the clamp frame's free
// area and under the clamp plane when lowered, and that the platform's final lift is
// reachable. Throws tf::sim::Error naming the mold (Mesh::source_path), the item and what to
// change.
MoldPlacement place_mold_for_forming(const Mesh& mold, const Params& params);

// Raise distance of the platform: from the lowered position until the mold's base is at
// clamp plane + mold_final_height (metres).
inline double platform_lift_m(const Params& p) { return (p.chamber_depth_mm + p.mold_final_height_mm) * 1e-3; }

}  // namespace tf::sim
