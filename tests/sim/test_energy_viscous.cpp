// Viscous stretching and bending: (o / dt) times the elastic energy with x_k as reference,
// checked against the elastic classes on a sheet whose rest state is x_k, plus finite
// differences, zero at x = x_k, the 1/dt scaling and input errors.
#include <gtest/gtest.h>

#include "energy_test_support.hpp"
#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/forming/dihedral_angle.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/viscous_energy.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

namespace {
// A copy of s whose elastic rest state is the configuration x (lengths and angles).
Sheet rest_at(const Sheet& s, const Eigen::VectorXd& x) {
  Sheet r = s;
  for (int f = 0; f < s.num_faces(); ++f)
    r.rest_sq_len.row(f) = squared_edge_lengths(x.segment<3>(3 * s.F(f, 0)), x.segment<3>(3 * s.F(f, 1)),
                                                x.segment<3>(3 * s.F(f, 2)))
                               .transpose();
  for (size_t e = 0; e < s.hinges.size(); ++e) {
    const Hinge& h = s.hinges[e];
    r.rest_angle[e] = dihedral_angle(x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                                     x.segment<3>(3 * h.v3));
  }
  return r;
}
}  // namespace

TEST(ViscousMembrane, EqualsScaledElasticEnergyWithPreviousStepAsRest) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  const Params p = paper_material();
  const double dt = 1e-3;
  const Eigen::VectorXd xk = perturbed(s, 1e-3, 1), x = perturbed(s, 1e-3, 2);
  ViscousMembraneEnergy V(s, p, dt, xk);
  const Sheet r = rest_at(s, xk);
  MembraneEnergy E(r, p);
  const double factor = p.viscosity_s / dt;
  const double ev = V.evaluate(x, nullptr, nullptr, false), ee = E.evaluate(x, nullptr, nullptr, false);
  EXPECT_NEAR(ev, factor * ee, 1e-12 * factor * ee);
  EXPECT_LT((gradient(V, x) - factor * gradient(E, x)).norm(), 1e-11 * factor * gradient(E, x).norm());
  // 1/dt: half the step, twice the energy.
  ViscousMembraneEnergy V2(s, p, dt / 2, xk);
  EXPECT_NEAR(V2.evaluate(x, nullptr, nullptr, false), 2 * ev, 1e-12 * ev);
  // reset() moves the reference.
  V2.reset(dt, x);
  EXPECT_LT(V2.evaluate(x, nullptr, nullptr, false), 1e-14 * ev);
}

TEST(ViscousMembrane, ZeroAtPreviousConfigurationAndFiniteDifferences) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  const Eigen::VectorXd xk = perturbed(s, 1e-3, 3);
  ViscousMembraneEnergy V(s, paper_material(), 2e-3, xk);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(xk.size());
  EXPECT_LT(std::abs(V.evaluate(xk, &g, nullptr, false)), 1e-18);
  EXPECT_LT(g.norm(), 1e-12);
  const FdErrors err = finite_difference_errors(V, perturbed(s, 1e-3, 4), 1e-7);
  EXPECT_LT(err.gradient, 1e-7);
  EXPECT_LT(err.hessian, 1e-6);
}

TEST(ViscousBending, EqualsScaledElasticEnergyWithPreviousStepAsRest) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  const Params p = paper_material();
  const double dt = 4e-3;
  const Eigen::VectorXd xk = perturbed(s, 1e-3, 5), x = perturbed(s, 1e-3, 6);
  ViscousBendingEnergy V(s, p, dt, xk);
  const Sheet r = rest_at(s, xk);
  BendingEnergy E(r, p);
  const double factor = p.viscosity_s / dt;
  const double ev = V.evaluate(x, nullptr, nullptr, false), ee = E.evaluate(x, nullptr, nullptr, false);
  EXPECT_NEAR(ev, factor * ee, 1e-11 * factor * ee);
  EXPECT_LT((gradient(V, x) - factor * gradient(E, x)).norm(), 1e-10 * factor * gradient(E, x).norm());
  const FdErrors err = finite_difference_errors(V, x, 1e-7);
  EXPECT_LT(err.gradient, 1e-6);
  EXPECT_LT(err.hessian, 1e-5);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(xk.size());
  EXPECT_LT(V.evaluate(xk, &g, nullptr, false), 1e-14 * ev);
  EXPECT_LT(g.norm(), 1e-10 * gradient(V, x).norm());
}

TEST(ViscousEnergy, BadReferenceIsAnError) {
  Sheet s = grid_sheet(2, 2, 0.01, 1e-3);
  const Eigen::VectorXd x = flatten(s.X_flat);
  EXPECT_THROW(ViscousMembraneEnergy(s, paper_material(), 0.0, x), Error);
  EXPECT_THROW(ViscousBendingEnergy(s, paper_material(), -1.0, x), Error);
  EXPECT_THROW(ViscousMembraneEnergy(s, paper_material(), 1e-3, Eigen::VectorXd::Zero(5)), Error);
  Eigen::VectorXd collapsed = x;
  collapsed.setZero();  // every face degenerate
  EXPECT_THROW(ViscousMembraneEnergy(s, paper_material(), 1e-3, collapsed), Error);
}
