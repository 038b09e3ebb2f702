// Dihedral angle and the hinge bending energy: known angles, gradient and Hessian against
// central differences at random, folded, flat and near-flat states, rigid-motion invariance,
// PSD projection of the 12x12 blocks.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "energy_test_support.hpp"
#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/forming/dihedral_angle.hpp"
#include "tf/sim/forming/psd_projection.hpp"

using namespace tf::sim;
using namespace tf::sim::test;
using V3 = Eigen::Vector3d;

namespace {
// Hinge along x: left face (x0, x1, x2) in the plane z = 0 (normal +z), x3 rotated by phi
// about the edge from its flat position (0.5, -1, 0) towards +z.
void folded_hinge(double phi, V3 x[4]) {
  x[0] = V3(0, 0, 0);
  x[1] = V3(1, 0, 0);
  x[2] = V3(0.3, 0.8, 0);
  x[3] = V3(0.6, -std::cos(phi), std::sin(phi));
}

// Central differences of dihedral_angle's value (gradient) and gradient (Hessian).
void dihedral_fd_errors(const V3 x[4], double h, double* grad_err, double* hess_err) {
  Vec12 g;
  Mat12 H;
  dihedral_angle(x[0], x[1], x[2], x[3], &g, &H);
  Vec12 g_fd;
  Mat12 H_fd;
  for (int i = 0; i < 12; ++i) {
    V3 xp[4] = {x[0], x[1], x[2], x[3]}, xm[4] = {x[0], x[1], x[2], x[3]};
    xp[i / 3][i % 3] += h;
    xm[i / 3][i % 3] -= h;
    Vec12 gp, gm;
    const double tp = dihedral_angle(xp[0], xp[1], xp[2], xp[3], &gp, nullptr);
    const double tm = dihedral_angle(xm[0], xm[1], xm[2], xm[3], &gm, nullptr);
    g_fd[i] = (tp - tm) / (2 * h);
    H_fd.col(i) = (gp - gm) / (2 * h);
  }
  *grad_err = (g_fd - g).norm() / g.norm();
  *hess_err = (H_fd - H).norm() / H.norm();
}
}  // namespace

TEST(DihedralAngle, KnownFoldAngles) {
  for (double phi : {0.0, 1e-9, 1e-4, 0.3, 1.0, 2.0, 3.0, -0.7, -2.5}) {
    V3 x[4];
    folded_hinge(phi, x);
    // x3 rising to the side n0 points to gives a negative angle (see dihedral_angle.hpp).
    EXPECT_NEAR(dihedral_angle(x[0], x[1], x[2], x[3]), -phi, 1e-14) << phi;
  }
  // Scale and rigid motion do not change it.
  V3 x[4];
  folded_hinge(0.8, x);
  const Eigen::Matrix3d R = some_rotation(1.1, {1, -2, 0.5});
  for (auto& p : x) p = 0.01 * (R * p) + V3(1, 2, 3);
  EXPECT_NEAR(dihedral_angle(x[0], x[1], x[2], x[3]), -0.8, 1e-13);
}

TEST(DihedralAngle, GradientAndHessianMatchCentralDifferencesAtRandomStates) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    V3 x[4];
    for (auto& p : x) p = V3(u(rng), u(rng), u(rng));
    // Keep faces well shaped enough for differences with h = 1e-6 to be meaningful.
    const double a0 = (x[1] - x[0]).cross(x[2] - x[0]).norm(), a1 = (x[0] - x[1]).cross(x[3] - x[1]).norm();
    if (a0 < 0.1 || a1 < 0.1 || (x[1] - x[0]).norm() < 0.3) continue;
    double ge, he;
    dihedral_fd_errors(x, 1e-6, &ge, &he);
    EXPECT_LT(ge, 1e-8) << trial;
    EXPECT_LT(he, 1e-6) << trial;
  }
}

TEST(DihedralAngle, GradientAndHessianExactAtAndNearFlat) {
  for (double phi : {0.0, 1e-10, -1e-7, 1e-5, 1e-3, 3.0}) {
    V3 x[4];
    folded_hinge(phi, x);
    double ge, he;
    dihedral_fd_errors(x, 1e-6, &ge, &he);
    EXPECT_LT(ge, 1e-8) << phi;
    EXPECT_LT(he, 1e-6) << phi;
  }
  // At flat the gradient is the known one: d theta / d x2 = +-|e| n0 / |n0|^2, length 1 / height.
  V3 x[4];
  folded_hinge(0.0, x);
  Vec12 g;
  dihedral_angle(x[0], x[1], x[2], x[3], &g, nullptr);
  EXPECT_NEAR(g.segment<3>(6).norm(), 1.0 / 0.8, 1e-13);  // height of x2 over the edge
  EXPECT_NEAR(g.segment<3>(9).norm(), 1.0 / 1.0, 1e-13);  // height of x3
  EXPECT_NEAR(g.segment<3>(6).head<2>().norm(), 0.0, 1e-14);  // normal to the sheet
  // Translation invariance: the four vertex gradients sum to zero.
  EXPECT_LT((g.segment<3>(0) + g.segment<3>(3) + g.segment<3>(6) + g.segment<3>(9)).norm(), 1e-13);
}

TEST(BendingEnergy, SingleHingeValueMatchesFormula) {
  Sheet s = grid_sheet(1, 1, 0.01, 1e-3);  // two faces, one hinge along the diagonal
  ASSERT_EQ(s.hinges.size(), 1u);
  const Params p = paper_material();
  BendingEnergy E(s, p);
  Eigen::VectorXd x = flatten(s.X_flat);
  const Hinge& h = s.hinges[0];
  // Lift v3 off the plane: theta from the same function, energy from the paper's formula.
  x[3 * h.v3 + 2] += 0.004;
  const double theta = dihedral_angle(x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                                      x.segment<3>(3 * h.v3));
  const double l2 = 2e-4, As = 1e-4, hh = 1e-3;
  const double k = p.youngs_modulus_pa * hh * hh * hh / (12 * (1 - 0.35 * 0.35)) * 3 * l2 / As;
  EXPECT_NEAR(E.evaluate(x, nullptr, nullptr, false), k * theta * theta, 1e-12 * k * theta * theta);
  // Hand-computed angle: the lifted corner of a square split along its diagonal.
  const double height = std::sqrt(0.5) * 0.01;  // distance of v3 from the diagonal
  EXPECT_NEAR(std::abs(theta), std::atan2(0.004, height), 1e-12);
}

TEST(BendingEnergy, GradientAndHessianMatchCentralDifferences) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  for (int f = 0; f < s.num_faces(); ++f) s.thickness[f] = 1e-3 * (0.8 + 0.03 * f);
  for (int e = 0; e < static_cast<int>(s.hinges.size()); ++e) s.rest_angle[e] = 0.05 * ((e % 7) - 3);
  BendingEnergy E(s, paper_material());
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const FdErrors err = finite_difference_errors(E, perturbed(s, 2e-3, seed), 1e-7);
    EXPECT_LT(err.gradient, 1e-6) << seed;
    EXPECT_LT(err.hessian, 1e-5) << seed;
  }
}

TEST(BendingEnergy, FlatAndNearFlatStates) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  BendingEnergy E(s, paper_material());
  const Eigen::VectorXd flat = flatten(s.X_flat);
  // Exactly flat, rest angles zero: no energy, no force, Hessian 2k g g^T (PSD, nonzero).
  Eigen::VectorXd g = Eigen::VectorXd::Zero(flat.size());
  EXPECT_EQ(E.evaluate(flat, &g, nullptr, false), 0.0);
  EXPECT_EQ(g.norm(), 0.0);
  const Eigen::MatrixXd H = dense_hessian(E, flat, false);
  EXPECT_GT(H.norm(), 0.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  EXPECT_GE(eig.eigenvalues()[0], -1e-12 * eig.eigenvalues().maxCoeff());
  // Near flat: out-of-plane perturbations of 1e-7 m on a 1 cm mesh.
  Eigen::VectorXd x = flat;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1e-7, 1e-7);
  for (int v = 0; v < s.num_vertices(); ++v) x[3 * v + 2] += u(rng);
  const FdErrors err = finite_difference_errors(E, x, 1e-9);
  EXPECT_LT(err.gradient, 1e-6);
  EXPECT_LT(err.hessian, 1e-5);
}

TEST(BendingEnergy, ZeroEnergyAndForceUnderRigidMotion) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  BendingEnergy E(s, paper_material());
  const Eigen::VectorXd y = perturbed(s, 2e-3, 9);
  // Rest angles of the deformed state: rigid motions of it carry no energy.
  for (int e = 0; e < static_cast<int>(s.hinges.size()); ++e) {
    const Hinge& h = s.hinges[e];
    s.rest_angle[e] = dihedral_angle(y.segment<3>(3 * h.v0), y.segment<3>(3 * h.v1), y.segment<3>(3 * h.v2),
                                     y.segment<3>(3 * h.v3));
  }
  const Eigen::VectorXd ym = rigidly_moved(y, some_rotation(2.0, {0.3, 1, -1}), {0.5, 0.1, -2});
  Eigen::VectorXd g = Eigen::VectorXd::Zero(y.size());
  const double e = E.evaluate(ym, &g, nullptr, false);
  s.rest_angle.setZero();
  const double scale = E.evaluate(y, nullptr, nullptr, false);
  EXPECT_LT(e, 1e-20 * scale + 1e-30);
  EXPECT_LT(g.norm(), 1e-8 * gradient(E, y).norm());
}

TEST(BendingEnergy, ProjectedHingeHessianIsPsd) {
  V3 x[4];
  folded_hinge(0.6, x);
  Mat12 H;
  bending_hinge_energy(x[0], x[1], x[2], x[3], 0.1, 1.0, nullptr, &H);
  Eigen::SelfAdjointEigenSolver<Mat12> before(H);
  ASSERT_LT(before.eigenvalues()[0], -1e-6 * before.eigenvalues().maxCoeff());  // indefinite
  Mat12 P = H;
  EXPECT_TRUE(project_psd<12>(P));
  Eigen::SelfAdjointEigenSolver<Mat12> after(P);
  EXPECT_GE(after.eigenvalues()[0], -1e-12 * after.eigenvalues().maxCoeff());
  // The translation-reduced projection used by the energies gives the same matrix.
  Mat12 P2 = H;
  EXPECT_TRUE(project_psd_translation_invariant<12>(P2));
  EXPECT_LT((P2 - P).norm(), 1e-10 * P.norm());
  // At the rest angle the block is 2k g g^T: PSD already, returned unchanged.
  Mat12 R;
  bending_hinge_energy(x[0], x[1], x[2], x[3], -0.6, 1.0, nullptr, &R);
  Mat12 R2 = R;
  EXPECT_FALSE(project_psd<12>(R2));
  EXPECT_EQ(R2, R);
  EXPECT_FALSE(project_psd_translation_invariant<12>(R2));
  EXPECT_EQ(R2, R);
}

// The stretch along the hinge's edge, v_i = ((x_i - x0).e) e, is a null direction of the hinge
// block (psd_projection.hpp, project_psd_hinge): the angle's gradient is orthogonal to it and
// its Hessian maps it to zero, at folded, random and near-flat hinges; a direction that is not
// (the stretch across the edge) is not, so the check can fail. The projection in v's
// complement equals the plain one.
TEST(BendingEnergy, StretchAlongTheEdgeIsANullDirectionAndTheHingeProjectionMatchesThePlainOne) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int projected = 0;
  for (int t = 0; t < 40; ++t) {
    V3 x[4];
    folded_hinge(t < 10 ? 0.3 * t - 1.2 : (t < 20 ? 1e-7 * (t - 15) : 0.5 * u(rng)), x);
    if (t >= 20)
      for (V3& p : x) p += 0.2 * V3(u(rng), u(rng), u(rng));
    Vec12 g;
    Mat12 Ht;
    dihedral_angle(x[0], x[1], x[2], x[3], &g, &Ht);
    const V3 e = (x[1] - x[0]).normalized();
    const V3 n = (x[1] - x[0]).cross(x[2] - x[0]).normalized(), across = n.cross(e);
    Vec12 v, w;
    for (int i = 0; i < 4; ++i) {
      v.segment<3>(3 * i) = (x[i] - x[0]).dot(e) * e;
      w.segment<3>(3 * i) = (x[i] - x[0]).dot(across) * across;
    }
    EXPECT_LT(std::abs(g.dot(v)), 1e-13 * g.norm() * v.norm()) << t;
    EXPECT_LT((Ht * v).norm(), 1e-12 * Ht.norm() * v.norm()) << t;
    EXPECT_GT((Ht * w).norm() + std::abs(g.dot(w)), 1e-3 * (Ht.norm() + g.norm()) * w.norm()) << t;
    // The combined block with a rest angle off by 0.05 rad: indefinite, projected both ways.
    Mat12 H;
    bending_hinge_energy(x[0], x[1], x[2], x[3], dihedral_angle(x[0], x[1], x[2], x[3]) - 0.05, 0.7, nullptr, &H);
    Mat12 P = H, Q = H;
    const bool a = project_psd<12>(P);
    const bool b = project_psd_hinge(Q, x[0], x[1], x[2], x[3]);
    EXPECT_EQ(a, b) << t;
    EXPECT_LT((Q - P).norm(), 1e-10 * P.norm()) << t;
    projected += a;
  }
  EXPECT_GT(projected, 30);  // most of these blocks were indefinite
}

// The Gauss-Newton hinge block 2k g g^T (HingePsd::kGaussNewton, an option for project_psd)
// against central differences of the exact gradient: equal where the hinge is at its rest
// angle (the simulation's rest angles follow the current ones), off by exactly 2k delta H_theta
// elsewhere, always PSD, and the unprojected Hessian stays the exact one.
TEST(BendingEnergy, GaussNewtonBlockEqualsFiniteDifferenceHessianAtRestAngleAndIsPsd) {
  const double k = 0.7;
  for (double phi : {0.0, 0.4, 1.5, -2.2}) {
    V3 x[4];
    folded_hinge(phi, x);
    const double theta = dihedral_angle(x[0], x[1], x[2], x[3]);
    for (double delta : {0.0, 0.3}) {
      const double rest = theta - delta;
      // Central differences of the exact hinge gradient.
      Mat12 H_fd;
      for (int i = 0; i < 12; ++i) {
        V3 xp[4] = {x[0], x[1], x[2], x[3]}, xm[4] = {x[0], x[1], x[2], x[3]};
        xp[i / 3][i % 3] += 1e-7;
        xm[i / 3][i % 3] -= 1e-7;
        Vec12 gp, gm;
        bending_hinge_energy(xp[0], xp[1], xp[2], xp[3], rest, k, &gp, nullptr);
        bending_hinge_energy(xm[0], xm[1], xm[2], xm[3], rest, k, &gm, nullptr);
        H_fd.col(i) = (gp - gm) / 2e-7;
      }
      // The Gauss-Newton block through the hinge evaluation the energies use.
      std::vector<Hinge> hinges{Hinge{0, 1, 2, 3, 0, 1}};
      Eigen::VectorXd xs(12), rest_v(1);
      for (int a = 0; a < 4; ++a) xs.segment<3>(3 * a) = x[a];
      rest_v[0] = rest;
      const HingeSprings springs[1] = {{&rest_v, Eigen::VectorXd::Constant(1, k)}};
      auto block = [&](bool project, HingePsd psd) {
        Triplets t;
        evaluate_bending_hinges(hinges, springs, xs, nullptr, &t, project, psd);
        Eigen::SparseMatrix<double> H(12, 12);
        H.setFromTriplets(t.begin(), t.end());
        return Mat12(Eigen::MatrixXd(H));
      };
      const Mat12 gn = block(true, HingePsd::kGaussNewton);
      const Mat12 exact = block(false, HingePsd::kGaussNewton);
      EXPECT_LT((exact - H_fd).norm(), 1e-6 * H_fd.norm()) << phi << " " << delta;
      Vec12 g;
      Mat12 Ht;
      dihedral_angle(x[0], x[1], x[2], x[3], &g, &Ht);
      EXPECT_LT((gn - 2 * k * g * g.transpose()).norm(), 1e-14 * gn.norm());
      if (delta == 0.0) {
        EXPECT_LT((gn - H_fd).norm(), 1e-6 * H_fd.norm()) << phi;
      } else {
        EXPECT_GT((gn - H_fd).norm(), 1e-3 * H_fd.norm()) << phi;  // the dropped part is visible
        EXPECT_LT((exact - gn - 2 * k * delta * Ht).norm(), 1e-12 * exact.norm()) << phi;
      }
      Eigen::SelfAdjointEigenSolver<Mat12> eig(gn);
      EXPECT_GE(eig.eigenvalues()[0], -1e-12 * eig.eigenvalues().maxCoeff());
    }
  }
}

// kEigenClamp takes the Gauss-Newton block 2K g g^T where the curvature part is negligible,
// 2 |a| |H_theta|_F <= kNegligibleHingeCurvature 2K |g|^2 (bending_energy.hpp): there the
// block is exactly Gauss-Newton's and within twice that fraction of 2K |g|^2 of the clamped
// exact block; above it, the clamped exact block. Rest angles are set a chosen multiple of the
// threshold's angle change away, at folded, flat and random hinges, so both branches run.
TEST(BendingEnergy, NegligibleCurvatureTakesTheGaussNewtonBlockWithinItsBound) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const double k = 0.7, eta = kNegligibleHingeCurvature;
  int below = 0, above = 0;
  for (int t = 0; t < 30; ++t) {
    V3 x[4];
    folded_hinge(t < 10 ? 0.3 * t - 1.2 : 0.5 * u(rng), x);
    if (t >= 10)
      for (V3& p : x) p += 0.2 * V3(u(rng), u(rng), u(rng));
    Vec12 g;
    Mat12 Ht;
    const double theta = dihedral_angle(x[0], x[1], x[2], x[3], &g, &Ht);
    // |a| |H_theta| = eta K |g|^2 at delta_star (a = k delta, K = k).
    const double delta_star = eta * g.squaredNorm() / Ht.norm();
    for (double f : {0.5, 0.99, 1.01, 3.0, 50.0}) {
      const double delta = f * delta_star;
      std::vector<Hinge> hinges{Hinge{0, 1, 2, 3, 0, 1}};
      Eigen::VectorXd xs(12), rest_v(1);
      for (int a = 0; a < 4; ++a) xs.segment<3>(3 * a) = x[a];
      rest_v[0] = theta - delta;
      const HingeSprings springs[1] = {{&rest_v, Eigen::VectorXd::Constant(1, k)}};
      Triplets trip;
      evaluate_bending_hinges(hinges, springs, xs, nullptr, &trip, true, HingePsd::kEigenClamp);
      Eigen::SparseMatrix<double> S(12, 12);
      S.setFromTriplets(trip.begin(), trip.end());
      const Mat12 used = Mat12(Eigen::MatrixXd(S));
      const Mat12 gn = 2 * k * g * g.transpose();
      Mat12 clamped = gn + 2 * k * delta * Ht;
      project_psd<12>(clamped);
      if (f < 1) {
        ++below;
        EXPECT_LT((used - gn).norm(), 1e-14 * gn.norm()) << t << " " << f;
        EXPECT_LE((used - clamped).norm(), 2 * eta * 2 * k * g.squaredNorm() * (1 + 1e-9)) << t << " " << f;
      } else {
        ++above;
        EXPECT_LT((used - clamped).norm(), 1e-10 * clamped.norm()) << t << " " << f;
        if (f >= 3) {
          EXPECT_GT((used - gn).norm(), 1e-3 * eta * gn.norm()) << t << " " << f;
        }
      }
      Eigen::SelfAdjointEigenSolver<Mat12> eig(used);
      EXPECT_GE(eig.eigenvalues()[0], -1e-12 * eig.eigenvalues().maxCoeff());
    }
  }
  EXPECT_EQ(below, 60);
  EXPECT_EQ(above, 90);
}
