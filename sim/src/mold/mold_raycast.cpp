// Embree 3 behind MoldRaycaster (mold_raycast.hpp): one static triangle scene, rays cast in
// parallel with TBB. Embree works in single precision; positions are shifted to the mesh's
// centre first so that float rounding stays near 1e-7 of the model's size, not of its offset.
#include "tf/sim/mold/mold_raycast.hpp"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <limits>
#include <string>

#include "mesh/embree_ray.hpp"
#include "tf/sim/error.hpp"

namespace tf::sim {

struct MoldRaycaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

MoldRaycaster::MoldRaycaster(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("Embree: could not create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  if (mesh.V.rows() > 0) impl_->shift = 0.5 * (mesh.V.colwise().minCoeff() + mesh.V.colwise().maxCoeff()).transpose();
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), static_cast<size_t>(mesh.V.rows())));
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), static_cast<size_t>(mesh.F.rows())));
  if (!v || !f) {
    rtcReleaseGeometry(geom);
    throw Error("Embree: out of memory for a mesh of " + std::to_string(mesh.F.rows()) + " faces");
  }
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(mesh.V(i, k) - impl_->shift[k]);
  }
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int idx = mesh.F(i, k);
      if (idx < 0 || idx >= mesh.V.rows()) {
        rtcReleaseGeometry(geom);
        throw Error((mesh.source_path.empty() ? std::string("model") : mesh.source_path) + ": face " + std::to_string(i) +
                    " references missing vertex " + std::to_string(idx));
      }
      f[3 * i + k] = static_cast<unsigned>(idx);
    }
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) throw Error("Embree: building the ray-casting scene failed");
}

MoldRaycaster::~MoldRaycaster() = default;

std::vector<double> MoldRaycaster::first_hits(const std::vector<Eigen::Vector3d>& origins, const Eigen::Vector3d& dir,
                                              double t_near, std::vector<int>* hit_face) const {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> t(origins.size(), inf);
  if (hit_face) hit_face->assign(origins.size(), -1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, origins.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d o = origins[i] - impl_->shift;
      RTCRayHit rh = detail::embree_ray(o, dir, t_near, std::numeric_limits<float>::infinity());
      rtcIntersect1(impl_->scene, &ctx, &rh);
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        t[i] = rh.ray.tfar;
        if (hit_face) (*hit_face)[i] = static_cast<int>(rh.hit.primID);
      }
    }
  });
  return t;
}

}  // namespace tf::sim
