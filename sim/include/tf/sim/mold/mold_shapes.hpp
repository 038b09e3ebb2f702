#pragma once
// Closed, outward-oriented solids built from parameters: the mold's box, base plate and vent
// cylinders, and the shapes the mold tests and benchmark are made of (analytic volumes and
// areas known; the pyramid is example_molds.hpp's make_pyramid_mold). Positions in metres.
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Axis-aligned box [lo, hi]: 8 vertices, 12 triangles.
Mesh make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// Vertical prism of a regular `segments`-gon around (cx, cy) from z0 to z1. With
// equal_area = true the polygon's circumradius is enlarged so that its area is exactly π r²
// (a vent then removes π r² L, the volume a drilled hole of radius r would).
Mesh make_cylinder(double cx, double cy, double radius, double z0, double z1, int segments,
                   bool equal_area = true);

// Solid of revolution about the z axis: `profile` is a polyline of (r, z) points from the
// axis (r = 0) at the bottom to the axis at the top, r > 0 in between.
Mesh make_revolved(const std::vector<std::pair<double, double>>& profile, int segments);

// A sphere of `rings` latitude bands and `segments` longitudes: 2 (rings - 1) segments faces.
Mesh make_uv_sphere(const Eigen::Vector3d& center, double radius, int rings, int segments);

// A hemisphere dome of radius `radius` on z = 0 (flat base down), its surface modulated by
// bumps of relative `amplitude`; 2 * rings * segments triangles (the base a fan from the centre).
Mesh make_bumpy_dome(double radius, double amplitude, int rings, int segments);

// Concatenates disjoint meshes (no welding).
Mesh concatenate(const std::vector<Mesh>& parts);

// p' = R p + t applied to every vertex (a rotation keeps the orientation of the faces).
Mesh transformed(const Mesh& m, const Eigen::Matrix4d& model_to_out);

}  // namespace tf::sim
