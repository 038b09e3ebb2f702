// Eq. (1) of the paper with the sign and scaling made explicit (see green_strain.hpp), the
// deformation-gradient strain it must agree with, the T matrix and the Appendix's triangle.
#include "tf/sim/forming/green_strain.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

// The other two corners of edge k, in the order of the cyclic edge vector e_k = q_j - q_i.
constexpr int kEdgeFrom[3] = {1, 2, 0};
constexpr int kEdgeTo[3] = {2, 0, 1};

double cross2(const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); }

}  // namespace

Mat3 edge_normal_gram(const Vec3& l2) {
  Mat3 G;
  for (int i = 0; i < 3; ++i) G(i, i) = l2[i];
  for (int k = 0; k < 3; ++k) {
    const int i = kEdgeFrom[k], j = kEdgeTo[k];  // the two edges other than k
    G(i, j) = G(j, i) = 0.5 * (l2[k] - l2[i] - l2[j]);
  }
  return G;
}

Mat3 strain_matrix_T(const Vec2& q0, const Vec2& q1, const Vec2& q2) {
  const Vec2 q[3] = {q0, q1, q2};
  const double twice_area = cross2(q1 - q0, q2 - q0);
  const double sixteen_area_sq = 4.0 * twice_area * twice_area;
  const double scale = (q1 - q0).squaredNorm() + (q2 - q1).squaredNorm() + (q0 - q2).squaredNorm();
  if (!std::isfinite(sixteen_area_sq) || !(sixteen_area_sq > 1e-24 * scale * scale))
    throw Error("degenerate rest triangle (area " + std::to_string(0.5 * std::abs(twice_area)) +
                " m^2): its Green strain is undefined; remove zero-area faces from the sheet");
  // t_k: edge vector e_k = q_to - q_from turned by -90 degrees (outward for CCW triangles; the
  // products below do not depend on the choice as long as all three turn the same way).
  Vec2 t[3];
  for (int k = 0; k < 3; ++k) {
    const Vec2 e = q[kEdgeTo[k]] - q[kEdgeFrom[k]];
    t[k] = Vec2(e.y(), -e.x());
  }
  const double c = -1.0 / sixteen_area_sq;
  Mat3 T;
  for (int k = 0; k < 3; ++k) {
    const Vec2& ti = t[kEdgeFrom[k]];
    const Vec2& tj = t[kEdgeTo[k]];
    const Mat2 M = ti * tj.transpose() + tj * ti.transpose();
    T.col(k) = c * Vec3(M(0, 0), M(0, 1), M(1, 1));
  }
  return T;
}

Mat2 green_strain_eq1(const Vec2& q0, const Vec2& q1, const Vec2& q2, const Vec3& deformed_sq_len) {
  const Vec3 rest((q2 - q1).squaredNorm(), (q0 - q2).squaredNorm(), (q1 - q0).squaredNorm());
  return strain_tensor(strain_matrix_T(q0, q1, q2) * (deformed_sq_len - rest));
}

Mat2 green_strain_from_deformation_gradient(const Vec2& q0, const Vec2& q1, const Vec2& q2, const Vec3& x0,
                                            const Vec3& x1, const Vec3& x2) {
  Mat2 Dbar;
  Dbar << q1 - q0, q2 - q0;
  Eigen::Matrix<double, 3, 2> D;
  D << x1 - x0, x2 - x0;
  const Eigen::Matrix<double, 3, 2> F = D * Dbar.inverse();
  return 0.5 * (F.transpose() * F - Mat2::Identity());
}

Vec3 sq_length_change_for_strain(const Mat3& T, const Vec3& e) { return T.partialPivLu().solve(e); }

bool triangle_from_sq_lengths(const Vec3& l2, Vec2& q0, Vec2& q1, Vec2& q2) {
  if (!l2.allFinite() || !(l2.minCoeff() > 0.0)) return false;
  const double sixteen_area_sq = sixteen_area_sq_from_sq_lengths(l2);
  if (!(sixteen_area_sq > 1e-24 * l2.sum() * l2.sum())) return false;
  // Corner 0 at the origin, corner 1 along +x at distance l_2, corner 2 at distance l_1 from
  // corner 0 and l_0 from corner 1 (Appendix: s = projection on the base, height from Heron).
  const double base = std::sqrt(l2[2]);
  const double s = (l2[2] + l2[1] - l2[0]) / (2.0 * base);
  const double height = std::sqrt(sixteen_area_sq) / (2.0 * base);  // 2A / base
  q0 = Vec2(0.0, 0.0);
  q1 = Vec2(base, 0.0);
  q2 = Vec2(s, height);
  return true;
}

}  // namespace tf::sim
