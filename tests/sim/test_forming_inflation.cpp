// Free inflation of a clamped circular sheet (no mold) under a uniform pressure, the sheet's
// membrane energy and the vacuum term only: the pole height H against the membrane estimate
//   p = 2 Y h0 H^3 / ((1 - nu) a^2 (a^2 + H^2))
// The estimate assumes a spherical cap of uniform equibiaxial strain. Hencky's exact
// small-strain solution of the clamped circular membrane has a less uniform strain (largest at
// the pole) and a pole height about 4-6 % below the estimate at the same pressure (its
// coefficient 0.662 at nu = 0.3 against the estimate's ((1 - nu)/2)^(1/3) = 0.705); the
// lattice's jagged clamped circle adds about 1 %. Tolerance: 10 % of H.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tf/sim/forming/external_energy.hpp"
#include "tf/sim/forming/integrator.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"

namespace tf::sim {
namespace {

// Static deflection (largest sag, m) of a sheet whose `fixed` vertices are held flat, under a
// uniform pressure: membrane and vacuum terms only.
double static_sag(Sheet s, const std::vector<bool>& fixed, double pressure_pa, const Params& q) {
  const int n = s.num_vertices();
  for (int v = 0; v < n; ++v) s.state[v] = fixed[v] ? VertexState::kClamped : VertexState::kFree;
  const MembraneEnergy membrane(s, q);
  const VacuumEnergy vacuum(s, pressure_pa, Eigen::Vector3d(0, 0, -1));
  const Eigen::VectorXd m = lumped_masses(s, q);
  Eigen::VectorXd md(3 * n);
  for (int v = 0; v < n; ++v) md.segment<3>(3 * v).setConstant(m[v]);
  NewtonSettings ns;
  ns.tolerance_m = 1e-9;
  ns.max_iterations = 60;
  BackwardEulerSolver solver(md, ns);
  Eigen::VectorXd x = flatten(s.X_flat);
  const Eigen::VectorXd x0 = x;
  // Quasi-static: backward Euler with growing steps until nothing moves (the inertia of
  // large steps vanishes, so the end state is the static equilibrium).
  StepSizeController ctl{1e-3, 1e-9, 10.0};
  for (int k = 0; k < 400; ++k) {
    Eigen::VectorXd x1;
    const StepResult r = solver.step(x, Eigen::VectorXd::Zero(x.size()), x0, fixed, ctl.dt, {&membrane, &vacuum}, &x1);
    if (!r.converged) {
      if (!ctl.rejected()) break;
      continue;
    }
    const double moved = (x1 - x).cwiseAbs().maxCoeff();
    x = x1;
    ctl.accepted();
    if (moved < 1e-9 && ctl.dt >= 1.0) break;
  }
  double H = 0;
  for (int i = 0; i < n; ++i) H = std::max(H, -x[3 * i + 2]);
  return H;
}

// Static pole deflection of a disc of radius a clamped at r >= a in a square lattice.
double pole_height(double pressure_pa, double a, int triangles, const Params& p) {
  Params q = p;
  q.sheet_width_mm = q.sheet_length_mm = 2 * a * 1e3 + 10;
  q.clamp_overlap_mm = 0;
  const Sheet s = make_sheet(q, triangles);
  std::vector<bool> fixed(s.num_vertices());
  for (int v = 0; v < s.num_vertices(); ++v) fixed[v] = s.X_flat.row(v).head<2>().norm() >= a - 1e-12;
  return static_sag(s, fixed, pressure_pa, q);
}

double membrane_estimate_pressure(double H, double a, const Params& p) {
  const double Y = p.youngs_modulus_pa, h0 = p.sheet_thickness_mm * 1e-3, nu = p.poisson_ratio;
  return 2 * Y * h0 * H * H * H / ((1 - nu) * a * a * (a * a + H * H));
}

TEST(FormingInflation, PoleHeightMatchesTheMembraneEstimate) {
  const Params p;  // paper's Y, nu, 1 mm sheet
  const double a = 0.05;
  for (double ratio : {0.1, 0.2, 0.3}) {
    const double H_target = ratio * a;
    const double pressure = membrane_estimate_pressure(H_target, a, p);
    const double H = pole_height(pressure, a, 3000, p);
    std::printf("H/a = %.2f: p = %.1f Pa, simulated H = %.3f mm, estimate %.3f mm (%.1f %%)\n", ratio, pressure,
                H * 1e3, H_target * 1e3, 100 * (H / H_target - 1));
    EXPECT_NEAR(H / H_target, 1.0, 0.1);
  }
}

}  // namespace
}  // namespace tf::sim

namespace tf::sim {
namespace {

// Mesh refinement: the sag of a square sheet clamped on its border (the lattice's border is
// exactly the square, so only the interior is refined) under one pressure, on 500, 2000 and
// 8000 triangles (each halves the edge length). A consistent discretisation converges: each
// refinement changes the sag by less than the one before, and the finest two agree to 0.5 % (measured: 0.05 %).
TEST(FormingInflation, SagConvergesAsTheMeshIsRefined) {
  Params p;
  p.sheet_width_mm = p.sheet_length_mm = 100;
  p.clamp_overlap_mm = 0;
  const double pressure = 2000;
  std::vector<double> sag;
  for (int triangles : {500, 2000, 8000}) {
    const Sheet s = make_sheet(p, triangles);
    std::vector<bool> fixed(s.num_vertices());
    for (int v = 0; v < s.num_vertices(); ++v) fixed[v] = s.state[v] == VertexState::kClamped;
    sag.push_back(static_sag(s, fixed, pressure, p));
  }
  std::printf("sag at 500 / 2000 / 8000 triangles: %.4f / %.4f / %.4f mm\n", sag[0] * 1e3, sag[1] * 1e3,
              sag[2] * 1e3);
  EXPECT_LT(std::abs(sag[2] - sag[1]), std::abs(sag[1] - sag[0]));
  EXPECT_LT(std::abs(sag[2] - sag[1]), 0.005 * sag[2]);
}

}  // namespace
}  // namespace tf::sim
