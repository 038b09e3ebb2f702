#include "tf/sim/forming/contact.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "mesh/embree_ray.hpp"
#include "tf/sim/error.hpp"

namespace tf::sim {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct MoldContact::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  // Double-precision copies for exact closest points (Embree's BVH is single precision).
  std::vector<Vertices> V;   // per geometry id
  std::vector<Faces> F;
  unsigned plate_geom = RTC_INVALID_GEOMETRY_ID;
  unsigned wall_geom = RTC_INVALID_GEOMETRY_ID;

  void add(const Vertices& Vg, const Faces& Fg) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), Vg.rows()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), Fg.rows()));
    for (Eigen::Index i = 0; i < Vg.rows(); ++i)
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(Vg(i, k));
    for (Eigen::Index f = 0; f < Fg.rows(); ++f)
      for (int k = 0; k < 3; ++k) ib[3 * f + k] = static_cast<unsigned>(Fg(f, k));
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    if (id >= V.size()) {
      V.resize(id + 1);
      F.resize(id + 1);
    }
    V[id] = Vg;
    F[id] = Fg;
  }

  struct QueryState {
    const Impl* impl;
    Eigen::Vector3d p;
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d closest{0, 0, 0};
    unsigned geom = RTC_INVALID_GEOMETRY_ID;
  };

  static bool point_query(RTCPointQueryFunctionArguments* args) {
    auto* st = static_cast<QueryState*>(args->userPtr);
    const Vertices& Vg = st->impl->V[args->geomID];
    const Faces& Fg = st->impl->F[args->geomID];
    const unsigned f = args->primID;
    const Eigen::Vector3d q = closest_point_on_triangle(st->p, Vg.row(Fg(f, 0)).transpose(),
                                                        Vg.row(Fg(f, 1)).transpose(), Vg.row(Fg(f, 2)).transpose());
    const double d = (q - st->p).norm();
    if (d < st->best) {
      st->best = d;
      st->closest = q;
      st->geom = args->geomID;
      if (d < args->query->radius) {
        args->query->radius = static_cast<float>(d);
        return true;
      }
    }
    return false;
  }
};

MoldContact::MoldContact(const Vertices& mold_V, const Faces& mold_F, const Eigen::Vector2d& plate_min,
                         const Eigen::Vector2d& plate_max, bool chamber_walls)
    : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("contact: Embree could not create a device (error " +
                                  std::to_string(rtcGetDeviceError(nullptr)) + ")");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  if (mold_F.rows() > 0) impl_->add(mold_V, mold_F);
  if ((plate_max - plate_min).minCoeff() > 0) {
    Vertices P(4, 3);
    P << plate_min.x(), plate_min.y(), 0, plate_max.x(), plate_min.y(), 0, plate_max.x(), plate_max.y(), 0,
        plate_min.x(), plate_max.y(), 0;
    Faces Fp(2, 3);
    Fp << 0, 1, 2, 0, 2, 3;
    impl_->add(P, Fp);
    impl_->plate_geom = static_cast<unsigned>(impl_->V.size() - 1);
    if (chamber_walls) {
      // Tall enough to stay walls over any lift: ten times the plate's larger side each way.
      const double h = 10 * (plate_max - plate_min).maxCoeff();
      const Eigen::Vector2d c[4] = {plate_min, {plate_max.x(), plate_min.y()}, plate_max, {plate_min.x(), plate_max.y()}};
      Vertices Wv(8, 3);
      for (int k = 0; k < 4; ++k) {
        Wv.row(k) << c[k].x(), c[k].y(), -h;
        Wv.row(4 + k) << c[k].x(), c[k].y(), h;
      }
      Faces Wf(8, 3);
      for (int k = 0; k < 4; ++k) {
        const int a = k, b = (k + 1) % 4;
        Wf.row(2 * k) << a, b, 4 + b;
        Wf.row(2 * k + 1) << a, 4 + b, 4 + a;
      }
      impl_->add(Wv, Wf);
      impl_->wall_geom = static_cast<unsigned>(impl_->V.size() - 1);
    }
  }
  rtcCommitScene(impl_->scene);
}

MoldContact::~MoldContact() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

double MoldContact::distance(const Eigen::Vector3d& p, double max_distance, Eigen::Vector3d* closest,
                             bool* on_plate) const {
  RTCPointQuery q;
  q.x = static_cast<float>(p.x());
  q.y = static_cast<float>(p.y());
  q.z = static_cast<float>(p.z());
  q.time = 0;
  // Widen a little for the single-precision BVH bounds; the exact test is in double.
  q.radius = static_cast<float>(max_distance * (1 + 1e-5) + 1e-7);
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  Impl::QueryState st{impl_.get(), p};
  rtcPointQuery(impl_->scene, &q, &ctx, &Impl::point_query, &st);
  if (!(st.best <= max_distance)) return std::numeric_limits<double>::infinity();
  if (closest) *closest = st.closest;
  if (on_plate) *on_plate = st.geom == impl_->plate_geom;
  return st.best;
}

bool MoldContact::ray_hits(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                           double max_distance) const {
  const double len = direction.norm();
  if (!(len > 0) || !std::isfinite(len)) return false;
  const Eigen::Vector3d dir = direction / len;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = detail::embree_ray(origin, dir, 0, max_distance);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  // A wall first: the ray leaves the box before it meets the mold or the plate.
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID && rh.hit.geomID != impl_->wall_geom;
}

ContactHit MoldContact::first_contact(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double offset) const {
  ContactHit h;
  const Eigen::Vector3d d = b - a;
  const double len = d.norm();
  // A surface crossed at angle theta is within `offset` of the path at offset / cos(theta)
  // before the crossing; grazing crossings are capped at 1/cos = 5 (the end-point distance
  // test below catches what that misses).
  constexpr double kMinCos = 0.2;
  if (len > 1e-12) {
    const Eigen::Vector3d dir = d / len;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh = detail::embree_ray(a, dir, 0, len + offset / kMinCos);
    rtcIntersect1(impl_->scene, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      const double c = std::max(kMinCos, std::abs(n.normalized().dot(dir)));
      const double s = std::max(0.0, static_cast<double>(rh.ray.tfar) - offset / c);
      if (s <= len) {
        h.hit = true;
        h.fraction = s / len;
        h.point = a + s * dir;
        h.on_plate = rh.hit.geomID == impl_->plate_geom;
        return h;
      }
    }
  }
  Eigen::Vector3d q;
  bool plate = false;
  const double dist = distance(b, offset, &q, &plate);
  if (dist <= offset) {
    h.hit = true;
    h.fraction = 1;
    // Push b out to the offset surface along the normal direction through q.
    h.point = dist > 1e-12 ? Eigen::Vector3d(q + (b - q) * (offset / dist)) : b;
    h.on_plate = plate;
  }
  return h;
}

}  // namespace tf::sim
