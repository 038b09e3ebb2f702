#pragma once
// Per-element projection of a Hessian block to positive semi-definite: eigenvalues below zero
// are clamped to zero (the closest PSD matrix in the Frobenius norm). Every energy term uses
// this one helper (membrane 9x9, bending 12x12) so that the assembled Newton matrix is PSD and
// each Newton step descends.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace tf::sim {

// Projects the symmetric matrix H in place. A block that is already PSD (smallest eigenvalue
// >= 0) is left bit-for-bit unchanged. Returns true when H was modified.
template <int N>
bool project_psd(Eigen::Matrix<double, N, N>& H) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(H);
  const auto& lambda = eig.eigenvalues();  // ascending
  if (!(lambda[0] < 0.0)) return false;
  Eigen::Matrix<double, N, 1> clamped = lambda.cwiseMax(0.0);
  H = eig.eigenvectors() * clamped.asDiagonal() * eig.eigenvectors().transpose();
  return true;
}

}  // namespace tf::sim
