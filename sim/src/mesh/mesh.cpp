#include "tf/sim/mesh/mesh.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace tf::sim {

Eigen::Vector3d Image::sample_bilinear(double u, double v) const {
  if (empty()) return {0.0, 0.0, 0.0};
  // Wrap to [0,1) (textures repeat), then to pixel centres: u right, v up, row 0 at the top.
  u -= std::floor(u);
  v -= std::floor(v);
  const double x = u * width - 0.5;
  const double y = (1.0 - v) * height - 0.5;
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0;
  const double fy = y - y0;
  auto px = [&](int xi, int yi) -> Eigen::Vector3d {  // a value, not a dangling Eigen expression
    xi = ((xi % width) + width) % width;
    yi = ((yi % height) + height) % height;
    const std::uint8_t* p = &rgb[(static_cast<size_t>(yi) * width + xi) * 3];
    return Eigen::Vector3d(p[0], p[1], p[2]) / 255.0;
  };
  return (1 - fy) * ((1 - fx) * px(x0, y0) + fx * px(x0 + 1, y0)) +
         fy * ((1 - fx) * px(x0, y0 + 1) + fx * px(x0 + 1, y0 + 1));
}

Bounds bounds(const Vertices& V) {
  Bounds b;
  const double inf = std::numeric_limits<double>::infinity();
  b.min.setConstant(inf);
  b.max.setConstant(-inf);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    b.min = b.min.cwiseMin(V.row(i).transpose());
    b.max = b.max.cwiseMax(V.row(i).transpose());
  }
  return b;
}

Vertices vertex_normals(const Vertices& V, const Faces& F) {
  Vertices N = Vertices::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double l = N.row(i).norm();
    if (l > 0) N.row(i) /= l;
  }
  return N;
}

}  // namespace tf::sim
