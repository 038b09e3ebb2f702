#include "tf/sim/forming/sheet_mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "tf/sim/error.hpp"

namespace tf::sim {

Eigen::Vector3d face_squared_edge_lengths(const Vertices& V, const Faces& F, int f) {
  Eigen::Vector3d l;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d a = V.row(F(f, (i + 1) % 3));
    const Eigen::Vector3d b = V.row(F(f, (i + 2) % 3));
    l[i] = (a - b).squaredNorm();
  }
  return l;
}

std::vector<Hinge> build_hinges(const Faces& F) {
  // Directed edge (a, b) of face f with opposite vertex c; an interior edge appears once in
  // each direction.
  std::map<std::pair<int, int>, std::pair<int, int>> directed;  // (a,b) -> (face, opposite)
  for (int f = 0; f < F.rows(); ++f)
    for (int i = 0; i < 3; ++i) directed[{F(f, i), F(f, (i + 1) % 3)}] = {f, F(f, (i + 2) % 3)};
  std::vector<Hinge> hinges;
  for (const auto& [e, fo] : directed) {
    const auto [a, b] = e;
    if (a > b) continue;  // each interior edge once, from its (a < b) direction
    auto other = directed.find({b, a});
    if (other == directed.end()) continue;  // border edge
    // Left face a b c (CCW), right face b a d.
    hinges.push_back({a, b, fo.second, other->second.second, fo.first, other->second.first});
  }
  return hinges;
}

Sheet make_sheet(const Params& p, int target_triangles) {
  if (target_triangles < 8 || target_triangles > 4'000'000)
    throw Error("--triangles " + std::to_string(target_triangles) +
                ": the sheet needs between 8 and 4000000 triangles");
  const double W = (p.sheet_width_mm - 2 * p.clamp_overlap_mm) * 1e-3;
  const double L = (p.sheet_length_mm - 2 * p.clamp_overlap_mm) * 1e-3;
  if (!(W > 0) || !(L > 0))
    throw Error("params: clamp_overlap_mm = " + std::to_string(p.clamp_overlap_mm) +
                " leaves no free sheet inside the clamp frame; make it less than half of "
                "sheet_width_mm and sheet_length_mm");
  // Equilateral side a with W*L = N * (sqrt(3)/4) a^2; rows sqrt(3)/2 a apart.
  const double a = std::sqrt(4.0 * W * L / (std::sqrt(3.0) * target_triangles));
  const int nx = std::max(1, static_cast<int>(std::lround(W / a)));
  // An even number of row gaps makes the lattice mirror-symmetric in y as well as in x, so a
  // symmetric load can give a symmetric result.
  const int ny = 2 * std::max(1, static_cast<int>(std::lround(L / (a * std::sqrt(3.0)))));
  const double dx = W / nx;
  const double dy = L / ny;

  std::vector<Eigen::Vector2d> pts;
  std::vector<std::vector<int>> rows(ny + 1);
  std::vector<bool> border;
  for (int j = 0; j <= ny; ++j) {
    const double y = -L / 2 + j * dy;
    const bool shifted = (j % 2) == 1;
    auto add = [&](double x, bool on_border) {
      rows[j].push_back(static_cast<int>(pts.size()));
      pts.emplace_back(x, y);
      border.push_back(on_border || j == 0 || j == ny);
    };
    if (!shifted) {
      for (int i = 0; i <= nx; ++i) add(-W / 2 + i * dx, i == 0 || i == nx);
    } else {
      add(-W / 2, true);
      for (int i = 0; i < nx; ++i) add(-W / 2 + (i + 0.5) * dx, false);
      add(W / 2, true);
    }
  }
  // Zip consecutive rows: advance on the row whose next vertex is further left, which gives
  // the lattice's equilateral-ish triangles (and the half triangles at the ends of shifted
  // rows). Both emitted triangles are CCW seen from +z.
  std::vector<Eigen::Vector3i> tris;
  for (int j = 0; j < ny; ++j) {
    const auto& b = rows[j];
    const auto& t = rows[j + 1];
    size_t ib = 0, it = 0;
    while (ib + 1 < b.size() || it + 1 < t.size()) {
      const bool can_b = ib + 1 < b.size();
      const bool can_t = it + 1 < t.size();
      bool use_b;
      if (can_b && can_t) {
        const double xb = pts[b[ib + 1]].x(), xt = pts[t[it + 1]].x();
        use_b = xb < xt - 1e-12 * W || (std::abs(xb - xt) <= 1e-12 * W && (j % 2 == 0));
      } else {
        use_b = can_b;
      }
      if (use_b) {
        tris.emplace_back(b[ib], b[ib + 1], t[it]);
        ++ib;
      } else {
        tris.emplace_back(b[ib], t[it + 1], t[it]);
        ++it;
      }
    }
  }

  Sheet s;
  const int nv = static_cast<int>(pts.size());
  s.X_flat.resize(nv, 3);
  for (int v = 0; v < nv; ++v) s.X_flat.row(v) << pts[v].x(), pts[v].y(), 0.0;
  s.F.resize(static_cast<int>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f) s.F.row(static_cast<int>(f)) = tris[f].transpose();
  const int nf = s.num_faces();
  const double h0 = p.sheet_thickness_mm * 1e-3;
  s.rest_sq_len.resize(nf, 3);
  s.volume.resize(nf);
  s.thickness = Eigen::VectorXd::Constant(nf, h0);
  s.plastic_strain = Eigen::MatrixXd::Zero(nf, 3);
  for (int f = 0; f < nf; ++f) {
    s.rest_sq_len.row(f) = face_squared_edge_lengths(s.X_flat, s.F, f).transpose();
    const Eigen::Vector3d e1 = s.X_flat.row(s.F(f, 1)) - s.X_flat.row(s.F(f, 0));
    const Eigen::Vector3d e2 = s.X_flat.row(s.F(f, 2)) - s.X_flat.row(s.F(f, 0));
    s.volume[f] = h0 * 0.5 * e1.cross(e2).norm();
  }
  s.hinges = build_hinges(s.F);
  s.rest_angle = Eigen::VectorXd::Zero(static_cast<int>(s.hinges.size()));
  s.state.assign(nv, VertexState::kFree);
  for (int v = 0; v < nv; ++v)
    if (border[v]) s.state[v] = VertexState::kClamped;
  return s;
}

}  // namespace tf::sim
