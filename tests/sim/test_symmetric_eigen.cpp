// symmetric_eigen (the fixed-size tridiagonalisation + QL solver of the PSD projections)
// against Eigen's SelfAdjointEigenSolver and against its own definition (A V = V diag(d),
// V^T V = I) on random matrices of the projections' sizes, on matrices whose eigenvalues
// span twelve orders of magnitude, with repeated eigenvalues, on the zero and a rank-1
// matrix, and that a matrix with a NaN is refused.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "tf/sim/forming/symmetric_eigen.hpp"

using namespace tf::sim;

namespace {

template <int N>
void expect_eigenpairs(const Eigen::Matrix<double, N, N>& A, const char* what) {
  Eigen::Matrix<double, N, 1> d;
  Eigen::Matrix<double, N, N> V;
  ASSERT_TRUE(symmetric_eigen<N>(A, d, V)) << what;
  const double scale = std::max(A.norm(), std::numeric_limits<double>::min());
  for (int i = 0; i + 1 < N; ++i) EXPECT_LE(d[i], d[i + 1]) << what;
  EXPECT_LT((A * V - V * d.asDiagonal()).norm(), 1e-13 * scale) << what;
  EXPECT_LT((V.transpose() * V - Eigen::Matrix<double, N, N>::Identity()).norm(), 1e-13) << what;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> ref(A);
  EXPECT_LT((d - ref.eigenvalues()).cwiseAbs().maxCoeff(), 1e-13 * scale) << what;
}

template <int N>
Eigen::Matrix<double, N, N> random_orthogonal(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix<double, N, N> G;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) G(i, j) = n(rng);
  return Eigen::HouseholderQR<Eigen::Matrix<double, N, N>>(G).householderQ();
}

template <int N>
void check_size(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < 200; ++t) {
    Eigen::Matrix<double, N, N> A;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j <= i; ++j) A(i, j) = A(j, i) = u(rng) * std::pow(10.0, 3 * u(rng));
    expect_eigenpairs<N>(A, "random");
  }
  // Eigenvalues from -1e4 to 1e4 with magnitudes down to 1e-8 (a hinge block's spread), two
  // of them repeated, in a random basis.
  for (int t = 0; t < 50; ++t) {
    Eigen::Matrix<double, N, 1> lambda;
    for (int i = 0; i < N; ++i) lambda[i] = (i % 2 ? -1 : 1) * std::pow(10.0, -8 + 12.0 * (u(rng) + 1) / 2);
    lambda[1] = lambda[0];
    const Eigen::Matrix<double, N, N> Q = random_orthogonal<N>(rng);
    const Eigen::Matrix<double, N, N> A = Q * lambda.asDiagonal() * Q.transpose();
    expect_eigenpairs<N>(Eigen::Matrix<double, N, N>(0.5 * (A + A.transpose())), "spread");
  }
  expect_eigenpairs<N>(Eigen::Matrix<double, N, N>::Zero(), "zero");
  Eigen::Matrix<double, N, 1> g;
  for (int i = 0; i < N; ++i) g[i] = u(rng);
  expect_eigenpairs<N>(Eigen::Matrix<double, N, N>(g * g.transpose()), "rank 1");
  Eigen::Matrix<double, N, 1> diag;
  for (int i = 0; i < N; ++i) diag[i] = (N - i) % 3;
  expect_eigenpairs<N>(Eigen::Matrix<double, N, N>(diag.asDiagonal()), "diagonal, repeated");
  Eigen::Matrix<double, N, N> bad = Eigen::Matrix<double, N, N>::Identity();
  bad(1, 0) = bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, N, 1> d;
  Eigen::Matrix<double, N, N> V;
  EXPECT_FALSE(symmetric_eigen<N>(bad, d, V));
}

}  // namespace

TEST(SymmetricEigen, MatchesEigensSolverAtTheProjectionsSizes) {
  check_size<6>(1);
  check_size<8>(2);
  check_size<9>(3);
}
