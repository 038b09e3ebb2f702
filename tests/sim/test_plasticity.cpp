// Plasticity: no flow below yield, creep relaxation at the analytic rate above it, convergence
// of the stepped result under a driven stretch, the rest pose reproducing the plastic strain,
// degenerate rest shapes reported, thickness x area conserved, rest angles following.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "energy_test_support.hpp"
#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/plasticity.hpp"

using namespace tf::sim;
using namespace tf::sim::test;

namespace {

// A strip 6 x 1 cells of 1 cm; positions with x scaled by lambda (y, z unchanged): every face
// has the flat-frame strain (e, 0, 0), e = (lambda^2 - 1) / 2.
Eigen::VectorXd stretched_x(const Sheet& s, double e) {
  Eigen::VectorXd x = flatten(s.X_flat);
  const double lambda = std::sqrt(1.0 + 2.0 * e);
  for (int v = 0; v < s.num_vertices(); ++v) x[3 * v] *= lambda;
  return x;
}

Params creep_params(double c_creep, double c_yield) {
  Params p;
  p.creep_per_s = c_creep;
  p.yield_strain = c_yield;
  return p;
}

}  // namespace

TEST(Plasticity, CreepFactorIsTheExactDecayAndThePapersFactorForSmallSteps) {
  EXPECT_NEAR(creep_factor(500, 1e-3), 1 - std::exp(-0.5), 1e-15);
  EXPECT_NEAR(creep_factor(500, 1e-9) / (500 * 1e-9), 1.0, 1e-6);  // dt c_creep in the limit
  EXPECT_LE(creep_factor(1000, 10.0), 1.0);                           // never overshoots
  EXPECT_EQ(creep_factor(0, 1.0), 0.0);
}

TEST(Plasticity, TotalStrainOfUniformStretch) {
  Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
  const Eigen::VectorXd x = stretched_x(s, 0.2);
  for (int f = 0; f < s.num_faces(); ++f) EXPECT_LT((total_strain(s, x, f) - Vec3(0.2, 0, 0)).norm(), 1e-12);
}

TEST(Plasticity, NoPlasticFlowBelowYield) {
  Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
  const auto rest0 = s.rest_sq_len;
  const Eigen::VectorXd x = stretched_x(s, 0.099);  // ||eps||_F = 0.099 < 0.1
  for (int step = 0; step < 100; ++step) {
    const PlasticityReport r = update_plastic_strain(s, x, creep_params(500, 0.1), 0.01);
    EXPECT_EQ(r.yielded_faces, 0);
  }
  EXPECT_EQ(s.plastic_strain.norm(), 0.0);
  EXPECT_LT((s.rest_sq_len - rest0).norm(), 1e-18);
  // Simple shear x += g y: eps = [[0, g/2], [g/2, g^2/2]]. ||.||_F counts e12 twice:
  // g = 0.140 gives 0.0995 (no flow), g = 0.142 gives 0.1009 (flow), although the spectral
  // norm of the latter is only 0.075: the test tells the two norms apart.
  auto sheared = [&](double g) {
    Eigen::VectorXd y = flatten(s.X_flat);
    for (int v = 0; v < s.num_vertices(); ++v) y[3 * v] += g * s.X_flat(v, 1);
    return y;
  };
  EXPECT_EQ(update_plastic_strain(s, sheared(0.140), creep_params(500, 0.1), 0.01).yielded_faces, 0);
  EXPECT_EQ(s.plastic_strain.norm(), 0.0);
  EXPECT_EQ(update_plastic_strain(s, sheared(0.142), creep_params(500, 0.1), 0.01).yielded_faces, s.num_faces());
  EXPECT_GT(s.plastic_strain.norm(), 0.0);
}

TEST(Plasticity, HeldStripRelaxesAtTheCreepRate) {
  // Held at total strain e above yield: eps^e(t) = e exp(-c t) exactly, for any step size.
  // Through the rest pose, the membrane energy relaxes as the closed form
  //   W(t) = 1/2 A_rest Y h / (1 - nu^2) ((e - p) / (1 + 2 p))^2,  p = e (1 - exp(-c t)),
  // (rest length along x grows to sqrt(1 + 2p), the elastic Green strain in the rest frame is
  // (lambda^2 / lambda_p^2 - 1) / 2, A_rest = A sqrt(1 + 2p)).
  const double e = 0.3, c = 500, A = 6e-4, h = 1e-3;
  for (double dt : {1e-4, 1e-3, 4e-3}) {
    Sheet s = grid_sheet(6, 1, 0.01, h);
    const Params params = creep_params(c, 0.1);
    MembraneEnergy membrane(s, params);
    const Eigen::VectorXd x = stretched_x(s, e);
    double t = 0;
    for (int step = 0; step < static_cast<int>(std::round(0.01 / dt)); ++step) {
      const PlasticityReport r = update_plastic_strain(s, x, params, dt);
      ASSERT_EQ(r.yielded_faces, s.num_faces());
      t += dt;
      const double elastic_expected = e * std::exp(-c * t);
      for (int f = 0; f < s.num_faces(); ++f) {
        const Vec3 ee = total_strain(s, x, f) - s.plastic_strain.row(f).transpose();
        EXPECT_NEAR(ee[0], elastic_expected, 1e-12) << "dt " << dt << " t " << t;
        EXPECT_NEAR(ee[1], 0.0, 1e-12);
        EXPECT_NEAR(ee[2], 0.0, 1e-12);
      }
      const double p = e * (1 - std::exp(-c * t));
      const double eps_rest = (e - p) / (1 + 2 * p);
      const double W = 0.5 * A * std::sqrt(1 + 2 * p) * params.youngs_modulus_pa * h /
                       (1 - params.poisson_ratio * params.poisson_ratio) * eps_rest * eps_rest;
      EXPECT_NEAR(membrane.evaluate(x, nullptr, nullptr, false), W, 1e-9 * W + 1e-18) << "dt " << dt << " t " << t;
    }
  }
}

TEST(Plasticity, SteppedResultConvergesUnderADrivenStretch) {
  // eps(t) = r t along x, yield c_y: with u = eps - eps^p, u' = r - c u after the onset
  // t0 = c_y / r, u(t0) = c_y, so eps^p(T) = r T - r / c - (c_y - r / c) exp(-c (T - t0)).
  // The stepped scheme (strain held over each step, yield tested at step ends) is first order.
  const double r = 20.0, c = 500, cy = 0.05, T = 0.02;
  const double t0 = cy / r;
  const double exact = r * T - r / c - (cy - r / c) * std::exp(-c * (T - t0));
  double previous_error = 0;
  for (int n : {20, 40, 80, 160, 320}) {
    Sheet s = grid_sheet(2, 1, 0.01, 1e-3);
    const double dt = T / n;
    for (int k = 1; k <= n; ++k) update_plastic_strain(s, stretched_x(s, r * k * dt), creep_params(c, cy), dt);
    const double error = std::abs(s.plastic_strain(0, 0) - exact);
    if (previous_error > 0) {
      EXPECT_LT(error, 0.6 * previous_error) << n;   // halving dt roughly halves the error
      EXPECT_GT(error, 0.35 * previous_error) << n;  // ... and first order, as argued
    }
    previous_error = error;
  }
  EXPECT_LT(previous_error, 2e-3 * exact);
}

TEST(Plasticity, RestPoseReproducesThePlasticStrain) {
  Sheet s = grid_sheet(4, 4, 0.01, 1e-3);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int f = 0; f < s.num_faces(); ++f) s.plastic_strain.row(f) << u(rng), 0.5 * u(rng), u(rng);
  rebuild_rest_pose(s);
  for (int f = 0; f < s.num_faces(); ++f) {
    // Independent: embed the rest triangle (Appendix) and take 1/2 (F^T F - I) against the flat one.
    Vec2 r0, r1, r2;
    ASSERT_TRUE(triangle_from_sq_lengths(s.rest_sq_len.row(f).transpose(), r0, r1, r2));
    const Vec2 q0 = s.X_flat.row(s.F(f, 0)).head<2>(), q1 = s.X_flat.row(s.F(f, 1)).head<2>(),
               q2 = s.X_flat.row(s.F(f, 2)).head<2>();
    const Mat2 eps = green_strain_from_deformation_gradient(q0, q1, q2, Vec3(r0.x(), r0.y(), 0), Vec3(r1.x(), r1.y(), 0),
                                                            Vec3(r2.x(), r2.y(), 0));
    EXPECT_LT((strain_vector(eps) - s.plastic_strain.row(f).transpose()).norm(), 1e-12) << "face " << f;
  }
}

TEST(Plasticity, DegenerateRestShapeIsReportedWithTheFace) {
  Sheet s = grid_sheet(2, 2, 0.01, 1e-3);
  s.plastic_strain.row(3) << -0.6, 0.0, 0.0;  // I + 2 eps^p not positive definite
  try {
    rebuild_rest_pose(s);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("face 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(update_plastic_strain(s, flatten(s.X_flat), creep_params(500, 0.1), 0.0), Error);
}

TEST(Plasticity, ThicknessTimesAreaConservedPerFace) {
  Sheet s = grid_sheet(4, 4, 0.01, 1e-3);
  const Eigen::VectorXd x = perturbed(s, 3e-3, 12) * 1.3;
  update_thickness(s, x);
  for (int f = 0; f < s.num_faces(); ++f) {
    const Vec3 x0 = x.segment<3>(3 * s.F(f, 0)), x1 = x.segment<3>(3 * s.F(f, 1)), x2 = x.segment<3>(3 * s.F(f, 2));
    const double area = 0.5 * (x1 - x0).cross(x2 - x0).norm();
    EXPECT_NEAR(s.thickness[f] * area, s.volume[f], 1e-15 * s.volume[f] + 1e-24);
    EXPECT_NEAR(s.volume[f], 1e-3 * 0.5e-4, 1e-18);  // unchanged
  }
  Eigen::VectorXd collapsed = x;
  for (int c = 0; c < 3; ++c) collapsed.segment<3>(3 * s.F(0, c)) = x.segment<3>(3 * s.F(0, 0));
  EXPECT_THROW(update_thickness(s, collapsed), Error);
}

TEST(Plasticity, UpdateAfterStepSetsRestAnglesToTheCurrentShape) {
  Sheet s = grid_sheet(3, 3, 0.01, 1e-3);
  const Params params = creep_params(500, 0.1);
  const Eigen::VectorXd x = perturbed(s, 2e-3, 13);
  BendingEnergy bending(s, params);
  ASSERT_GT(bending.evaluate(x, nullptr, nullptr, false), 0.0);
  update_after_step(s, x, params, 1e-3);
  EXPECT_LT(bending.evaluate(x, nullptr, nullptr, false), 1e-30);
}
