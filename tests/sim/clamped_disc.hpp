#pragma once
// A circular sheet of radius a clamped at its rim, for the inflation tests: the simulation's
// lattice over a square of side 2 a + 10 mm, every vertex at r >= a clamped, and the clamped
// vertices next to the free disc moved radially onto r = a (rest shape and volume of their faces
// recomputed), so the clamped boundary is the circle and not a jagged polygon around it (which
// made the disc about 1 mm wider).
#include <Eigen/Geometry>
#include <vector>

#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"
#include "tf/sim/params.hpp"

namespace tf::sim::test {

struct ClampedDisc {
  Sheet sheet;
  std::vector<bool> fixed;  // true on the clamped vertices (state kClamped), false inside
};

inline ClampedDisc make_clamped_disc(double a, int triangles, const Params& p) {
  Params q = p;
  q.sheet_width_mm = q.sheet_length_mm = 2 * a * 1e3 + 10;
  q.clamp_overlap_mm = 0;
  ClampedDisc d{make_sheet(q, triangles), {}};
  Sheet& s = d.sheet;
  d.fixed.resize(s.num_vertices());
  for (int v = 0; v < s.num_vertices(); ++v) d.fixed[v] = s.X_flat.row(v).head<2>().norm() >= a - 1e-12;
  std::vector<bool> ring(s.num_vertices(), false);
  for (int f = 0; f < s.num_faces(); ++f) {
    bool any_free = false;
    for (int k = 0; k < 3; ++k) any_free |= !d.fixed[s.F(f, k)];
    for (int k = 0; k < 3; ++k) ring[s.F(f, k)] = ring[s.F(f, k)] || (any_free && d.fixed[s.F(f, k)]);
  }
  for (int v = 0; v < s.num_vertices(); ++v)
    if (ring[v]) s.X_flat.row(v).head<2>() *= a / s.X_flat.row(v).head<2>().norm();
  const double h0 = q.sheet_thickness_mm * 1e-3;
  for (int f = 0; f < s.num_faces(); ++f) {
    const Eigen::Vector3d x0 = s.X_flat.row(s.F(f, 0)), x1 = s.X_flat.row(s.F(f, 1)), x2 = s.X_flat.row(s.F(f, 2));
    s.rest_sq_len.row(f) = squared_edge_lengths(x0, x1, x2).transpose();
    s.volume[f] = h0 * 0.5 * (x1 - x0).cross(x2 - x0).norm();
    s.thickness[f] = h0;
  }
  for (int v = 0; v < s.num_vertices(); ++v) s.state[v] = d.fixed[v] ? VertexState::kClamped : VertexState::kFree;
  return d;
}

}  // namespace tf::sim::test
