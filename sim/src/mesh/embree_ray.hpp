#pragma once
// Private to sim/src: one Embree 3 ray, filled from double-precision Eigen vectors, for the
// files that cast rays (contact, inversion, mold ray casts). Embree's rays are single
// precision; callers that need more shift their scene to a local origin first.
#include <embree3/rtcore.h>

#include <Eigen/Core>

namespace tf::sim::detail {

// A ray org + t dir, t in [tnear, tfar] (dir need not be unit: t is in its units), with no hit.
inline RTCRayHit embree_ray(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tnear, double tfar) {
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(org.x());
  rh.ray.org_y = static_cast<float>(org.y());
  rh.ray.org_z = static_cast<float>(org.z());
  rh.ray.dir_x = static_cast<float>(dir.x());
  rh.ray.dir_y = static_cast<float>(dir.y());
  rh.ray.dir_z = static_cast<float>(dir.z());
  rh.ray.tnear = static_cast<float>(tnear);
  rh.ray.tfar = static_cast<float>(tfar);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.ray.id = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace tf::sim::detail
