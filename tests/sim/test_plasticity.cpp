// Plasticity: no flow below yield, creep relaxation at the analytic rate above it, convergence
// of the stepped result under a driven stretch, the rest pose reproducing the plastic strain,
// degenerate rest shapes reported, thickness x area conserved, rest angles following.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "energy_test_support.hpp"
#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"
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

// The held strip's state at total strain e with elastic strain eps_e along x in every face, and
// its membrane energy against the closed form through the rest pose:
//   W = 1/2 A_rest Y h / (1 - nu^2) ((e - p) / (1 + 2 p))^2,  p = e - eps_e,
// (rest length along x grows to sqrt(1 + 2p), the elastic Green strain in the rest frame is
// (lambda^2 / lambda_p^2 - 1) / 2, A_rest = A sqrt(1 + 2p)). `what` names the case in failures.
void expect_held_strip_state(const Sheet& s, const Eigen::VectorXd& x, const MembraneEnergy& membrane,
                             const Params& params, double A, double h, double e, double eps_e,
                             const std::string& what) {
  for (int f = 0; f < s.num_faces(); ++f) {
    const Vec3 ee = total_strain(s, x, f) - s.plastic_strain.row(f).transpose();
    EXPECT_NEAR(ee[0], eps_e, 1e-12) << what;
    EXPECT_NEAR(ee[1], 0.0, 1e-12) << what;
    EXPECT_NEAR(ee[2], 0.0, 1e-12) << what;
  }
  const double p = e - eps_e;
  const double eps_rest = (e - p) / (1 + 2 * p);
  const double W = 0.5 * A * std::sqrt(1 + 2 * p) * params.youngs_modulus_pa * h /
                   (1 - params.poisson_ratio * params.poisson_ratio) * eps_rest * eps_rest;
  EXPECT_NEAR(membrane.evaluate(x, nullptr, nullptr, false), W, 1e-9 * W + 1e-18) << what;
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

TEST(Plasticity, HeldStripRelaxesAtTheCreepRateUnderBothYieldReadings) {
  // Held at total strain e above yield, the creep law gives eps^e(t) = e exp(-c t) exactly, for
  // any step size. Read on the total strain (the paper's text) the yield test stays true and
  // eps^e decays to 0; read on the elastic strain (Mueller and Gross) the flow stops when eps^e
  // reaches c_yield: eps^e(t) = max(e exp(-c t), c_yield). Through the rest pose, the membrane
  // energy relaxes as the closed form of expect_held_strip_state.
  const double e = 0.3, c = 500, cy = 0.1, A = 6e-4, h = 1e-3;
  for (double reading : {0.0, 1.0})
    for (double dt : {1e-4, 1e-3, 4e-3}) {
      Sheet s = grid_sheet(6, 1, 0.01, h);
      Params params = creep_params(c, cy);
      params.yield_on_elastic_strain = reading;
      MembraneEnergy membrane(s, params);
      const Eigen::VectorXd x = stretched_x(s, e);
      double t = 0;
      for (int step = 0; step < static_cast<int>(std::round(0.01 / dt)); ++step) {
        const PlasticityReport r = update_plastic_strain(s, x, params, dt);
        t += dt;
        const double decayed = e * std::exp(-c * t);
        const double elastic_expected = reading == 0 ? decayed : std::max(decayed, cy);
        if (reading == 0 || decayed > cy) {
          ASSERT_EQ(r.yielded_faces, s.num_faces()) << t;
        }
        if (reading == 1 && e * std::exp(-c * (t - dt)) <= cy) {
          ASSERT_EQ(r.yielded_faces, 0) << t;
        }
        expect_held_strip_state(s, x, membrane, params, A, h, e, elastic_expected,
                                "reading " + std::to_string(reading) + " dt " + std::to_string(dt) + " t " +
                                    std::to_string(t));
      }
    }
}

namespace {
// The driven stretch eps(t) = r t along x of a one-cell strip, stepped n times to T.
double driven_plastic_strain(int n, double T, double r, const Params& params) {
  Sheet s = grid_sheet(2, 1, 0.01, 1e-3);
  const double dt = T / n;
  for (int k = 1; k <= n; ++k) update_plastic_strain(s, stretched_x(s, r * k * dt), params, dt);
  return s.plastic_strain(0, 0);
}
}  // namespace

TEST(Plasticity, SteppedResultConvergesUnderADrivenStretchOnTheTotalStrain) {
  // eps(t) = r t along x, yield c_y on the total strain: with u = eps - eps^p, u' = r - c u after
  // the onset t0 = c_y / r, u(t0) = c_y, so eps^p(T) = r T - r / c - (c_y - r / c) exp(-c (T - t0)).
  // Creeping faces follow the law exactly along the linear strain path (creep inside the step);
  // the error comes from the onset step alone (strain held at its end value), first order with
  // a small constant: measured 2.3e-6, 1.75e-6, 9.3e-7, 4.8e-7, 2.4e-7 at n = 20 ... 320. The
  // law of before (every step relaxed with the strain held at its end value, computed below)
  // was first order too, at 9.2e-3 ... 6.2e-4.
  const double r = 20.0, c = 500, cy = 0.05, T = 0.02;
  const double t0 = cy / r;
  const double exact = r * T - r / c - (cy - r / c) * std::exp(-c * (T - t0));
  double previous_error = 0;
  for (int n : {20, 40, 80, 160, 320}) {
    const double error = std::abs(driven_plastic_strain(n, T, r, creep_params(c, cy)) - exact);
    // Before: eps^p += (1 - exp(-c dt)) eps^e at every step end above yield.
    const double dt = T / n;
    double ep_before = 0;
    for (int k = 1; k <= n; ++k)
      if (r * k * dt > cy) ep_before += creep_factor(c, dt) * (r * k * dt - ep_before);
    std::printf("n = %d: error %.3g, with the law of before %.3g\n", n, error, std::abs(ep_before - exact));
    EXPECT_LT(error, 0.01 * std::abs(ep_before - exact)) << n;
    if (previous_error > 0 && n >= 80) {  // from T/40 on (the onset's place in its step settles)
      EXPECT_LT(error, 0.6 * previous_error) << n;   // halving dt roughly halves the error
      EXPECT_GT(error, 0.35 * previous_error) << n;  // ... first order, from the onset step
    }
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-5 * exact);
}

TEST(Plasticity, DrivenStretchOnTheElasticStrainStaysAtTheYieldSurface) {
  // Read on the elastic strain, with r / c < c_y the creep would pull eps^e below c_y, where
  // the flow stops: after the onset t0 = c_y / r the
  // elastic strain stays at c_y and eps^p(T) = r (T - t0), for any step that ends the onset
  // with eps^e below c_y after its relaxation (here every n). The total-strain reading gives
  // r T - r / c - (c_y - r / c) exp(-c (T - t0)) instead (eps^e decays to r / c there): 0.0100
  // more at T = 0.02 s.
  const double r = 20.0, c = 500, cy = 0.05, T = 0.02;
  Params params = creep_params(c, cy);
  params.yield_on_elastic_strain = 1;
  const double exact = r * (T - cy / r);
  for (int n : {20, 80, 320}) EXPECT_NEAR(driven_plastic_strain(n, T, r, params), exact, 1e-12 * exact) << n;
  const double total = r * T - r / c - (cy - r / c) * std::exp(-c * (T - cy / r));
  EXPECT_GT(total - exact, 0.009);
  EXPECT_NEAR(driven_plastic_strain(80, T, r, creep_params(c, cy)), total, 1e-6);
}

TEST(Plasticity, StressAfterAStepDoesNotDependOnTheStepSize) {
  // A strip creeping at e = 0.2 (3 ms held: eps^e = 0.2 exp(-1.5)) is stretched on to 0.25 in
  // tau = 4 ms, either in one step or in four. Creep inside the step: the elastic strain after
  // it is the creep law's exact value along the linear path,
  //   eps^e = a eps^e_k + (1 - a)/(c tau) (0.25 - 0.2),  a = exp(-c tau),
  // whatever the step, and the solve's stress (the membrane's force with the effective modulus
  // set by prepare_creep_step, at the step's end) nearly does. Before, the solve saw the full
  // modulus (stress Y (eps^e_k + d eps), relaxed by a afterwards): the elastic strain after the
  // step was 0.0128 at one step and 0.0227 at four (exact 0.0277), in the solve 0.0946 and 0.0374.
  const double c = 500, cy = 0.1, e0 = 0.2, e1 = 0.25, tau = 4e-3;
  const Params params = creep_params(c, cy);
  auto run = [&](int n, double* in_step_force) {
    Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
    for (int k = 0; k < 3; ++k) update_plastic_strain(s, stretched_x(s, e0), params, 1e-3);
    MembraneEnergy membrane(s, params);
    const double dt = tau / n;
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd x = stretched_x(s, e0 + (e1 - e0) * k / n);
      EXPECT_EQ(prepare_creep_step(s, params, dt), s.num_faces());
      Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
      membrane.evaluate(x, &g, nullptr, false);
      *in_step_force = g.norm();
      update_plastic_strain(s, x, params, dt);
    }
    return (total_strain(s, stretched_x(s, e1), 0) - s.plastic_strain.row(0).transpose())[0];
  };
  double f1 = 0, f4 = 0;
  const double ee1 = run(1, &f1), ee4 = run(4, &f4);
  const double a = std::exp(-c * tau);
  const double ek = e0 * std::exp(-c * 3e-3);
  const double exact = a * ek + (1 - a) / (c * tau) * (e1 - e0);
  EXPECT_NEAR(ee1, exact, 1e-12);
  EXPECT_NEAR(ee4, exact, 1e-12);
  // The solve's force: the same up to the finite-strain metric of the two reference shapes
  // (measured 3.6 %; before, the solve's elastic strains differed by a factor 2.5, below).
  EXPECT_NEAR(f1, f4, 0.05 * f4);
  // The law of before, in closed form: the stress after the step differs by a factor ~2.
  auto before = [&](int n) {
    double ee = ek;
    const double ad = std::exp(-c * tau / n);
    for (int k = 0; k < n; ++k) ee = ad * (ee + (e1 - e0) / n);
    return ee;
  };
  EXPECT_GT(std::abs(before(1) - before(4)), 0.3 * exact);
}

TEST(Plasticity, HardeningRelaxesTheHeldStripToItsLongTimeModulus) {
  // plastic_hardening_ratio kappa = H / Y: d eps^p/dt = c (eps^e - kappa eps^p). Held at e, the
  // overstress y = e - (1 + kappa) eps^p decays as e exp(-c (1 + kappa) t), so
  //   eps^e(t) = e (kappa + exp(-c (1 + kappa) t)) / (1 + kappa)  ->  e kappa / (1 + kappa),
  // exactly for any step size (kappa = 0 is the held strip above).
  const double e = 0.3, c = 500, cy = 0.1;
  for (double kappa : {0.2, 1.0})
    for (double dt : {1e-4, 1e-3, 4e-3}) {
      Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
      Params params = creep_params(c, cy);
      params.plastic_hardening_ratio = kappa;
      const Eigen::VectorXd x = stretched_x(s, e);
      double t = 0;
      for (int step = 0; step < static_cast<int>(std::round(0.02 / dt)); ++step) {
        ASSERT_EQ(update_plastic_strain(s, x, params, dt).yielded_faces, s.num_faces());
        t += dt;
        const double expected = e * (kappa + std::exp(-c * (1 + kappa) * t)) / (1 + kappa);
        for (int f = 0; f < s.num_faces(); ++f) {
          const Vec3 ee = total_strain(s, x, f) - s.plastic_strain.row(f).transpose();
          ASSERT_NEAR(ee[0], expected, 1e-12) << "kappa " << kappa << " dt " << dt << " t " << t;
          ASSERT_NEAR(ee[1], 0.0, 1e-12);
        }
      }
      EXPECT_NEAR(total_strain(s, x, 0)[0] - s.plastic_strain(0, 0), e * kappa / (1 + kappa), 1e-5);  // exp(-12) left
    }
}

TEST(Plasticity, HardeningSteppedResultConvergesUnderADrivenStretch) {
  // eps = r t, yield on the total strain at t0 = c_y / r: y' = r - c' y, c' = c (1 + kappa),
  // y(t0) = c_y, so eps^p(T) = (r T - y(T)) / (1 + kappa), y(T) = r / c' + (c_y - r / c')
  // exp(-c' (T - t0)). First order from the onset step, as without hardening.
  const double r = 20.0, c = 500, cy = 0.05, T = 0.02, kappa = 0.5;
  const double cp = c * (1 + kappa), t0 = cy / r;
  const double yT = r / cp + (cy - r / cp) * std::exp(-cp * (T - t0));
  const double exact = (r * T - yT) / (1 + kappa);
  Params params = creep_params(c, cy);
  params.plastic_hardening_ratio = kappa;
  double previous_error = 0;
  for (int n : {40, 80, 160, 320}) {
    const double error = std::abs(driven_plastic_strain(n, T, r, params) - exact);
    std::printf("kappa %.1f, n = %d: error %.3g\n", kappa, n, error);
    if (previous_error > 0) {
      EXPECT_LT(error, 0.6 * previous_error) << n;
    }
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-5 * exact);
  // Without hardening the same stretch leaves more plastic strain (no back stress).
  EXPECT_GT(driven_plastic_strain(320, T, r, creep_params(c, cy)), exact + 0.1 * exact);
}

TEST(Plasticity, HardeningSolveStressIsTheStressAfterTheStep) {
  // The effective modulus (kappa + b) / (1 + kappa) Y and reference strain that prepare_creep_step
  // gives a creeping face put the solve's membrane force where the update leaves it, up to the
  // finite-strain metric of the two reference shapes: the elastic strain after the step is the
  // exact (kappa e1 + y) / (1 + kappa), y = a y_k + b (e1 - e0), for one step or four, and the
  // force at the step's end in the solve and after update_plastic_strain (plain rest pose, full
  // modulus) differ by a first-order amount in the step (the reference strain mixes in the flat
  // state with weight kappa (1 - a) / (kappa + b), which vanishes as dt -> 0). Measured: 12.6 % in
  // one step of 4 ms and 3.3 % in four (kappa = 0.5); without hardening 4.5 % and 0.9 %.
  const double c = 500, cy = 0.1, e0 = 0.2, e1 = 0.25, tau = 4e-3, kappa = 0.5;
  Params params = creep_params(c, cy);
  params.plastic_hardening_ratio = kappa;
  auto run = [&](int n, double* mismatch) {
    Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
    for (int k = 0; k < 3; ++k) update_plastic_strain(s, stretched_x(s, e0), params, 1e-3);
    MembraneEnergy membrane(s, params);
    const double dt = tau / n;
    Eigen::VectorXd x;
    double in_step = 0;
    for (int k = 1; k <= n; ++k) {
      x = stretched_x(s, e0 + (e1 - e0) * k / n);
      EXPECT_EQ(prepare_creep_step(s, params, dt), s.num_faces());
      Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
      membrane.evaluate(x, &g, nullptr, false);
      in_step = g.norm();
      update_plastic_strain(s, x, params, dt);
    }
    Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
    membrane.evaluate(x, &g, nullptr, false);
    *mismatch = std::abs(in_step / g.norm() - 1);
    return (total_strain(s, x, 0) - s.plastic_strain.row(0).transpose())[0];
  };
  const double cp = c * (1 + kappa), a = std::exp(-cp * tau), b = (1 - a) / (cp * tau);
  const double yk = e0 * std::exp(-cp * 3e-3);
  const double exact = (kappa * e1 + a * yk + b * (e1 - e0)) / (1 + kappa);
  double m1 = 0, m4 = 0;
  EXPECT_NEAR(run(1, &m1), exact, 1e-12);
  EXPECT_NEAR(run(4, &m4), exact, 1e-12);
  std::printf("solve against after-step force: %.4f (one step), %.4f (four)\n", m1, m4);
  EXPECT_LT(m1, 0.15);
  EXPECT_LT(m4, 0.35 * m1);  // first order: 4x shorter steps, about 4x smaller
}

// Hardening read on the elastic strain (yield_on_elastic_strain = 1, plastic_hardening_ratio
// kappa > 0). The flow d eps^p/dt = c (eps^e - kappa eps^p) is a linear kinematic hardening: its
// driving strain is the elastic strain less the back strain kappa eps^p, so the yield surface it
// stops at is ||eps^e - kappa eps^p||_F = c_y, centred on the back strain and moving with it
// (docs/simulation.md, Plasticity: why this and not ||eps^e||_F = c_y). In the overstress
// y = eps^e - kappa eps^p = eps - (1 + kappa) eps^p the flow stops at ||y||_F = c_y, and
// eps^e = (kappa eps + y) / (1 + kappa). One-element cases in closed form:
namespace {
Params hardening_on_elastic_strain(double c, double cy, double kappa) {
  Params p = creep_params(c, cy);
  p.yield_on_elastic_strain = 1;
  p.plastic_hardening_ratio = kappa;
  return p;
}
}  // namespace

TEST(Plasticity, HardeningReadOnTheElasticStrainRelaxesTheHeldStripOntoTheMovedYieldSurface) {
  // Held at e: y = e exp(-c (1 + kappa) t) until it reaches c_y, where the flow stops:
  //   eps^e(t) = (kappa e + max(e exp(-c (1 + kappa) t), c_y)) / (1 + kappa),
  // exactly for any step, relaxing to the long-time elastic strain (kappa e + c_y) / (1 + kappa):
  // the stress the yield stress above the back stress. e = 0.3, c_y = 0.1: 0.1333 at kappa = 0.2
  // and 0.2 at kappa = 1, where the total-strain reading relaxes to kappa e / (1 + kappa) (0.05,
  // 0.15) and a surface fixed at ||eps^e|| = c_y would hold max(kappa e / (1 + kappa), c_y) (0.1,
  // 0.15). The membrane energy follows the closed form of the held strip above.
  const double e = 0.3, c = 500, cy = 0.1, A = 6e-4, h = 1e-3;
  for (double kappa : {0.2, 1.0})
    for (double dt : {1e-4, 1e-3, 4e-3}) {
      Sheet s = grid_sheet(6, 1, 0.01, h);
      const Params params = hardening_on_elastic_strain(c, cy, kappa);
      MembraneEnergy membrane(s, params);
      const Eigen::VectorXd x = stretched_x(s, e);
      const double cp = c * (1 + kappa);
      double t = 0;
      for (int step = 0; step < static_cast<int>(std::round(0.02 / dt)); ++step) {
        const PlasticityReport r = update_plastic_strain(s, x, params, dt);
        t += dt;
        if (e * std::exp(-cp * (t - dt)) > cy * (1 + 1e-9)) {
          ASSERT_EQ(r.yielded_faces, s.num_faces()) << t;
        }  // on the surface a face may pass the test by round-off, its projection then changing nothing
        const double expected = (kappa * e + std::max(e * std::exp(-cp * t), cy)) / (1 + kappa);
        expect_held_strip_state(s, x, membrane, params, A, h, e, expected,
                                "kappa " + std::to_string(kappa) + " dt " + std::to_string(dt) + " t " +
                                    std::to_string(t));
        if (::testing::Test::HasFailure()) return;
      }
      const double long_time = (kappa * e + cy) / (1 + kappa);
      EXPECT_NEAR(total_strain(s, x, 0)[0] - s.plastic_strain(0, 0), long_time, 1e-12);
      EXPECT_GT(long_time, std::max(kappa * e / (1 + kappa), cy) + 0.03);  // neither of the other readings
    }
}

TEST(Plasticity, HardeningReadOnTheElasticStrainFollowsTheMovingYieldSurfaceUnderADrivenStretch) {
  // eps = r t along x; until the onset t0 = c_y / r nothing flows (y = eps). After it, y' = r - c' y
  // (c' = c (1 + kappa)) while ||y|| > c_y:
  // (a) r / c' < c_y: the creep is faster than the stretch, so y stays on the yield surface,
  //     y = c_y, eps^p = (r t - c_y) / (1 + kappa) and eps^e = (kappa r t + c_y) / (1 + kappa):
  //     the stress grows with the hardening modulus, Y kappa / (1 + kappa) per unit strain, the
  //     surface's centre kappa eps^p moving with the flow. Exact at every step (each step's
  //     creep, a' (c_y + r dt) or a' c_y + b' r dt, ends inside the surface and is stopped on it).
  // (b) r / c' > c_y: the stretch outruns the creep and the state sits outside the surface, y
  //     rising to r / c': y(T) = r / c' + (c_y - r / c') exp(-c' (T - t0)) as on the total strain,
  //     eps^p(T) = (r T - y(T)) / (1 + kappa), 0.0809 outside the surface at T. The stepped
  //     result's error comes from the onset step, within the bound derived below: measured
  //     3.8e-5, 2.8e-5, 9.8e-6, 4.8e-6 at n = 40 ... 320 (first order; the onset's place in its
  //     step varies with n).
  {
    const double r = 20.0, c = 500, cy = 0.05, T = 0.02;
    for (double kappa : {0.5, 1.0}) {
      ASSERT_LT(r / (c * (1 + kappa)), cy);
      const Params params = hardening_on_elastic_strain(c, cy, kappa);
      for (int n : {20, 80, 320}) {
        Sheet s = grid_sheet(2, 1, 0.01, 1e-3);
        const double dt = T / n;
        for (int k = 1; k <= n; ++k) {
          const double eps = r * k * dt;
          update_plastic_strain(s, stretched_x(s, eps), params, dt);
          const double ep = s.plastic_strain(0, 0);
          const double ep_exact = eps > cy ? (eps - cy) / (1 + kappa) : 0.0;
          ASSERT_NEAR(ep, ep_exact, 1e-12) << "kappa " << kappa << " n " << n << " k " << k;
          if (eps > cy) {
            ASSERT_NEAR(eps - (1 + kappa) * ep, cy, 1e-12);  // on the surface
          }
        }
        // The stress at the end: (kappa r T + c_y) / (1 + kappa), above the yield strain by the
        // back strain kappa eps^p; a surface fixed at ||eps^e|| = c_y would stay at c_y until
        // kappa eps^p > c_y - r / c.
        const double ee = r * T - s.plastic_strain(0, 0);
        EXPECT_NEAR(ee, (kappa * r * T + cy) / (1 + kappa), 1e-12);
        EXPECT_GT(ee, cy + 0.1);
      }
    }
  }
  {
    const double r = 100.0, c = 500, cy = 0.05, T = 0.0052, kappa = 0.5;
    const double cp = c * (1 + kappa), t0 = cy / r;
    ASSERT_GT(r / cp, cy);
    const double yT = r / cp + (cy - r / cp) * std::exp(-cp * (T - t0));
    const double exact = (r * T - yT) / (1 + kappa);
    const Params params = hardening_on_elastic_strain(c, cy, kappa);
    double first_error = 0, error = 0;
    for (int n : {40, 80, 160, 320}) {
      const double dt = T / n;
      const double ep = driven_plastic_strain(n, T, r, params);
      error = std::abs(ep - exact);
      // The step error: the onset step relaxes y with the strain held at its end value, off by
      // at most about c' c_y dt in y (first order), and y's errors decay at c' after it.
      const double bound = cp * cy * dt * std::exp(-cp * (T - t0 - dt)) / (1 + kappa);
      std::printf("elastic reading, kappa %.1f, fast stretch, n = %d: eps^p %.6f, error %.3g (onset bound %.3g); "
                  "outside the surface by %.4f (closed form %.4f)\n", kappa, n, ep, error, bound,
                  r * T - (1 + kappa) * ep - cy, yT - cy);
      EXPECT_LT(error, bound) << n;
      if (first_error == 0) first_error = error;
    }
    EXPECT_LT(error, first_error / 4);  // three halvings: at least first order
    EXPECT_GT(yT - cy, 0.05);  // outside the surface by far more than the step error
  }
}

TEST(Plasticity, HardeningReadOnTheElasticStrainUnloadsElasticallyInsideTheMovedSurface) {
  // What tells the moving surface ||eps^e - kappa eps^p|| = c_y from a fixed one ||eps^e|| = c_y:
  // kappa = 1, c_y = 0.1, held at 0.6 the strip relaxes onto the surface (y = c_y: eps^p = 0.25,
  // eps^e = 0.35). Unloaded to 0.45 (eps^e = 0.2, still above c_y), y = -0.05 lies inside the
  // moved surface: nothing flows, however long it is held (a fixed surface would flow back, with
  // the sheet in tension, toward eps^e = kappa eps^p). Unloaded further to 0.35, y = -0.15 is
  // outside on the other side: it flows back onto y = -c_y, eps^p = (0.35 + 0.1) / 2 = 0.225 with
  // eps^e = 0.125 still tensile (the Bauschinger effect of kinematic hardening). Exact values.
  const double c = 500, cy = 0.1, kappa = 1, dt = 1e-3;
  const Params params = hardening_on_elastic_strain(c, cy, kappa);
  Sheet s = grid_sheet(6, 1, 0.01, 1e-3);
  auto hold = [&](double e, int steps) {
    int flowed = 0;
    for (int k = 0; k < steps; ++k) flowed += update_plastic_strain(s, stretched_x(s, e), params, dt).yielded_faces;
    return flowed;
  };
  EXPECT_GT(hold(0.6, 10), 0);
  for (int f = 0; f < s.num_faces(); ++f) ASSERT_NEAR(s.plastic_strain(f, 0), 0.25, 1e-12);
  EXPECT_EQ(hold(0.45, 10), 0);
  for (int f = 0; f < s.num_faces(); ++f) ASSERT_NEAR(s.plastic_strain(f, 0), 0.25, 1e-12);
  EXPECT_GT(hold(0.35, 10), 0);
  for (int f = 0; f < s.num_faces(); ++f) {
    ASSERT_NEAR(s.plastic_strain(f, 0), 0.225, 1e-12);
    ASSERT_NEAR(s.plastic_strain(f, 1), 0.0, 1e-12);
    ASSERT_NEAR(s.plastic_strain(f, 2), 0.0, 1e-12);
  }
  // The total-strain reading, for contrast, keeps flowing at 0.45 toward eps^e = kappa eps^p.
  Params total = params;
  total.yield_on_elastic_strain = 0;
  Sheet u = grid_sheet(6, 1, 0.01, 1e-3);
  for (int k = 0; k < 10; ++k) update_plastic_strain(u, stretched_x(u, 0.6), total, dt);
  const double ep_held = u.plastic_strain(0, 0);
  EXPECT_NEAR(ep_held, 0.6 * kappa / (1 + kappa), 1e-4);  // eps^e = kappa eps^p: 0.3
  for (int k = 0; k < 10; ++k) update_plastic_strain(u, stretched_x(u, 0.45), total, dt);
  EXPECT_NEAR(u.plastic_strain(0, 0), 0.45 / (1 + kappa), 1e-4);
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

TEST(Plasticity, ThicknessFollowsTheAreaChangeOfAKnownDeformation) {
  // h = V / A is true by definition; what can be wrong is which area and volume it reads. A
  // uniform in-plane stretch by 1.3 x 1.2 followed by a rotation and a translation must give
  // h = h0 / 1.56 on every face (incompressible), computed from the deformation alone, and
  // leave the faces' volumes h0 A_flat unchanged.
  const double h0 = 1e-3;
  Sheet s = grid_sheet(4, 4, 0.01, h0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::VectorXd x = flatten(s.X_flat);
  for (int v = 0; v < s.num_vertices(); ++v) {
    const Eigen::Vector3d p(1.3 * s.X_flat(v, 0), 1.2 * s.X_flat(v, 1), 0);
    x.segment<3>(3 * v) = R * p + Eigen::Vector3d(0.1, -0.2, 0.3);
  }
  update_thickness(s, x);
  for (int f = 0; f < s.num_faces(); ++f) {
    EXPECT_NEAR(s.thickness[f], h0 / 1.56, 1e-12 * h0) << f;
    EXPECT_NEAR(s.volume[f], h0 * 0.5e-4, 1e-18);  // unchanged
  }
  Eigen::VectorXd collapsed = x;
  for (int c = 0; c < 3; ++c) collapsed.segment<3>(3 * s.F(0, c)) = x.segment<3>(3 * s.F(0, 0));
  EXPECT_THROW(update_thickness(s, collapsed), Error);
}

// The per-face updates run in parallel (for_each_element in plasticity.cpp); with several faces
// collapsed in different parts of the loop, the error must name the lowest one on every run, as
// a serial loop would, not whichever thread failed first.
TEST(Plasticity, ACollapsedFaceIsReportedAsTheLowestOneOnEveryRun) {
  Sheet s = grid_sheet(24, 24, 0.01, 1e-3);
  ASSERT_GT(s.num_faces(), 1000);  // several of the loop's 256-face ranges
  const Eigen::VectorXd x = flatten(s.X_flat);
  Eigen::VectorXd collapsed = x;
  const int faces[3] = {s.num_faces() - 5, 517, 9};
  for (int f : faces)
    for (int c = 0; c < 3; ++c) collapsed.segment<3>(3 * s.F(f, c)) = x.segment<3>(3 * s.F(f, 0));
  // Faces sharing those corners collapse or not; the lowest collapsed face is found serially.
  int lowest = -1;
  for (int f = 0; f < s.num_faces() && lowest < 0; ++f)
    if (!(face_area(s.F, f, collapsed) > 0.0)) lowest = f;
  ASSERT_GE(lowest, 0);
  ASSERT_LE(lowest, 9);
  for (int run = 0; run < 20; ++run) {
    try {
      update_thickness(s, collapsed);
      ADD_FAILURE() << "no error for collapsed faces";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("sheet face " + std::to_string(lowest) + " "), std::string::npos)
          << e.what();
    }
  }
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
