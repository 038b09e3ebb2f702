#pragma once
// The CGAL half of mold generation, behind a CGAL-free interface: everything here is
// implemented in sim/src/mold/mold_boolean.cpp, the one translation unit that includes CGAL
// (CGAL is slow to compile; keep it out of every header).
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/progress.hpp"

namespace tf::sim {

// What is wrong with a mesh as a solid, as CGAL PMP sees it.
struct SolidDefects {
  int duplicate_or_degenerate = 0;  // polygon-soup repairs (duplicate points, degenerate polygons)
  int degenerate_faces = 0;         // zero-area faces
  int border_edges = 0;             // edges with one face: the surface is open
  int holes = 0;                    // border cycles
  int non_manifold_vertices = 0;
  bool self_intersecting = false;
  bool closed = false;
  bool bounds_volume = false;       // closed, no self-intersection, consistently oriented
  std::string summary() const;      // "3 holes (41 border edges), self-intersecting"
};

SolidDefects diagnose_solid(const Mesh& mesh);

struct SolidRepairOptions {
  bool repair = true;        // false: refuse any defect with a tf::sim::Error
  int max_hole_edges = 200;  // larger holes are refused even when repairing
};

// A closed, outward-oriented, self-intersection-free copy of `mesh` (geometry only: UVs and
// materials are dropped). `what` names the mesh in messages (its file). What was changed is
// appended to `repairs`. Throws tf::sim::Error naming the defect and what to do.
Mesh prepare_solid(const Mesh& mesh, const std::string& what, const SolidRepairOptions& options,
                   std::vector<std::string>& repairs);

// Corefinement booleans of two closed solids (exact predicates). Throw tf::sim::Error when
// CGAL cannot produce a valid solid. `stage` names the progress stage.
Mesh solid_difference(const Mesh& a, const Mesh& b, const ProgressFn& progress = {},
                      const std::string& stage = "boolean difference");
Mesh solid_union(const Mesh& a, const Mesh& b, const ProgressFn& progress = {},
                 const std::string& stage = "boolean union");

// What keeps `mesh` (as given, vertices shared by index) from being a valid solid: not an
// oriented manifold, open, self-intersecting, not bounding a volume. Empty when it is one.
std::vector<std::string> solid_problems(const Mesh& mesh);

// CGAL's is_closed and does_bound_a_volume on the mesh as given (after welding its
// vertices by index: the mesh must share vertices between faces).
bool is_closed_solid(const Mesh& mesh);

}  // namespace tf::sim
