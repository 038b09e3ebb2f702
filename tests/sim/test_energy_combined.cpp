// Elastic + viscous terms evaluated as one (combined_energy.hpp) against the two terms
// evaluated separately: value, gradient and unprojected Hessian agree to round-off; where no
// element needs a projection the projected Hessians agree too; the projected combined Hessian
// is PSD; finite differences; which terms combine_elastic_and_viscous_terms pairs up.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "energy_test_support.hpp"
#include "tf/sim/forming/combined_energy.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/external_energy.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

namespace {
// A sheet with a non-trivial rest state: rest lengths 3 % shorter than flat (so the flat
// state is stretched), rest angles varying, thickness varying per face.
Sheet shaped_sheet() {
  Sheet s = grid_sheet(4, 4, 0.01, 1e-3);
  for (int f = 0; f < s.num_faces(); ++f) {
    s.rest_sq_len.row(f) *= 0.97 * 0.97;
    s.thickness[f] = 1e-3 * (0.8 + 0.02 * f);
  }
  for (int e = 0; e < static_cast<int>(s.hinges.size()); ++e) s.rest_angle[e] = 0.04 * ((e % 5) - 2);
  return s;
}

struct Separate {
  double value;
  Eigen::VectorXd grad;
  Eigen::MatrixXd hess;
};
Separate sum_of(const EnergyTerm& a, const EnergyTerm& b, const Eigen::VectorXd& x, bool project) {
  Separate r{0, Eigen::VectorXd::Zero(x.size()), {}};
  r.value = a.evaluate(x, &r.grad, nullptr, false) + b.evaluate(x, &r.grad, nullptr, false);
  r.hess = dense_hessian(a, x, project) + dense_hessian(b, x, project);
  return r;
}

// The combined term C of E and V: value, gradient and unprojected Hessian equal the separate
// sum to round-off, and its derivatives match central differences.
void expect_equals_sum(const EnergyTerm& C, const EnergyTerm& E, const EnergyTerm& V, const Eigen::VectorXd& x) {
  const Separate sep = sum_of(E, V, x, false);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  EXPECT_NEAR(C.evaluate(x, &g, nullptr, false), sep.value, 1e-12 * sep.value);
  EXPECT_LT((g - sep.grad).norm(), 1e-12 * sep.grad.norm());
  EXPECT_LT((dense_hessian(C, x, false) - sep.hess).norm(), 1e-12 * sep.hess.norm());
  const FdErrors err = finite_difference_errors(C, x, 1e-8);
  EXPECT_LT(err.gradient, 1e-6);
  EXPECT_LT(err.hessian, 1e-5);
}

double min_eigenvalue_ratio(const Eigen::MatrixXd& H) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  return eig.eigenvalues()[0] / eig.eigenvalues().cwiseAbs().maxCoeff();
}
}  // namespace

TEST(CombinedMembrane, EqualsTheSumOfElasticAndViscousTerms) {
  const Sheet s = shaped_sheet();
  const Params p = paper_material();
  const Eigen::VectorXd xk = perturbed(s, 5e-4, 1), x = perturbed(s, 1e-3, 2);
  const MembraneEnergy E(s, p);
  const ViscousMembraneEnergy V(s, p, 1e-4, xk);  // o/dt = 0.25: both parts matter
  const CombinedMembraneEnergy C(E, V);
  expect_equals_sum(C, E, V, x);
}

TEST(CombinedMembrane, ProjectedEqualsSeparateWhereNothingIsCompressedAndIsPsdWhereSomethingIs) {
  const Sheet s = shaped_sheet();
  const Params p = paper_material();
  const MembraneEnergy E(s, p);
  // Flat sheet, rest 3 % shorter: every edge stretched in both parts (the viscous reference is
  // a copy of the flat state shrunk by 1 %), so no block is projected.
  const Eigen::VectorXd flat = flatten(s.X_flat);
  const ViscousMembraneEnergy V(s, p, 1e-4, 0.99 * flat);
  const CombinedMembraneEnergy C(E, V);
  const Eigen::MatrixXd Hc = dense_hessian(C, flat, true);
  EXPECT_LT((Hc - sum_of(E, V, flat, true).hess).norm(), 1e-12 * Hc.norm());
  EXPECT_LT((Hc - dense_hessian(C, flat, false)).norm(), 1e-12 * Hc.norm());
  // A state compressed by 10 %: projections happen; the combined block is PSD and differs from
  // the unprojected one.
  const Eigen::VectorXd squeezed = 0.9 * perturbed(s, 3e-4, 4);
  const Eigen::MatrixXd Hp = dense_hessian(C, squeezed, true), Hu = dense_hessian(C, squeezed, false);
  EXPECT_LT(min_eigenvalue_ratio(Hu), -1e-6);
  EXPECT_GE(min_eigenvalue_ratio(Hp), -1e-12);
  // And the projected sum is at least as close to the true Hessian as the sum of projections.
  const Eigen::MatrixXd Hs = sum_of(E, V, squeezed, true).hess;
  EXPECT_LE((Hp - Hu).norm(), (Hs - Hu).norm() * (1 + 1e-12));
}

TEST(CombinedBending, EqualsTheSumOfElasticAndViscousTerms) {
  const Sheet s = shaped_sheet();
  const Params p = paper_material();
  const Eigen::VectorXd xk = perturbed(s, 5e-4, 3), x = perturbed(s, 1e-3, 5);
  const BendingEnergy E(s, p);
  const ViscousBendingEnergy V(s, p, 1e-5, xk);  // o/dt = 2.5
  const CombinedBendingEnergy C(E, V);
  expect_equals_sum(C, E, V, x);
}

TEST(CombinedBending, ProjectedBlocksArePsdForBothProjections) {
  Sheet s = shaped_sheet();
  const Params p = paper_material();
  const Eigen::VectorXd xk = perturbed(s, 1e-3, 6), x = perturbed(s, 2e-3, 7);
  for (HingePsd psd : {HingePsd::kEigenClamp, HingePsd::kGaussNewton}) {
    const BendingEnergy E(s, p, psd);
    const ViscousBendingEnergy V(s, p, 1e-5, xk, psd);
    const CombinedBendingEnergy C(E, V);
    EXPECT_LT(min_eigenvalue_ratio(dense_hessian(C, x, false)), -1e-6);  // the exact one is indefinite
    EXPECT_GE(min_eigenvalue_ratio(dense_hessian(C, x, true)), -1e-12);
  }
  // With every rest angle equal to the current angle (both parts) the exact block is 2 K g g^T:
  // the projected, the Gauss-Newton and the separate blocks are all the same matrix.
  const Eigen::VectorXd y = perturbed(s, 2e-3, 8);
  for (int e = 0; e < static_cast<int>(s.hinges.size()); ++e) {
    const Hinge& h = s.hinges[e];
    s.rest_angle[e] = dihedral_angle(y.segment<3>(3 * h.v0), y.segment<3>(3 * h.v1), y.segment<3>(3 * h.v2),
                                     y.segment<3>(3 * h.v3));
  }
  const BendingEnergy Ee(s, p, HingePsd::kEigenClamp), Eg(s, p, HingePsd::kGaussNewton);
  const ViscousBendingEnergy Ve(s, p, 1e-5, y, HingePsd::kEigenClamp), Vg(s, p, 1e-5, y, HingePsd::kGaussNewton);
  const CombinedBendingEnergy Ce(Ee, Ve), Cg(Eg, Vg);
  const Eigen::MatrixXd exact = dense_hessian(Ce, y, false);
  EXPECT_GT(exact.norm(), 0.0);
  EXPECT_LT((dense_hessian(Ce, y, true) - exact).norm(), 1e-12 * exact.norm());
  EXPECT_LT((dense_hessian(Cg, y, true) - exact).norm(), 1e-12 * exact.norm());
  EXPECT_LT((sum_of(Ee, Ve, y, true).hess - exact).norm(), 1e-12 * exact.norm());
}

TEST(CombineTerms, PairsElasticWithViscousOfTheSameSheetAndKeepsTheRestInOrder) {
  const Sheet s = shaped_sheet(), other = shaped_sheet();
  const Params p = paper_material();
  const Eigen::VectorXd xk = flatten(s.X_flat);
  const MembraneEnergy m(s, p);
  const BendingEnergy b(s, p);
  const GravityEnergy gravity(s, p);
  const ViscousMembraneEnergy vm(s, p, 1e-3, xk);
  const ViscousBendingEnergy vb(s, p, 1e-3, xk);
  const ViscousBendingEnergy vb_other(other, p, 1e-3, xk);
  std::vector<std::unique_ptr<EnergyTerm>> storage;
  const auto out = combine_elastic_and_viscous_terms({&m, &b, &gravity, &vm, &vb_other, &vb}, &storage);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0]->name(), "membrane + viscous membrane");
  EXPECT_EQ(out[1]->name(), "bending + viscous bending");
  EXPECT_EQ(out[2], &gravity);
  EXPECT_EQ(out[3], &vb_other);  // another sheet's term is not combined
  EXPECT_EQ(storage.size(), 2u);
  // The combined list has the same value as the original one.
  const Eigen::VectorXd x = perturbed(s, 1e-3, 9);
  double sep = 0, comb = 0;
  for (const EnergyTerm* t : {static_cast<const EnergyTerm*>(&m), static_cast<const EnergyTerm*>(&b),
                              static_cast<const EnergyTerm*>(&vm), static_cast<const EnergyTerm*>(&vb)})
    sep += t->evaluate(x, nullptr, nullptr, false);
  for (int i = 0; i < 2; ++i) comb += out[i]->evaluate(x, nullptr, nullptr, false);
  EXPECT_NEAR(comb, sep, 1e-12 * sep);
  // Terms of different sheets cannot be combined explicitly either.
  EXPECT_THROW(CombinedBendingEnergy(b, vb_other), Error);
}
