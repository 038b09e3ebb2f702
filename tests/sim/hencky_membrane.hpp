#pragma once
// Hencky's solution of the clamped circular membrane under uniform pressure (Foeppl's equations,
// small strain, moderate rotation): the pole height H = K(nu) a (p a / (Y h))^(1/3). Shared by
// the inflation tests (test_forming_inflation.cpp: the lattice; test_forming_inflation_creep.cpp:
// the axisymmetric model).
#include <Eigen/Core>

namespace tf::sim::test {

// Hencky's coefficient K(nu): with N_r = (Y h p^2 a^2)^(1/3) n(s), s = r / a, radial equilibrium,
// N_r w' = p r / 2 and compatibility give n'' + 3 n' / s = -1 / (8 n^2), n'(0) = 0 and
// u(a) = 0, i.e. n'(1) = (nu - 1) n(1); the pole height is H / a = (1/2) int_0^1 s / n ds
// (p a / (Y h))^(1/3). Shooting on n(0) with RK4 and bisection.
inline double hencky_coefficient(double nu, int N = 4000) {
  auto shoot = [N](double n0, double* integral) {
    double s = 1e-4;
    Eigen::Vector3d y(n0 - s * s / (64 * n0 * n0), -s / (32 * n0 * n0), s * s / (2 * n0));  // n, n', int s/n
    const double h = (1 - s) / N;
    auto f = [](double s, const Eigen::Vector3d& y) {
      return Eigen::Vector3d(y[1], -3 * y[1] / s - 1 / (8 * y[0] * y[0]), s / y[0]);
    };
    for (int i = 0; i < N; ++i, s += h) {
      const Eigen::Vector3d k1 = f(s, y), k2 = f(s + h / 2, y + h / 2 * k1), k3 = f(s + h / 2, y + h / 2 * k2),
                            k4 = f(s + h, y + h * k3);
      y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    if (integral) *integral = y[2];
    return y;
  };
  double lo = 0.2, hi = 2.0;
  auto g = [&](double n0) {
    const Eigen::Vector3d y = shoot(n0, nullptr);
    return y[1] - (nu - 1) * y[0];
  };
  const bool g_lo = g(lo) > 0;
  for (int it = 0; it < 60; ++it) {
    const double m = 0.5 * (lo + hi);
    ((g(m) > 0) == g_lo ? lo : hi) = m;
  }
  double integral = 0;
  shoot(0.5 * (lo + hi), &integral);
  return 0.5 * integral;
}

}  // namespace tf::sim::test
