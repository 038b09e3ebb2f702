#include "tf/sim/forming/contact.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>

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
    unsigned only_geom = RTC_INVALID_GEOMETRY_ID;  // search this geometry only (invalid: all)
    // With side != 0, only triangles that `from` sees on that side of their orientation.
    Eigen::Vector3d from{0, 0, 0};
    int side = 0;
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d closest{0, 0, 0};
    unsigned geom = RTC_INVALID_GEOMETRY_ID;
    unsigned prim = RTC_INVALID_GEOMETRY_ID;
    unsigned skip_geom = RTC_INVALID_GEOMETRY_ID;  // never this geometry (invalid: none)
  };

  static bool point_query(RTCPointQueryFunctionArguments* args) {
    auto* st = static_cast<QueryState*>(args->userPtr);
    if (st->only_geom != RTC_INVALID_GEOMETRY_ID && args->geomID != st->only_geom) return false;
    if (st->skip_geom != RTC_INVALID_GEOMETRY_ID && args->geomID == st->skip_geom) return false;
    const Vertices& Vg = st->impl->V[args->geomID];
    const Faces& Fg = st->impl->F[args->geomID];
    const unsigned f = args->primID;
    const Eigen::Vector3d v0 = Vg.row(Fg(f, 0)).transpose(), v1 = Vg.row(Fg(f, 1)).transpose(),
                          v2 = Vg.row(Fg(f, 2)).transpose();
    const Eigen::Vector3d q = closest_point_on_triangle(st->p, v0, v1, v2);
    if (st->side != 0 && ((st->from - q).dot((v1 - v0).cross(v2 - v0)) > 0 ? 1 : -1) != st->side) return false;
    const double d = (q - st->p).norm();
    if (d < st->best) {
      st->best = d;
      st->closest = q;
      st->geom = args->geomID;
      st->prim = f;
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
  st.skip_geom = impl_->wall_geom;  // the mold and the plate: the walls have no offset (first_contact)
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

bool MoldContact::project_onto(unsigned geom, unsigned prim, const Eigen::Vector3d& p, const Eigen::Vector3d& from,
                               Eigen::Vector3d* q, Eigen::Vector3d* side_normal) const {
  // The side of the hit triangle `from` is on: a geometry is consistently oriented, so the
  // triangles facing `from` the same way are the surface it approached (not, say, the far
  // face of a wall thinner than the offset).
  const Vertices& Vh = impl_->V[geom];
  const Faces& Fh = impl_->F[geom];
  const Eigen::Vector3d h0 = Vh.row(Fh(prim, 0)), h1 = Vh.row(Fh(prim, 1)), h2 = Vh.row(Fh(prim, 2));
  const int side = (from - h0).dot((h1 - h0).cross(h2 - h0)) > 0 ? 1 : -1;
  RTCPointQuery pq;
  pq.x = static_cast<float>(p.x());
  pq.y = static_cast<float>(p.y());
  pq.z = static_cast<float>(p.z());
  pq.time = 0;
  pq.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  Impl::QueryState st{impl_.get(), p, geom, from, side};
  rtcPointQuery(impl_->scene, &pq, &ctx, &Impl::point_query, &st);
  if (st.geom == RTC_INVALID_GEOMETRY_ID) return false;
  const Vertices& V = impl_->V[st.geom];
  const Faces& F = impl_->F[st.geom];
  const Eigen::Vector3d v0 = V.row(F(st.prim, 0)), v1 = V.row(F(st.prim, 1)), v2 = V.row(F(st.prim, 2));
  Eigen::Vector3d n = (v1 - v0).cross(v2 - v0);
  if (!(n.norm() > 0)) return false;
  n.normalize();
  if (n.dot(from - st.closest) < 0) n = -n;  // the side the vertex came from
  *q = st.closest;
  // Off a face's interior (an edge or a corner of the mold), the offset surface is round: the
  // direction from the closest point to p when p is on the near side.
  const Eigen::Vector3d d = p - st.closest;
  *side_normal = (d.dot(n) > 0 && d.norm() > 1e-12) ? Eigen::Vector3d(d.normalized()) : n;
  return true;
}

ContactHit MoldContact::first_contact(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double offset,
                                      bool project_end) const {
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
      // A chamber wall is met at its plane: the sheet's thickness lies along it, not towards
      // it (contact.hpp).
      const double off = rh.hit.geomID == impl_->wall_geom ? 0.0 : offset;
      Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      const double c = std::max(kMinCos, std::abs(n.normalized().dot(dir)));
      const double s = std::max(0.0, static_cast<double>(rh.ray.tfar) - off / c);
      if (s <= len) {
        h.hit = true;
        h.fraction = s / len;
        h.point = a + s * dir;
        h.on_plate = rh.hit.geomID == impl_->plate_geom;
        if (project_end) {
          // The ray chose the surface; the vertex glues where its end-of-step position
          // projects onto that surface's offset, on the side it came from. Gluing at each
          // path's own crossing put neighbours closer than their spacing wherever paths
          // converge (creases, oblique walls) and crushed the faces between them (issue 9).
          Eigen::Vector3d q, nq;
          if (project_onto(rh.hit.geomID, rh.hit.primID, b, a, &q, &nq)) h.point = q + off * nq;
        }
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
