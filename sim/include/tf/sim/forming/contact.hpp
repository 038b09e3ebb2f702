#pragma once
// Sheet-vertex contact with the mold and the platform's base plate (paper §3.2 "Contacts").
// Queries are in the MOLD's frame (the placed mold, base at z = 0; the base plate is the
// plane z = 0 of that frame, a rectangle around the mold), so a step's motion of a sheet
// vertex relative to the rising mold is one segment: it is cast as a ray, which cannot
// tunnel through thin features. A vertex is in contact when it comes within `offset` (half
// its interpolated thickness) of a mold or plate triangle: the offset surface. Embree 3 stays
// inside contact.cpp.
#include <Eigen/Core>
#include <memory>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

struct ContactHit {
  bool hit = false;
  double fraction = 0;        // where along the segment a -> b the offset surface is reached, [0, 1]
  Eigen::Vector3d point{0, 0, 0};   // the glued position: on the offset surface (or a if already within)
  bool on_plate = false;      // the base plate rather than the mold
};

class MoldContact {
 public:
  // mold_V / mold_F: the placed mold (metres, any closed or open triangle mesh). The base
  // plate: the rectangle [plate_min, plate_max] in the plane z = 0 (no plate if empty).
  // chamber_walls: the vacuum box's four vertical walls stand on the plate's edges (the
  // platform fills the box). They are vertical and tall, so they are the same surfaces in
  // the rising mold's frame as in the machine's; a sheet vertex that reaches one sticks to
  // it, and no part of the sheet can leave the box except through its open top. A wall
  // catches a vertex where its path crosses the wall's plane, with no thickness offset: the
  // walls stand under the clamp frame's inner edge, where the free sheet begins, and the
  // sheet's thickness there lies along the wall, not towards it. With the offset, a lattice
  // whose first free ring lay within h/2 of the clamp edge glued that ring to the walls at
  // rest, each face squeezed by the push out to the offset, refused down to the smallest step
  // (issue 9: the small machine at 28800 triangles, its first ring 0.47 mm from the edge with
  // a 1 mm sheet, then stopped in the vacuum).
  MoldContact(const Vertices& mold_V, const Faces& mold_F, const Eigen::Vector2d& plate_min,
              const Eigen::Vector2d& plate_max, bool chamber_walls = false);
  ~MoldContact();
  MoldContact(const MoldContact&) = delete;
  MoldContact& operator=(const MoldContact&) = delete;

  // First contact of a point moving from a to b (mold frame) with the offset surfaces at
  // distance `offset` >= 0: along the segment (a ray), then, if the segment reaches none,
  // whether b ends within `offset` of a surface (motion parallel to a surface). The glue point:
  // with project_end, the projection of b onto the offset of the surface the ray met (on the
  // side a is on); otherwise where the segment reaches the offset surface.
  ContactHit first_contact(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double offset,
                           bool project_end = true) const;

  // Whether a ray from `origin` along `direction` (any length > 0) meets a mold or plate
  // triangle within max_distance before any chamber wall: which side of the sheet the mold
  // is on.
  bool ray_hits(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance) const;

  // Distance from p to the nearest mold or plate triangle (not a chamber wall), searched
  // within max_distance (returns +inf beyond); *closest set when found.
  double distance(const Eigen::Vector3d& p, double max_distance, Eigen::Vector3d* closest = nullptr,
                  bool* on_plate = nullptr) const;

 private:
  // Closest point *q to p on the triangles of geometry `geom` that face `from` as its
  // triangle `prim` does, and the unit normal of the offset there on the side of `from`; false
  // when there is none.
  bool project_onto(unsigned geom, unsigned prim, const Eigen::Vector3d& p, const Eigen::Vector3d& from,
                    Eigen::Vector3d* q, Eigen::Vector3d* side_normal) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace tf::sim
