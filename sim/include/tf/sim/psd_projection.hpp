#pragma once
// Per-element projection of a Hessian block to positive semi-definite: eigenvalues below zero
// are clamped to zero (the closest PSD matrix in the Frobenius norm). Every energy term uses
// this one helper (membrane 9x9, bending 12x12) so that the assembled Newton matrix is PSD and
// each Newton step descends.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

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

}  // namespace tf::sim
