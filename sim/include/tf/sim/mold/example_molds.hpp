#pragma once
// The bundled example molds, generated rather than drawn so their dimensions are exact and
// documented (examples/README.md): closed, manifold, outward-facing triangle meshes standing
// on z = 0, centred on x = y = 0, in metres.
#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Square pyramid (the calibration mold): base side `base_m` on z = 0, apex at `height_m`,
// closed by its two-triangle bottom. 5 vertices, 6 faces.
Mesh make_pyramid_mold(double base_m, double height_m);

// Hemisphere of `radius_m` on z = 0: `segments` around the axis (>= 3), `rings` from the
// equator to the pole (>= 1), closed by a fan bottom disk around a centre vertex.
// segments * rings + 2 vertices, 2 * segments * rings faces.
Mesh make_hemisphere_mold(double radius_m, int segments, int rings);

}  // namespace tf::sim
