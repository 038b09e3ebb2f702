#pragma once
// The flat sheet as a triangle mesh: a near-equilateral lattice over the free forming area
// (the sheet minus the clamp frame's overlap on each side), its border vertices clamped.
// Why a lattice of equilateral triangles: the membrane and bending energies are best
// conditioned on well-shaped triangles, and a right-isosceles grid has a preferred diagonal
// that makes a symmetric load give an asymmetric result.
#include <Eigen/Geometry>

#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

// About `target_triangles` triangles over (sheet_width - 2 overlap) x (sheet_length - 2 overlap),
// rows of vertices along x, every other row shifted by half a spacing, the two ends of each
// row on the frame's edge. X_flat: metres, x, y relative to the sheet centre, z = 0.
// Volumes = h0 * flat area, thickness = h0, rest lengths from the flat shape, zero plastic
// strain, hinges with zero rest angle, border vertices kClamped. Throws Error when the free
// area is empty or target_triangles is out of [8, 4'000'000].
Sheet make_sheet(const Params& params, int target_triangles);

// Squared lengths of the three edges of face f at positions V (edge i opposite corner i).
Eigen::Vector3d face_squared_edge_lengths(const Vertices& V, const Faces& F, int f);

// Area of face f at the stacked positions x (3 per vertex, as the solver's): the one formula
// the thickness, the compression barrier's onset test and the gluing-squeeze test share.
inline double face_area(const Faces& F, int f, const Eigen::VectorXd& x) {
  const Eigen::Vector3d a = x.segment<3>(3 * F(f, 0));
  return 0.5 * (x.segment<3>(3 * F(f, 1)) - a).cross(x.segment<3>(3 * F(f, 2)) - a).norm();
}

// Interior edges with their two faces (Sheet::hinges) of an edge-manifold triangle mesh.
std::vector<Hinge> build_hinges(const Faces& F);

}  // namespace tf::sim
