// Stretching energy: analytic values, gradient and Hessian against central differences,
// invariance under rigid motion, and the per-element PSD projection.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "energy_test_support.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/psd_projection.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

TEST(MembraneEnergy, UniaxialStretchMatchesClosedForm) {
  // One right triangle (legs 1 cm), stretched by lambda along x with y held: eps = diag(e, 0),
  // e = (lambda^2 - 1) / 2, W = 1/2 A Y h / (1 - nu^2) e^2 (tr eps^2 = tr(eps)^2 = e^2).
  Sheet s = grid_sheet(1, 1, 0.01, 1e-3);
  s.F.conservativeResize(1, 3);
  s.rest_sq_len.conservativeResize(1, 3);
  s.thickness.conservativeResize(1);
  const Params p = paper_material();
  MembraneEnergy E(s, p);
  Eigen::VectorXd x = flatten(s.X_flat);
  const double lambda = 1.3;
  for (int v = 0; v < s.num_vertices(); ++v) x[3 * v] *= lambda;
  const double e = 0.5 * (lambda * lambda - 1.0);
  const double A = 0.5 * 0.01 * 0.01;
  const double expected = 0.5 * A * p.youngs_modulus_pa * 1e-3 / (1 - 0.35 * 0.35) * e * e;
  EXPECT_NEAR(E.evaluate(x, nullptr, nullptr, false), expected, 1e-12 * expected);
}

TEST(MembraneEnergy, EquibiaxialStretchMatchesClosedForm) {
  // eps = e I: tr eps^2 = 2 e^2, (tr eps)^2 = 4 e^2 -> W = 1/2 A Y h / (1 - nu^2) e^2 (2 + 2 nu).
  Sheet s = grid_sheet(3, 2, 0.01, 1e-3);
  const Params p = paper_material();
  MembraneEnergy E(s, p);
  const double lambda = 1.1;
  const Eigen::VectorXd x = flatten(s.X_flat) * lambda;
  const double e = 0.5 * (lambda * lambda - 1.0);
  const double area = 3 * 2 * 1e-4;
  const double expected = 0.5 * area * p.youngs_modulus_pa * 1e-3 / (1 - 0.35 * 0.35) * e * e * (2 + 2 * 0.35);
  EXPECT_NEAR(E.evaluate(x, nullptr, nullptr, false), expected, 1e-12 * expected);
}

TEST(MembraneEnergy, GradientAndHessianMatchCentralDifferences) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  // Different thickness and rest shapes per face, so nothing is accidentally uniform.
  for (int f = 0; f < s.num_faces(); ++f) {
    s.thickness[f] = 1e-3 * (0.7 + 0.05 * f);
    s.rest_sq_len.row(f) *= 1.0 + 0.02 * (f % 5);
  }
  MembraneEnergy E(s, paper_material());
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Eigen::VectorXd x = perturbed(s, 2e-3, seed);
    const FdErrors err = finite_difference_errors(E, x, 1e-7);
    // Central differences: truncation O(h^2) ~ 1e-14 relative, round-off ~ 1e-16 / 1e-7.
    EXPECT_LT(err.gradient, 1e-7) << "seed " << seed;
    EXPECT_LT(err.hessian, 1e-6) << "seed " << seed;
  }
}

TEST(MembraneEnergy, ZeroEnergyAndForceUnderRigidMotion) {
  Sheet s = grid_sheet(4, 3, 0.01, 1e-3);
  MembraneEnergy E(s, paper_material());
  const Eigen::VectorXd x0 = flatten(s.X_flat);
  const Eigen::VectorXd x = rigidly_moved(x0, some_rotation(0.9, {1, 2, 3}), {0.3, -0.2, 0.15});
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  const double e = E.evaluate(x, &g, nullptr, false);
  // Reference: the energy of a 1 % stretch, to make "zero" relative.
  const double ref = E.evaluate(x0 * 1.01, nullptr, nullptr, false);
  EXPECT_LT(std::abs(e), 1e-12 * ref);
  EXPECT_LT(g.norm(), 1e-9 * gradient(E, x0 * 1.01).norm());
  // And of a deformed state: rigidly moving it changes neither the energy nor |force|.
  const Eigen::VectorXd y = perturbed(s, 1e-3, 7);
  const Eigen::VectorXd ym = rigidly_moved(y, some_rotation(-0.4, {0, 1, 1}), {1, 2, 3});
  EXPECT_NEAR(E.evaluate(ym, nullptr, nullptr, false), E.evaluate(y, nullptr, nullptr, false),
              1e-10 * E.evaluate(y, nullptr, nullptr, false));
  EXPECT_NEAR(gradient(E, ym).norm(), gradient(E, y).norm(), 1e-8 * gradient(E, y).norm());
}

TEST(MembraneEnergy, SeesTheSheetsRestShapeAndThicknessUpdates) {
  Sheet s = grid_sheet(2, 2, 0.01, 1e-3);
  MembraneEnergy E(s, paper_material());
  const Eigen::VectorXd x = flatten(s.X_flat) * 1.05;
  const double e1 = E.evaluate(x, nullptr, nullptr, false);
  s.thickness *= 2.0;
  EXPECT_NEAR(E.evaluate(x, nullptr, nullptr, false), 2.0 * e1, 1e-12 * e1);
  s.rest_sq_len *= 1.05 * 1.05;  // rest shape now equals the stretched one
  EXPECT_LT(E.evaluate(x, nullptr, nullptr, false), 1e-12 * e1);
}

TEST(PsdProjection, ProjectedMembraneHessianIsPsdAndPsdBlocksStayUnchanged) {
  const Params p = paper_material();
  const Eigen::Vector3d rest(2e-4, 1e-4, 1e-4);  // right triangle, legs 1 cm
  const Eigen::Matrix3d Q = membrane_quadratic_form(rest, p.youngs_modulus_pa * 1e-3, p.poisson_ratio);
  const Vec3 x0(0, 0, 0), x1(0.01, 0, 0), x2(0, 0.01, 0);
  // Compressed along x: indefinite block.
  Mat9 H;
  membrane_face_energy(x0, x1 * 0.8, x2, rest, Q, nullptr, &H);
  Eigen::SelfAdjointEigenSolver<Mat9> before(H);
  ASSERT_LT(before.eigenvalues()[0], -1e-6 * before.eigenvalues().cwiseAbs().maxCoeff());
  Mat9 P = H;
  EXPECT_TRUE(project_psd<9>(P));
  Eigen::SelfAdjointEigenSolver<Mat9> after(P);
  EXPECT_GE(after.eigenvalues()[0], -1e-12 * after.eigenvalues().maxCoeff());
  // The positive part is kept: P - H is PSD (only negative directions were lifted) and the
  // eigenvectors with positive eigenvalues keep them.
  EXPECT_NEAR(after.eigenvalues().maxCoeff(), before.eigenvalues().maxCoeff(), 1e-9 * before.eigenvalues().maxCoeff());
  Mat9 P2 = H;  // the translation-reduced projection the energy uses: the same matrix
  EXPECT_TRUE(project_psd_translation_invariant<9>(P2));
  EXPECT_LT((P2 - P).norm(), 1e-10 * P.norm());
  Eigen::SelfAdjointEigenSolver<Mat9> lift(P - H);
  EXPECT_GE(lift.eigenvalues()[0], -1e-9 * before.eigenvalues().maxCoeff());
  // Stretched: the block is PSD already and must come back bit for bit.
  Mat9 S;
  membrane_face_energy(x0, x1 * 1.2, x2 * 1.1, rest, Q, nullptr, &S);
  Mat9 S2 = S;
  EXPECT_FALSE(project_psd<9>(S2));
  EXPECT_EQ(S2, S);
  EXPECT_FALSE(project_psd_translation_invariant<9>(S2));
  EXPECT_EQ(S2, S);
}

TEST(PsdProjection, AssembledProjectedHessianIsPsd) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  MembraneEnergy E(s, paper_material());
  const Eigen::VectorXd x = perturbed(s, 3e-3, 11) * 0.9;  // compressed: indefinite blocks
  const Eigen::MatrixXd H = dense_hessian(E, x, false);
  const Eigen::MatrixXd P = dense_hessian(E, x, true);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eh(H), ep(P);
  EXPECT_LT(eh.eigenvalues()[0], 0.0);
  EXPECT_GE(ep.eigenvalues()[0], -1e-10 * ep.eigenvalues().maxCoeff());
}
