#pragma once
// Per-element projection of a Hessian block to positive semi-definite: eigenvalues below zero
// are clamped to zero (the closest PSD matrix in the Frobenius norm). Every energy term uses
// this one helper (membrane 9x9, bending 12x12) so that the assembled Newton matrix is PSD and
// each Newton step descends.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "tf/sim/forming/symmetric_eigen.hpp"

namespace tf::sim {

// Projects the symmetric matrix H in place. A block that is already PSD is left bit-for-bit
// unchanged; "already PSD" allows round-off: element Hessians are singular (rigid motions),
// so their zero eigenvalues come out as +-1e-16 * |lambda|_max. Eigenvalues above
// -kPsdRoundOff * |lambda|_max count as non-negative. Returns true when H was modified.
inline constexpr double kPsdRoundOff = 1e-12;
template <int N>
bool project_psd(Eigen::Matrix<double, N, N>& H) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(H);
  const auto& lambda = eig.eigenvalues();  // ascending
  const double tolerance = kPsdRoundOff * lambda.cwiseAbs().maxCoeff();
  if (!(lambda[0] < -tolerance)) return false;
  Eigen::Matrix<double, N, 1> clamped = lambda.cwiseMax(0.0);
  H = eig.eigenvectors() * clamped.asDiagonal() * eig.eigenvectors().transpose();
  return true;
}

// The same projection for a block that is invariant under translations of the element's N/3
// vertices (H t = 0 for every translation t: true of the stretching and bending blocks, which
// depend on edge vectors only). The translations are eigenvectors with eigenvalue 0, which the
// clamp keeps, so the eigen problem can be solved in their (N - 3)-dimensional orthogonal
// complement: the result equals project_psd's up to round-off, at about half the cost
// (tests/sim/test_energy_bending.cpp compares the two).
namespace detail {
// Orthonormal basis (N x (N - 3)) of the complement of the translations of N / 3 vertices,
// built once per N.
template <int N>
const Eigen::Matrix<double, N, N - 3>& translation_complement() {
  static const Eigen::Matrix<double, N, N - 3> P = [] {
    Eigen::Matrix<double, N, 3> translations = Eigen::Matrix<double, N, 3>::Zero();
    for (int a = 0; a < N / 3; ++a) translations.template block<3, 3>(3 * a, 0).setIdentity();
    Eigen::HouseholderQR<Eigen::Matrix<double, N, 3>> qr(translations);
    const Eigen::Matrix<double, N, N> Q = qr.householderQ();
    return Eigen::Matrix<double, N, N - 3>(Q.template rightCols<N - 3>());
  }();
  return P;
}

// For a block H that vanishes on the complement of B's orthonormal columns (N x M), i.e.
// H = B R B^T with R = B^T H B = V Lambda V^T: H <- (B V) max(Lambda, 0) (B V)^T, unchanged
// (false) when R is PSD up to round-off. symmetric_eigen (fixed size) first, Eigen's solver
// when it does not converge (or H is not finite).
template <int N, int M>
bool project_psd_in_basis(Eigen::Matrix<double, N, N>& H, const Eigen::Matrix<double, N, M>& B) {
  const Eigen::Matrix<double, M, M> reduced = B.transpose().lazyProduct(H).lazyProduct(B);
  Eigen::Matrix<double, M, 1> lambda;
  Eigen::Matrix<double, M, M> V;
  if (!symmetric_eigen<M>(reduced, lambda, V)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> eig(reduced);
    lambda = eig.eigenvalues();
    V = eig.eigenvectors();
  }
  const double tolerance = kPsdRoundOff * lambda.cwiseAbs().maxCoeff();
  if (!(lambda[0] < -tolerance)) return false;
  const Eigen::Matrix<double, N, M> BV = B.lazyProduct(V);
  H = BV * lambda.cwiseMax(0.0).asDiagonal() * BV.transpose();
  return true;
}
}  // namespace detail

template <int N>
bool project_psd_translation_invariant(Eigen::Matrix<double, N, N>& H) {
  return detail::project_psd_in_basis<N, N - 3>(H, detail::translation_complement<N>());
}

// A hinge's bending block (bending_energy.hpp: 2 K g g^T + 2 a H_theta, g and H_theta the
// dihedral angle's gradient and Hessian at x0..x3, hinge edge x0 -> x1) has one more exact null
// direction than the translations: the stretch along the hinge's edge, v_i = ((x_i - x0).e) e
// (e the edge's unit vector). It maps both faces' planes onto themselves, so theta stays
// constant along it, and it moves only the edge vertices' projections along their line, on
// which the gradient does not depend: H_theta v = 0 and g.v = 0 (tests/sim/test_energy_bending:
// |H v| at round-off). The eigenproblem is solved in the 8-dimensional complement of both: the
// same matrix to round-off, 3.2 us per hinge against 3.7 us for the 9-dimensional problem with
// symmetric_eigen and 4.5 us with Eigen's solver (one thread, docs/PERFORMANCE.md).
inline bool project_psd_hinge(Eigen::Matrix<double, 12, 12>& H, const Eigen::Vector3d& x0,
                              const Eigen::Vector3d& x1, const Eigen::Vector3d& x2, const Eigen::Vector3d& x3) {
  const Eigen::Matrix<double, 12, 9>& P = detail::translation_complement<12>();
  const Eigen::Vector3d e = (x1 - x0).normalized();
  Eigen::Matrix<double, 12, 1> v;
  v.segment<3>(0).setZero();
  v.segment<3>(3) = (x1 - x0).dot(e) * e;
  v.segment<3>(6) = (x2 - x0).dot(e) * e;
  v.segment<3>(9) = (x3 - x0).dot(e) * e;
  Eigen::Matrix<double, 9, 1> w = P.transpose() * v;  // v without its translation, in P's basis
  const double wn = w.norm();
  if (!(wn > 0) || !std::isfinite(wn)) return project_psd_translation_invariant<12>(H);
  w /= wn;
  // The Householder reflection Q = I - beta u u^T maps w to -+ the last axis; Q's first 8
  // columns span w's complement in P's basis.
  Eigen::Matrix<double, 9, 1> u = w;
  u[8] += w[8] >= 0 ? 1.0 : -1.0;
  const double beta = 2.0 / u.squaredNorm();
  Eigen::Matrix<double, 9, 8> Q8 = -beta * u * u.head<8>().transpose();
  for (int i = 0; i < 8; ++i) Q8(i, i) += 1.0;
  const Eigen::Matrix<double, 12, 8> B = P.lazyProduct(Q8);
  return detail::project_psd_in_basis<12, 8>(H, B);
}

}  // namespace tf::sim
