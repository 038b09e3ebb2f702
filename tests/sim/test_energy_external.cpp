// Gravity, inertia and the vacuum: values, gradients and Hessians against independent
// computations and central differences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "energy_test_support.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/external_energy.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

TEST(LumpedMasses, SumToTheSheetsMassAndSplitInThirds) {
  Sheet s = grid_sheet(4, 3, 0.01, 1e-3);
  Params p;
  const Eigen::VectorXd m = lumped_masses(s, p);
  EXPECT_NEAR(m.sum(), p.density_kg_per_m3 * 4 * 3 * 1e-4 * 1e-3, 1e-15);
  // A corner vertex of the grid touches one or two faces of area 0.5e-4 m^2.
  int corner_faces = 0;
  for (int f = 0; f < s.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) corner_faces += s.F(f, c) == 0;
  EXPECT_NEAR(m[0], corner_faces * p.density_kg_per_m3 * 0.5e-4 * 1e-3 / 3, 1e-18);
}

TEST(GravityEnergy, ValueGradientNoHessian) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  Params p;
  GravityEnergy G(s, p);
  const Eigen::VectorXd x = perturbed(s, 1e-2, 1);
  double expected = 0;
  for (int v = 0; v < s.num_vertices(); ++v) expected += G.masses()[v] * p.gravity_m_per_s2 * x[3 * v + 2];
  Triplets t;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  EXPECT_NEAR(G.evaluate(x, &g, &t, true), expected, 1e-15);
  EXPECT_TRUE(t.empty());
  for (int v = 0; v < s.num_vertices(); ++v) {
    EXPECT_EQ(g[3 * v], 0.0);
    EXPECT_NEAR(g[3 * v + 2], G.masses()[v] * p.gravity_m_per_s2, 1e-18);
  }
}

TEST(InertiaEnergy, ValueGradientHessian) {
  Sheet s = grid_sheet(2, 2, 0.01, 1e-3);
  const Eigen::VectorXd m = lumped_masses(s, Params{});
  const Eigen::VectorXd xhat = perturbed(s, 1e-3, 2), x = perturbed(s, 1e-3, 3);
  const double dt = 1e-3;
  InertiaEnergy I(m, dt, xhat);
  double expected = 0;
  for (int v = 0; v < s.num_vertices(); ++v)
    expected += 0.5 * m[v] * (x.segment<3>(3 * v) - xhat.segment<3>(3 * v)).squaredNorm() / (dt * dt);
  EXPECT_NEAR(I.evaluate(x, nullptr, nullptr, false), expected, 1e-12 * expected);
  const FdErrors err = finite_difference_errors(I, x, 1e-7);
  EXPECT_LT(err.gradient, 1e-7);
  EXPECT_LT(err.hessian, 1e-7);
  EXPECT_THROW(InertiaEnergy(m, 0.0, xhat), Error);
}

TEST(VacuumEnergy, GradientIsPressureTimesAreaWeightedNormalAtInteriorVertices) {
  Sheet s = grid_sheet(4, 4, 0.01, 1e-3);
  const double p = 8e4;
  VacuumEnergy vac(s, p, Eigen::Vector3d(0.003, -0.002, -0.15));
  const Eigen::VectorXd x = perturbed(s, 3e-3, 4);
  const Eigen::VectorXd g = gradient(vac, x);
  // Independent: sum over faces of p * (area * unit normal) / 3 = p/6 (x1 - x0) x (x2 - x0).
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(x.size());
  for (int f = 0; f < s.num_faces(); ++f) {
    const Eigen::Vector3d x0 = x.segment<3>(3 * s.F(f, 0)), x1 = x.segment<3>(3 * s.F(f, 1)),
                          x2 = x.segment<3>(3 * s.F(f, 2));
    const Eigen::Vector3d area_normal = 0.5 * (x1 - x0).cross(x2 - x0);
    for (int c = 0; c < 3; ++c) expected.segment<3>(3 * s.F(f, c)) += p * area_normal / 3.0;
  }
  int interior = 0;
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (s.state[v] != VertexState::kFree) continue;
    ++interior;
    EXPECT_LT((g.segment<3>(3 * v) - expected.segment<3>(3 * v)).norm(), 1e-10 * expected.segment<3>(3 * v).norm())
        << "vertex " << v;
  }
  EXPECT_EQ(interior, 9);
}

TEST(VacuumEnergy, PullsTheFlatSheetDownByPressureTimesVertexArea) {
  Sheet s = grid_sheet(4, 4, 0.01, 1e-3);
  const double p = 8e4;
  VacuumEnergy vac(s, p, Eigen::Vector3d(0, 0, -0.1));
  Eigen::VectorXd x = flatten(s.X_flat);
  const Eigen::VectorXd g = gradient(vac, x);
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (s.state[v] != VertexState::kFree) continue;
    // Interior vertices of the grid touch faces of total area 3e-4 or 4e-4 m^2 ... of half cells.
    double star = 0;
    for (int f = 0; f < s.num_faces(); ++f)
      for (int c = 0; c < 3; ++c) star += s.F(f, c) == v ? 0.5e-4 : 0.0;
    const Eigen::Vector3d force = -g.segment<3>(3 * v);
    EXPECT_NEAR(force.z(), -p * star / 3.0, 1e-9);  // down, opposite the +z normal
    EXPECT_NEAR(force.head<2>().norm(), 0.0, 1e-9);
  }
  // Value: cone from a point 0.1 m below a flat sheet of area 16e-4 m^2: V = A h / 3.
  EXPECT_NEAR(vac.evaluate(x, nullptr, nullptr, false), p * 16e-4 * 0.1 / 3.0, 1e-9);
  // Lifting one interior vertex by dz adds the tent's volume, star area * dz / 3, exactly.
  const int v = 6;
  double star = 0;
  for (int f = 0; f < s.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) star += s.F(f, c) == v ? 0.5e-4 : 0.0;
  const double e0 = vac.evaluate(x, nullptr, nullptr, false);
  x[3 * v + 2] += 0.02;
  EXPECT_NEAR(vac.evaluate(x, nullptr, nullptr, false) - e0, p * star * 0.02 / 3.0, 1e-9);
}

TEST(VacuumEnergy, HessianSymmetricAndMatchesCentralDifferences) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  VacuumEnergy vac(s, 5e4, Eigen::Vector3d(0.01, 0.0, -0.05));
  const Eigen::VectorXd x = perturbed(s, 3e-3, 5);
  const Eigen::MatrixXd H = dense_hessian(vac, x, true);
  EXPECT_LT((H - H.transpose()).norm(), 1e-12 * H.norm());
  const FdErrors err = finite_difference_errors(vac, x, 1e-6);
  EXPECT_LT(err.gradient, 1e-8);
  EXPECT_LT(err.hessian, 1e-8);  // V is cubic: central differences are exact up to round-off
  vac.set_pressure(0.0);
  EXPECT_EQ(gradient(vac, x).norm(), 0.0);
}
