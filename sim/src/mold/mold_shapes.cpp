// Closed solids from parameters (see mold_shapes.hpp). Every builder emits faces CCW seen from
// outside, so enclosed_volume() is positive and CGAL sees an outward-oriented solid.
#include "tf/sim/mold/mold_shapes.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "tf/sim/error.hpp"

namespace tf::sim {

Mesh make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  }
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3,  // z = lo (normal -z)
      4, 5, 6, 5, 7, 6,     // z = hi (+z)
      0, 1, 4, 1, 5, 4,     // y = lo (-y)
      2, 6, 3, 3, 6, 7,     // y = hi (+y)
      0, 4, 2, 2, 4, 6,     // x = lo (-x)
      1, 3, 5, 3, 7, 5;     // x = hi (+x)
  return m;
}

Mesh make_cylinder(double cx, double cy, double radius, double z0, double z1, int segments, bool equal_area) {
  if (segments < 3) throw Error("make_cylinder: at least 3 segments");
  const double n = segments;
  // Area of the regular n-gon of circumradius R is (n/2) R² sin(2π/n).
  const double R = equal_area ? radius * std::sqrt(2.0 * std::numbers::pi / (n * std::sin(2.0 * std::numbers::pi / n)))
                              : radius;
  std::vector<std::pair<double, double>> profile{{0.0, z0}, {R, z0}, {R, z1}, {0.0, z1}};
  Mesh m = make_revolved(profile, segments);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    m.V(i, 0) += cx;
    m.V(i, 1) += cy;
  }
  return m;
}

Mesh make_revolved(const std::vector<std::pair<double, double>>& profile, int segments) {
  const int np = static_cast<int>(profile.size());
  if (np < 3 || segments < 3) throw Error("make_revolved: a profile of at least 3 points and 3 segments");
  const int rings = np - 2;
  Mesh m;
  m.V.resize(2 + rings * segments, 3);
  m.V.row(0) << 0.0, 0.0, profile.front().second;
  for (int i = 0; i < rings; ++i) {
    const auto [r, z] = profile[i + 1];
    for (int j = 0; j < segments; ++j) {
      const double th = 2.0 * std::numbers::pi * j / segments;
      m.V.row(1 + i * segments + j) << r * std::cos(th), r * std::sin(th), z;
    }
  }
  const int top = 1 + rings * segments;
  m.V.row(top) << 0.0, 0.0, profile.back().second;
  auto ring = [&](int i, int j) { return 1 + i * segments + (j % segments); };
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < segments; ++j) faces.emplace_back(0, ring(0, j + 1), ring(0, j));
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      faces.emplace_back(ring(i, j), ring(i, j + 1), ring(i + 1, j + 1));
      faces.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i + 1, j));
    }
  }
  for (int j = 0; j < segments; ++j) faces.emplace_back(top, ring(rings - 1, j), ring(rings - 1, j + 1));
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

Mesh make_uv_sphere(const Eigen::Vector3d& center, double radius, int rings, int segments) {
  if (rings < 2) throw Error("make_uv_sphere: at least 2 rings");
  std::vector<std::pair<double, double>> profile;
  for (int k = 0; k <= rings; ++k) {
    const double phi = std::numbers::pi * k / rings;
    profile.emplace_back(k == 0 || k == rings ? 0.0 : radius * std::sin(phi), -radius * std::cos(phi));
  }
  Mesh m = make_revolved(profile, segments);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) += center.transpose();
  return m;
}

Mesh make_bumpy_dome(double radius, double amplitude, int rings, int segments) {
  if (rings < 2 || segments < 3) throw Error("make_bumpy_dome: at least 2 rings and 3 segments");
  // Rings k = 0 (the rim on z = 0) .. rings - 1, then the apex; the base is a fan from the
  // origin to the rim. The bump factor vanishes at the rim and the apex so both stay exact.
  Mesh m;
  m.V.resize(2 + rings * segments, 3);
  m.V.row(0) << 0.0, 0.0, 0.0;
  for (int k = 0; k < rings; ++k) {
    const double phi = 0.5 * std::numbers::pi * k / rings;
    for (int j = 0; j < segments; ++j) {
      const double th = 2.0 * std::numbers::pi * j / segments;
      const double s = std::sin(2.0 * phi);
      const double r = radius * (1.0 + amplitude * s * s * std::cos(7.0 * th) * std::sin(6.0 * phi));
      m.V.row(1 + k * segments + j) << r * std::cos(phi) * std::cos(th), r * std::cos(phi) * std::sin(th),
          r * std::sin(phi);
    }
  }
  const int apex = 1 + rings * segments;
  m.V.row(apex) << 0.0, 0.0, radius;
  auto ring = [&](int k, int j) { return 1 + k * segments + (j % segments); };
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < segments; ++j) faces.emplace_back(0, ring(0, j + 1), ring(0, j));
  for (int k = 0; k + 1 < rings; ++k) {
    for (int j = 0; j < segments; ++j) {
      faces.emplace_back(ring(k, j), ring(k, j + 1), ring(k + 1, j + 1));
      faces.emplace_back(ring(k, j), ring(k + 1, j + 1), ring(k + 1, j));
    }
  }
  for (int j = 0; j < segments; ++j) faces.emplace_back(apex, ring(rings - 1, j), ring(rings - 1, j + 1));
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

Mesh concatenate(const std::vector<Mesh>& parts) {
  Eigen::Index nv = 0, nf = 0;
  for (const Mesh& p : parts) {
    nv += p.V.rows();
    nf += p.F.rows();
  }
  Mesh m;
  m.V.resize(nv, 3);
  m.F.resize(nf, 3);
  Eigen::Index ov = 0, of = 0;
  for (const Mesh& p : parts) {
    m.V.middleRows(ov, p.V.rows()) = p.V;
    m.F.middleRows(of, p.F.rows()) = p.F.array() + static_cast<int>(ov);
    ov += p.V.rows();
    of += p.F.rows();
  }
  return m;
}

Mesh transformed(const Mesh& m, const Eigen::Matrix4d& T) {
  Mesh out = m;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  for (Eigen::Index i = 0; i < out.V.rows(); ++i) out.V.row(i) = (R * m.V.row(i).transpose() + t).transpose();
  if (R.determinant() < 0) out.F.col(1).swap(out.F.col(2));  // a mirror would turn the faces inside out
  return out;
}

}  // namespace tf::sim
