#pragma once
// The signed dihedral (bending) angle of a hinge and its exact gradient and Hessian.
//
// Hinge layout as in Sheet::Hinge: edge (x0, x1), left face (x0, x1, x2), right face
// (x1, x0, x3). With a = x1 - x0, b = x2 - x0, d = x3 - x1, the face normals are
// n0 = a x b and n1 = d x a, and
//     theta = atan2( (n0 x n1) . a/|a| , n0 . n1 ) = atan2( -|a| [a, b, d], (a.d)(a.b) - |a|^2 (b.d) ),
// zero when the two faces are coplanar and consistently oriented (the flat sheet), positive
// when the hinge folds towards n0 (x3 moves to the side n0 points to)... the sign only has to be
// consistent: rest angles come from this same function.
//
// Why this form: acos(n0.n1) and the textbook gradients built on it are singular or inaccurate
// at and near theta = 0, exactly where the sheet starts (Tamstorf & Grinspun 2013, "Discrete
// bending forces and their Jacobians"). atan2 of two polynomials in the positions is smooth
// wherever both faces are non-degenerate (its argument never vanishes there), so the gradient
// and Hessian below are exact at flat, near-flat and folded states alike; they are the
// chain rule through (a, b, d), checked against central differences in
// tests/sim/test_energy_bending.cpp.
#include <Eigen/Core>

namespace tf::sim {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

// theta only.
double dihedral_angle(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                      const Eigen::Vector3d& x3);

// theta, and d theta / d(x0, x1, x2, x3) into *grad (stacked x0 x1 x2 x3) and the 12x12
// Hessian into *hess when the pointers are non-null.
double dihedral_angle(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                      const Eigen::Vector3d& x3, Vec12* grad, Mat12* hess);

}  // namespace tf::sim
