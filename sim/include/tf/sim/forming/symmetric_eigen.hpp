#pragma once
// Eigenvalues and eigenvectors of a small fixed-size symmetric matrix: Householder
// tridiagonalisation, then the implicit QL iteration with Wilkinson-type shifts (EISPACK's tred2
// and tql2, in the form of the public-domain JAMA library), written for fixed N so that every
// loop bound is a constant. It serves the per-element PSD projections (psd_projection.hpp),
// where Eigen's SelfAdjointEigenSolver was most of a fresh Hessian's cost: its QR steps apply
// their rotations through dynamic-size maps, and at N = 8 or 9 that overhead dominates (issue 9,
// docs/PERFORMANCE.md: 18-29 % less time per hinge projection; the same eigenpairs to round-off,
// tests/sim/test_symmetric_eigen.cpp).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace tf::sim {

// Returns false (d and V then unusable) when the QL iteration did not converge, which for a
// finite symmetric matrix does not happen in practice; a matrix with NaN or infinite entries
// returns false. On success d holds the eigenvalues in ascending order and the columns of V
// the matching orthonormal eigenvectors. A must be symmetric (both triangles are read).
template <int N>
bool symmetric_eigen(const Eigen::Matrix<double, N, N>& A, Eigen::Matrix<double, N, 1>& d,
                     Eigen::Matrix<double, N, N>& V) {
  static_assert(N >= 2, "symmetric_eigen: N >= 2");
  double e[N];
  V = A;
  for (int j = 0; j < N; ++j) d[j] = V(N - 1, j);
  // Householder reduction to tridiagonal form (tred2); V accumulates the transformations.
  for (int i = N - 1; i > 0; --i) {
    double scale = 0.0, h = 0.0;
    for (int k = 0; k < i; ++k) scale += std::abs(d[k]);
    if (scale == 0.0) {
      e[i] = d[i - 1];
      for (int j = 0; j < i; ++j) {
        d[j] = V(i - 1, j);
        V(i, j) = 0.0;
        V(j, i) = 0.0;
      }
    } else {
      for (int k = 0; k < i; ++k) {
        d[k] /= scale;
        h += d[k] * d[k];
      }
      double f = d[i - 1];
      double g = std::sqrt(h);
      if (f > 0) g = -g;
      e[i] = scale * g;
      h -= f * g;
      d[i - 1] = f - g;
      for (int j = 0; j < i; ++j) e[j] = 0.0;
      for (int j = 0; j < i; ++j) {
        f = d[j];
        V(j, i) = f;
        g = e[j] + V(j, j) * f;
        for (int k = j + 1; k <= i - 1; ++k) {
          g += V(k, j) * d[k];
          e[k] += V(k, j) * f;
        }
        e[j] = g;
      }
      f = 0.0;
      for (int j = 0; j < i; ++j) {
        e[j] /= h;
        f += e[j] * d[j];
      }
      const double hh = f / (h + h);
      for (int j = 0; j < i; ++j) e[j] -= hh * d[j];
      for (int j = 0; j < i; ++j) {
        f = d[j];
        g = e[j];
        for (int k = j; k <= i - 1; ++k) V(k, j) -= (f * e[k] + g * d[k]);
        d[j] = V(i - 1, j);
        V(i, j) = 0.0;
      }
    }
    d[i] = h;
  }
  for (int i = 0; i < N - 1; ++i) {
    V(N - 1, i) = V(i, i);
    V(i, i) = 1.0;
    const double h = d[i + 1];
    if (h != 0.0) {
      for (int k = 0; k <= i; ++k) d[k] = V(k, i + 1) / h;
      for (int j = 0; j <= i; ++j) {
        double g = 0.0;
        for (int k = 0; k <= i; ++k) g += V(k, i + 1) * V(k, j);
        for (int k = 0; k <= i; ++k) V(k, j) -= g * d[k];
      }
    }
    for (int k = 0; k <= i; ++k) V(k, i + 1) = 0.0;
  }
  for (int j = 0; j < N; ++j) {
    d[j] = V(N - 1, j);
    V(N - 1, j) = 0.0;
  }
  V(N - 1, N - 1) = 1.0;

  // Implicit QL on the tridiagonal matrix (tql2), the rotations applied to V. sqrt(p^2 + q^2)
  // instead of hypot: the entries are element stiffnesses, far from overflow, and hypot's care
  // cost a third of the iteration.
  for (int i = 1; i < N; ++i) e[i - 1] = e[i];
  e[N - 1] = 0.0;
  double f = 0.0, tst1 = 0.0;
  constexpr double eps = 0x1p-52;
  constexpr int kMaxIterations = 60;  // per eigenvalue; a few suffice
  for (int l = 0; l < N; ++l) {
    tst1 = std::max(tst1, std::abs(d[l]) + std::abs(e[l]));
    if (!std::isfinite(tst1)) return false;
    int m = l;
    while (m < N - 1 && !(std::abs(e[m]) <= eps * tst1)) ++m;  // e[N - 1] = 0 ends the search
    if (m > l) {
      int iter = 0;
      do {
        if (++iter > kMaxIterations) return false;
        double g = d[l];
        double p = (d[l + 1] - g) / (2.0 * e[l]);
        double r = std::sqrt(p * p + 1.0);
        if (p < 0) r = -r;
        d[l] = e[l] / (p + r);
        d[l + 1] = e[l] * (p + r);
        const double dl1 = d[l + 1];
        double h = g - d[l];
        for (int i = l + 2; i < N; ++i) d[i] -= h;
        f += h;
        p = d[m];
        double c = 1.0, c2 = c, c3 = c;
        const double el1 = e[l + 1];
        double s = 0.0, s2 = 0.0;
        for (int i = m - 1; i >= l; --i) {
          c3 = c2;
          c2 = c;
          s2 = s;
          g = c * e[i];
          h = c * p;
          r = std::sqrt(p * p + e[i] * e[i]);
          e[i + 1] = s * r;
          s = e[i] / r;
          c = p / r;
          p = c * d[i] - s * g;
          d[i + 1] = h + s * (c * g + s * d[i]);
          for (int k = 0; k < N; ++k) {
            h = V(k, i + 1);
            V(k, i + 1) = s * V(k, i) + c * h;
            V(k, i) = c * V(k, i) - s * h;
          }
        }
        p = -s * s2 * c3 * el1 * e[l] / dl1;
        e[l] = s * p;
        d[l] = c * p;
      } while (!(std::abs(e[l]) <= eps * tst1));
    }
    d[l] += f;
    e[l] = 0.0;
  }
  // Ascending order (selection sort: N is small).
  for (int i = 0; i < N - 1; ++i) {
    int k = i;
    double p = d[i];
    for (int j = i + 1; j < N; ++j)
      if (d[j] < p) {
        k = j;
        p = d[j];
      }
    if (k != i) {
      d[k] = d[i];
      d[i] = p;
      V.col(i).swap(V.col(k));
    }
  }
  return d.allFinite() && V.allFinite();
}

}  // namespace tf::sim
