#pragma once
// A triangle mesh as an Embree 3 scene, owned (device, scene) and released together: the
// inversion's two ray queries (sheet -> model per print pixel, model -> sheet per face).
#include <embree3/rtcore.h>

#include <limits>
#include <string>

#include "mesh/embree_ray.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim::detail {

class TriangleScene {
 public:
  TriangleScene(const Vertices& V, const Faces& F) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), V.rows()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), F.rows()));
    if (!vb || !ib) {
      rtcReleaseGeometry(g);
      release();
      throw Error("Embree: cannot allocate geometry buffers for " + std::to_string(F.rows()) + " triangles");
    }
    // Positions relative to an origin near the mesh keep float precision at ~1e-7 of its size.
    origin_ = V.rows() ? Eigen::Vector3d(V.colwise().mean().transpose()) : Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(V(i, k) - origin_(k));
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) ib[3 * f + k] = static_cast<unsigned>(F(f, k));
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene_);
  }
  ~TriangleScene() { release(); }
  TriangleScene(const TriangleScene&) = delete;
  TriangleScene& operator=(const TriangleScene&) = delete;

  struct Hit {
    int face = -1;
    double b1 = 0, b2 = 0;  // point = (1-b1-b2) v0 + b1 v1 + b2 v2
    double t = 0;
  };
  // First hit of the ray org + t dir, t in [0, tfar] (dir need not be unit: t in its units).
  Hit intersect(const Eigen::Vector3d& org, const Eigen::Vector3d& dir, double tfar) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit rh = embree_ray(org - origin_, dir, 0, tfar);
    rtcIntersect1(scene_, &ctx, &rh);
    Hit h;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
    h.face = static_cast<int>(rh.hit.primID);
    h.b1 = rh.hit.u;
    h.b2 = rh.hit.v;
    h.t = rh.ray.tfar;
    return h;
  }

 private:
  void release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
  }
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  Eigen::Vector3d origin_{0, 0, 0};
};

}  // namespace tf::sim::detail
