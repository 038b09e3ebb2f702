#pragma once
// Straight-line ray casts against a model for the mold code (vent low points from a height
// field seen from above, undercut occlusion from rays straight up). Embree stays inside
// sim/src/mold/mold_raycast.cpp; this header is Embree-free.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

class MoldRaycaster {
 public:
  explicit MoldRaycaster(const Mesh& mesh);  // builds the BVH once; throws tf::sim::Error
  ~MoldRaycaster();
  MoldRaycaster(const MoldRaycaster&) = delete;
  MoldRaycaster& operator=(const MoldRaycaster&) = delete;

  // For each origin, the distance along `dir` (unit) to the first hit beyond t_near, or +inf.
  // When `hit_face` is given it receives the face index hit (-1 for none).
  std::vector<double> first_hits(const std::vector<Eigen::Vector3d>& origins, const Eigen::Vector3d& dir,
                                 double t_near, std::vector<int>* hit_face = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tf::sim
