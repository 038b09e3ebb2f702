#pragma once
// Flattening a scanned surface onto the plane (paper §3.3 "preprocessing"): ARAP
// parameterisation (Liu et al. 2008) through CGAL's Surface_mesh_parameterization. CGAL's
// ARAP re-factorises its constant system matrix on every local/global iteration; here the
// solver traits factorise it once and reuse the factors for every iteration (both u and v).
#include <Eigen/Core>
#include <string>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision {

// What kind of surface a triangle mesh is: ARAP (and the measurement) needs one disk.
struct SurfaceTopology {
  int vertices = 0, edges = 0, faces = 0;  // counting only vertices that faces use
  int components = 0;
  int boundary_loops = 0;
  int non_manifold_edges = 0;              // edges with more than two faces
  int euler_characteristic() const { return vertices - edges + faces; }
  bool is_disk() const { return components == 1 && boundary_loops == 1 && non_manifold_edges == 0 && euler_characteristic() == 1; }
};
SurfaceTopology surface_topology(const sim::Faces& F, int num_vertices);

// Throws tf::sim::Error naming `source` and saying what the surface is and what to do (cut a
// closed scan open, fill holes, keep the largest piece) unless it is one disk.
void require_disk(const SurfaceTopology& t, const std::string& source);

struct FlattenOptions {
  int max_iterations = 50;
  double tolerance = 1e-6;  // relative energy change that ends the iterations
  bool factor_once = true;  // false: CGAL's stock solver traits (a factorisation per solve), the baseline
};

struct FlattenResult {
  Eigen::Matrix<double, Eigen::Dynamic, 2> flat;  // per vertex, in the units of the input positions
  int factorisations = 0;                         // of the ARAP system matrix (1 when all went well)
  int solves = 0;                                 // right-hand sides solved with those factors
  double seconds = 0;
};

// ARAP flattening of a disk (vertices not used by any face get (0, 0)). The map keeps the
// faces' orientation: a face counter-clockwise seen from the side its normal points to is
// counter-clockwise in the plane. Throws tf::sim::Error naming `source` when the mesh is not a
// disk or CGAL fails.
FlattenResult flatten_arap(const sim::Vertices& V, const sim::Faces& F, const std::string& source,
                           const FlattenOptions& options = {});

}  // namespace tf::vision
