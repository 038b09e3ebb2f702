#pragma once
// The Green strain of a triangle from its squared edge lengths (paper Eq. (1)) and the linear
// map T between squared-length changes and strain components used by the plastic rest pose
// (paper §3.2 "Plastic rest pose", Appendix).
//
// Conventions (shared by every per-face quantity in Sheet): edge i is the edge opposite corner
// i, so l_0 = |p2 - p1|, l_1 = |p0 - p2|, l_2 = |p1 - p0|. A strain is stored as the vector
// e = (e1, e2, e3) of the symmetric 2x2 tensor [[e1, e2], [e2, e3]].
//
// Eq. (1) as printed leaves the scaling (and with it the sign) of t_i implicit. With t_i the
// outward normal of edge i scaled to the edge's length |t_i| = l_i (the edge vector turned by
// 90 degrees), the identity that matches 1/2 (F^T F - I) is
//     eps = -1/(16 A^2) sum_k s_k (t_i (x) t_j + t_j (x) t_i),   s_k = l_k^2 - lbar_k^2,
// (i, j, k) a permutation of (0, 1, 2), A the rest area: the gradients of the barycentric
// coordinates are -t_i / (2A), and F^T F = -1/(8A^2) sum_k l_k^2 (t_i t_j^T + t_j t_i^T).
// tests/sim/test_green_strain.cpp checks it against 1/2 (F^T F - I) on random triangles.
#include <Eigen/Core>
#include <cmath>

namespace tf::sim {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;

// Squared lengths (l_0^2, l_1^2, l_2^2) of the triangle p0 p1 p2 (edge i opposite corner i).
inline Vec3 squared_edge_lengths(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  return {(p2 - p1).squaredNorm(), (p0 - p2).squaredNorm(), (p1 - p0).squaredNorm()};
}

// 16 A^2 from the three squared lengths (Heron's formula): 2(ab + bc + ca) - (a^2 + b^2 + c^2).
// Positive exactly when the lengths satisfy the strict triangle inequality.
inline double sixteen_area_sq_from_sq_lengths(const Vec3& l2) {
  return 2.0 * (l2[0] * l2[1] + l2[1] * l2[2] + l2[2] * l2[0]) - l2.squaredNorm();
}

// Gram matrix G_ij = t_i . t_j of the length-scaled edge normals (= e_i . e_j of the cyclic
// edge vectors e_0 = p2 - p1, e_1 = p0 - p2, e_2 = p1 - p0), from squared lengths only:
// G_ii = l_i^2, G_ij = (l_k^2 - l_i^2 - l_j^2) / 2.
Mat3 edge_normal_gram(const Vec3& rest_sq_len);

// Green strain (2x2, in the frame of the 2D rest triangle q0 q1 q2) of a triangle whose
// deformed squared edge lengths are deformed_sq_len: Eq. (1) with the convention above.
Mat2 green_strain_eq1(const Vec2& q0, const Vec2& q1, const Vec2& q2, const Vec3& deformed_sq_len);

// The same strain from the deformation gradient F = D Dbar^-1 (D the deformed edge matrix,
// 3x2): 1/2 (F^T F - I). An independent computation, for tests and for checking inputs.
Mat2 green_strain_from_deformation_gradient(const Vec2& q0, const Vec2& q1, const Vec2& q2,
                                            const Vec3& x0, const Vec3& x1, const Vec3& x2);

// e = T s: the 3x3 matrix mapping squared-length changes s = l^2 - lbar^2 of the 2D rest
// triangle q0 q1 q2 to the strain components e = (eps_11, eps_12, eps_22) in its frame.
// Throws tf::sim::Error when the rest triangle is degenerate (T is then undefined).
Mat3 strain_matrix_T(const Vec2& q0, const Vec2& q1, const Vec2& q2);

// s = T^-1 e (T is invertible for every non-degenerate rest triangle: the three squared
// lengths determine the metric, hence the strain, and conversely).
Vec3 sq_length_change_for_strain(const Mat3& T, const Vec3& e);

inline Vec3 strain_vector(const Mat2& eps) { return {eps(0, 0), 0.5 * (eps(0, 1) + eps(1, 0)), eps(1, 1)}; }
inline Mat2 strain_tensor(const Vec3& e) { return (Mat2() << e[0], e[1], e[1], e[2]).finished(); }
// Frobenius norm of the tensor [[e1, e2], [e2, e3]] (the off-diagonal entry counts twice).
inline double strain_frobenius_norm(const Vec3& e) {
  return std::sqrt(e[0] * e[0] + 2.0 * e[1] * e[1] + e[2] * e[2]);
}

// Appendix: a 2D embedding of the triangle with squared edge lengths sq_len (edge i opposite
// corner i): corner 0 at the origin, corner 1 on the +x axis, corner 2 with y > 0. Returns
// false (and leaves the output untouched) when the lengths violate the strict triangle
// inequality or are not finite.
bool triangle_from_sq_lengths(const Vec3& sq_len, Vec2& q0, Vec2& q1, Vec2& q2);

}  // namespace tf::sim
