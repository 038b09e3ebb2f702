// The undercut report (mold.hpp): what a sheet coming down from above cannot reach, or would
// lock the formed part on. A face is an undercut when it faces down (an overhang's underside)
// or when a ray straight up from its centroid meets the model (it lies under an overhang).
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/mold_raycast.hpp"
#include "tf/sim/print/render.hpp"

namespace tf::sim {

UndercutReport find_undercuts(const Mesh& model, const UndercutOptions& o) {
  UndercutReport r;
  const Eigen::Index nf = model.F.rows();
  r.face_class.assign(static_cast<size_t>(nf), SurfaceClass::reachable);
  if (nf == 0) return r;
  const double deg = std::numbers::pi / 180.0;
  const double wall_sin = std::sin(o.wall_tolerance_deg * deg);
  const double draft_sin = std::sin(o.min_draft_deg * deg);
  const double base_tol = o.base_tolerance_mm * 1e-3;
  const Bounds b = bounds(model.V);
  // Rays start a hair outside the face so that they never hit the face they leave from.
  const double eps = std::max(1e-9, 1e-5 * b.size().norm());

  std::vector<Eigen::Vector3d> normals(static_cast<size_t>(nf));
  std::vector<double> area(static_cast<size_t>(nf));
  std::vector<Eigen::Vector3d> origins;
  std::vector<int> ray_face;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d p0 = model.V.row(model.F(f, 0)), p1 = model.V.row(model.F(f, 1)), p2 = model.V.row(model.F(f, 2));
    const Eigen::Vector3d c = (p1 - p0).cross(p2 - p0);
    const double len = c.norm();
    area[f] = 0.5 * len * 1e6;  // mm²
    if (len <= 0) continue;     // zero-area faces are nothing to reach
    const Eigen::Vector3d n = c / len;
    normals[f] = n;
    const bool on_base = std::abs(p0.z()) <= base_tol && std::abs(p1.z()) <= base_tol && std::abs(p2.z()) <= base_tol;
    if (on_base && n.z() < 0) {
      r.face_class[f] = SurfaceClass::base;
    } else if (n.z() < -wall_sin) {
      r.face_class[f] = SurfaceClass::facing_down;
    } else {
      origins.push_back((p0 + p1 + p2) / 3.0 + eps * n);
      ray_face.push_back(static_cast<int>(f));
    }
  }
  if (!origins.empty()) {
    MoldRaycaster rc(model);
    const std::vector<double> t = rc.first_hits(origins, Eigen::Vector3d(0, 0, 1), 0.0);
    for (size_t k = 0; k < t.size(); ++k) {
      if (std::isfinite(t[k])) r.face_class[ray_face[k]] = SurfaceClass::occluded;
    }
  }
  for (Eigen::Index f = 0; f < nf; ++f) {
    switch (r.face_class[f]) {
      case SurfaceClass::base:
        r.base_area_mm2 += area[f];
        break;
      case SurfaceClass::facing_down:
        r.facing_down_area_mm2 += area[f];
        r.faces.push_back(static_cast<int>(f));
        break;
      case SurfaceClass::occluded:
        r.occluded_area_mm2 += area[f];
        r.faces.push_back(static_cast<int>(f));
        break;
      case SurfaceClass::reachable:
        r.reachable_area_mm2 += area[f];
        if (area[f] > 0 && std::abs(normals[f].z()) < draft_sin) {
          r.zero_draft_area_mm2 += area[f];
          r.zero_draft_faces.push_back(static_cast<int>(f));
        }
        break;
    }
  }
  r.undercut_area_mm2 = r.facing_down_area_mm2 + r.occluded_area_mm2;
  r.undercut_faces = static_cast<int>(r.faces.size());
  return r;
}

void write_undercut_png(const Mesh& model, const UndercutReport& report, const std::string& path, int width_px,
                        int height_px) {
  if (report.face_class.size() != static_cast<size_t>(model.F.rows())) {
    throw Error("undercut picture: the report does not belong to this model (" + std::to_string(report.face_class.size()) +
                " faces classified, the model has " + std::to_string(model.F.rows()) + ")");
  }
  if (width_px < 2 || height_px < 1) throw Error("undercut picture: the size must be at least 2 x 1 pixels");
  RenderMesh rm;
  rm.V = model.V;
  rm.F = model.F;
  rm.face_rgb.resize(model.F.rows(), 3);
  for (Eigen::Index f = 0; f < model.F.rows(); ++f) {
    Eigen::Vector3d c(0.78, 0.78, 0.78);
    switch (report.face_class[f]) {
      case SurfaceClass::facing_down:
      case SurfaceClass::occluded: c = Eigen::Vector3d(0.9, 0.08, 0.08); break;
      case SurfaceClass::base: c = Eigen::Vector3d(0.35, 0.45, 0.85); break;
      case SurfaceClass::reachable: break;
    }
    rm.face_rgb.row(f) = c.transpose();
  }
  for (int f : report.zero_draft_faces) rm.face_rgb.row(f) << 1.0, 0.6, 0.1;

  const int half = width_px / 2;
  const Bounds b = bounds(model.V);
  Image out;
  out.width = 2 * half;
  out.height = height_px;
  out.rgb.assign(static_cast<size_t>(out.width) * out.height * 3, 255);
  const Eigen::Vector3d views[2] = {Eigen::Vector3d(0.45, 0.75, -0.75), Eigen::Vector3d(0.45, 0.75, 0.6)};
  for (int v = 0; v < 2; ++v) {
    RenderOptions ro;
    ro.width = half;
    ro.height = height_px;
    ro.camera = frame_bounds(b, views[v].normalized(), Eigen::Vector3d(0, 0, 1), true,
                             static_cast<double>(half) / height_px);
    ro.light_dir = -views[v] + Eigen::Vector3d(0.2, 0.0, 0.0);
    ro.supersample = 2;
    const RenderResult rr = render(rm, ro);
    for (int y = 0; y < height_px; ++y) {
      for (int x = 0; x < half; ++x) {
        for (int k = 0; k < 3; ++k) {
          out.rgb[(static_cast<size_t>(y) * out.width + v * half + x) * 3 + k] =
              rr.image.rgb[(static_cast<size_t>(y) * half + x) * 3 + k];
        }
      }
    }
  }
  write_png(out, path);
}

}  // namespace tf::sim
