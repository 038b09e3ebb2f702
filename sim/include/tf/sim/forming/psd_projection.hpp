#pragma once
// Per-element projection of a Hessian block to positive semi-definite: eigenvalues below zero
// are clamped to zero (the closest PSD matrix in the Frobenius norm). Every energy term uses
// this one helper (membrane 9x9, bending 12x12) so that the assembled Newton matrix is PSD and
// each Newton step descends.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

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
template <int N>
bool project_psd_translation_invariant(Eigen::Matrix<double, N, N>& H) {
  constexpr int M = N - 3;
  // Orthonormal basis of the complement of the translations, built once per N.
  static const Eigen::Matrix<double, N, M> P = [] {
    Eigen::Matrix<double, N, 3> translations = Eigen::Matrix<double, N, 3>::Zero();
    for (int a = 0; a < N / 3; ++a) translations.template block<3, 3>(3 * a, 0).setIdentity();
    Eigen::HouseholderQR<Eigen::Matrix<double, N, 3>> qr(translations);
    const Eigen::Matrix<double, N, N> Q = qr.householderQ();
    return Eigen::Matrix<double, N, M>(Q.template rightCols<M>());
  }();
  const Eigen::Matrix<double, M, M> reduced = P.transpose() * H * P;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, M, M>> eig(reduced);
  const auto& lambda = eig.eigenvalues();
  const double tolerance = kPsdRoundOff * lambda.cwiseAbs().maxCoeff();
  if (!(lambda[0] < -tolerance)) return false;
  const Eigen::Matrix<double, N, M> PV = P * eig.eigenvectors();
  H = PV * lambda.cwiseMax(0.0).asDiagonal() * PV.transpose();
  return true;
}

}  // namespace tf::sim
