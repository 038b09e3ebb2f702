// Backward Euler + Newton on simple spring sheets: static sag (stable, symmetric), the
// incremental potential's decrease, dissipation, step halving, both linear solvers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "spring_terms.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/external_energy.hpp"
#include "tf/sim/forming/integrator.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"

namespace tf::sim {
namespace {

using testing::ConstantGravity;
using testing::SpringTerm;

struct SpringSheet {
  Sheet sheet;
  Eigen::VectorXd mass;  // per vertex
  std::vector<bool> fixed;
  Eigen::VectorXd x0;
};

SpringSheet small_sheet(int triangles) {
  Params p;
  p.sheet_width_mm = 100;
  p.sheet_length_mm = 100;
  p.clamp_overlap_mm = 0;
  SpringSheet s{make_sheet(p, triangles), {}, {}, {}};
  const int n = s.sheet.num_vertices();
  s.mass = Eigen::VectorXd::Constant(n, 0.01 * 1.33 / n);  // 1.33 kg/m^2 over 0.01 m^2
  s.fixed.resize(n);
  for (int v = 0; v < n; ++v) s.fixed[v] = s.sheet.state[v] == VertexState::kClamped;
  s.x0 = flatten(s.sheet.X_flat);
  return s;
}

// Runs to time T with adaptive steps, returns positions; checks each step's potential drop.
Eigen::VectorXd run(const SpringSheet& s, double T, double k, LinearSolverKind kind, int* steps = nullptr) {
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, k);
  const ConstantGravity gravity(s.mass, 9.81);
  NewtonSettings ns;
  ns.solver = kind;
  ns.tolerance_m = 1e-10;
  BackwardEulerSolver solver(per_coordinate(s.mass), ns);
  StepSizeController ctl{1e-3, 1e-7, 0.05};
  Eigen::VectorXd x = s.x0, v = Eigen::VectorXd::Zero(x.size());
  double t = 0;
  int n = 0;
  while (t < T - 1e-12) {
    const double dt = std::min(ctl.dt, T - t);
    Eigen::VectorXd x1;
    const StepResult r = solver.step(x, v, s.x0, s.fixed, dt, {&springs, &gravity}, &x1);
    if (!r.converged) {
      EXPECT_TRUE(ctl.rejected()) << r.failure;
      continue;
    }
    // The step must solve the backward Euler equations, not merely lower P (the line search
    // accepts only decreases, so that alone cannot fail): P evaluated here, independently of
    // the solver, matches its report, and its gradient M (x1 - xhat) / dt^2 + grad E vanishes
    // on the free coordinates to 1e-5 of a vertex's weight (measured up to 1.7e-6).
    const Eigen::VectorXd md = per_coordinate(s.mass);
    Eigen::VectorXd xhat = x + dt * v, guess = xhat;
    for (int i = 0; i < s.sheet.num_vertices(); ++i)
      if (s.fixed[i]) guess.segment<3>(3 * i) = s.x0.segment<3>(3 * i);
    auto P = [&](const Eigen::VectorXd& y, Eigen::VectorXd* g) {
      const Eigen::VectorXd d = y - xhat;
      if (g) *g = md.cwiseProduct(d) / (dt * dt);
      return 0.5 * d.dot(md.cwiseProduct(d)) / (dt * dt) + springs.evaluate(y, g, nullptr, false) +
             gravity.evaluate(y, g, nullptr, false);
    };
    Eigen::VectorXd g;
    const double P_end = P(x1, &g);
    EXPECT_NEAR(P_end, r.potential_end, 1e-9 * std::abs(P_end) + 1e-15) << "step " << n;
    EXPECT_LE(P_end, P(guess, nullptr) + 1e-12 * std::abs(P_end)) << "step " << n;  // at rest they are equal
    double residual = 0;
    for (int i = 0; i < s.sheet.num_vertices(); ++i)
      if (!s.fixed[i]) residual = std::max(residual, g.segment<3>(3 * i).norm());
    EXPECT_LT(residual, 1e-5 * s.mass.maxCoeff() * 9.81) << "step " << n;
    v = (x1 - x) / dt;
    x = x1;
    t += dt;
    ++n;
    ctl.accepted();
  }
  if (steps) *steps = n;
  return x;
}

int mirror_of(const Sheet& s, int v, bool mirror_x, bool mirror_y) {
  Eigen::RowVector3d target = s.X_flat.row(v);
  if (mirror_x) target.x() = -target.x();
  if (mirror_y) target.y() = -target.y();
  int best = -1;
  double bd = 1e9;
  for (int w = 0; w < s.num_vertices(); ++w) {
    const double d = (s.X_flat.row(w) - target).norm();
    if (d < bd) bd = d, best = w;
  }
  return bd < 1e-9 ? best : -1;
}

TEST(Integrator, ClampedSpringSheetSagsToAStableSymmetricShape) {
  const SpringSheet s = small_sheet(400);
  const double k = 50.0;
  const Eigen::VectorXd x1 = run(s, 2.0, k, LinearSolverKind::kEigenLDLT);
  const Eigen::VectorXd x2 = run(s, 4.0, k, LinearSolverKind::kEigenLDLT);
  const double sag1 = -x1(Eigen::seqN(2, x1.size() / 3, 3)).minCoeff();
  const double sag2 = -x2(Eigen::seqN(2, x2.size() / 3, 3)).minCoeff();
  EXPECT_GT(sag1, 1e-4);                       // it sags
  EXPECT_NEAR(sag1, sag2, 1e-6 * sag2 + 1e-9);  // and has stopped moving
  // Static equilibrium: the spring forces balance gravity at every free vertex.
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, k);
  const ConstantGravity gravity(s.mass, 9.81);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x2.size());
  springs.evaluate(x2, &g, nullptr, false);
  gravity.evaluate(x2, &g, nullptr, false);
  double worst = 0;
  for (int v = 0; v < s.sheet.num_vertices(); ++v)
    if (!s.fixed[v]) worst = std::max(worst, g.segment<3>(3 * v).norm() / (s.mass[v] * 9.81));
  EXPECT_LT(worst, 1e-4);
  // Mirror symmetric in x and in y.
  for (int v = 0; v < s.sheet.num_vertices(); ++v) {
    for (auto [mx, my] : {std::pair{true, false}, std::pair{false, true}}) {
      const int w = mirror_of(s.sheet, v, mx, my);
      ASSERT_GE(w, 0) << "the lattice is not mirror symmetric at vertex " << v;
      EXPECT_NEAR(x2[3 * v + 2], x2[3 * w + 2], 1e-9);
      EXPECT_NEAR(x2[3 * v] * (mx ? -1 : 1), x2[3 * w], 1e-9);
    }
  }
}

TEST(Integrator, EigenAndCholmodGiveTheSameSteps) {
  const SpringSheet s = small_sheet(300);
  const Eigen::VectorXd a = run(s, 0.2, 50, LinearSolverKind::kEigenLDLT);
  const Eigen::VectorXd b = run(s, 0.2, 50, LinearSolverKind::kCholmod);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Integrator, BackwardEulerDissipatesMechanicalEnergy) {
  // A sheet released from a stretched, lifted state, no gravity: kinetic + elastic energy must
  // never rise (backward Euler is dissipative; a sign error in inertia or gradient breaks it).
  // Run with and without reusing factorisations across iterations and steps: same motion.
  SpringSheet s = small_sheet(200);
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, 50);
  std::vector<Eigen::VectorXd> ends;
  for (bool reuse : {false, true}) {
    NewtonSettings ns;
    ns.reuse_factorization = reuse;
    ns.tolerance_m = 1e-10;
    BackwardEulerSolver solver(per_coordinate(s.mass), ns);
    Eigen::VectorXd x = s.x0, v = Eigen::VectorXd::Zero(x.size());
    for (int i = 0; i < s.sheet.num_vertices(); ++i)
      if (!s.fixed[i]) x[3 * i + 2] = 0.01 * std::cos(20 * x[3 * i]) * std::cos(20 * x[3 * i + 1]);
    auto energy = [&](const Eigen::VectorXd& xx, const Eigen::VectorXd& vv) {
      double ke = 0;
      for (int i = 0; i < s.sheet.num_vertices(); ++i) ke += 0.5 * s.mass[i] * vv.segment<3>(3 * i).squaredNorm();
      return ke + springs.evaluate(xx, nullptr, nullptr, false);
    };
    double E = energy(x, v);
    for (int k = 0; k < 40; ++k) {
      Eigen::VectorXd x1;
      const StepResult r = solver.step(x, v, s.x0, s.fixed, 2e-3, {&springs}, &x1);
      ASSERT_TRUE(r.converged) << r.failure;
      v = (x1 - x) / 2e-3;
      x = x1;
      const double E1 = energy(x, v);
      EXPECT_LE(E1, E * (1 + 1e-9)) << "step " << k;
      E = E1;
    }
    if (reuse) {
      EXPECT_LT(solver.timings().factorizations, 40);  // fewer than one per step
    } else {
      EXPECT_GT(solver.timings().factorizations, 40);  // at least one per step
    }
    EXPECT_EQ(solver.timings().symbolic_analyses, 1);  // pattern unchanged: analysed once
    ends.push_back(x);
  }
  EXPECT_LT((ends[0] - ends[1]).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Integrator, FactorisationIsReusedWhenVerticesBecomeFixed) {
  // Contact fixes vertices between solves. A factorisation made before is still used for the
  // remaining free ones (NewtonSettings::reuse_across_fixing): the same motion to the Newton
  // tolerance, fewer fresh Hessians. Each step here fixes three more free vertices where they
  // are, as gluing does; the sheet is released from a lifted state.
  SpringSheet s = small_sheet(200);
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, 50);
  std::vector<Eigen::VectorXd> ends;
  std::vector<int> fresh;
  for (bool reuse : {false, true}) {
    NewtonSettings ns;
    ns.reuse_across_fixing = reuse;
    ns.tolerance_m = 1e-10;
    BackwardEulerSolver solver(per_coordinate(s.mass), ns);
    std::vector<bool> fixed = s.fixed;
    Eigen::VectorXd x = s.x0, v = Eigen::VectorXd::Zero(x.size());
    for (int i = 0; i < s.sheet.num_vertices(); ++i)
      if (!fixed[i]) x[3 * i + 2] = 0.01 * std::cos(20 * x[3 * i]) * std::cos(20 * x[3 * i + 1]);
    int next = 0;
    for (int k = 0; k < 20; ++k) {
      for (int added = 0; added < 3 && next < s.sheet.num_vertices(); ++next)
        if (!fixed[next]) fixed[next] = true, ++added;
      Eigen::VectorXd x1;
      const StepResult r = solver.step(x, v, x, fixed, 2e-3, {&springs}, &x1);
      ASSERT_TRUE(r.converged) << r.failure;
      v = (x1 - x) / 2e-3;
      x = x1;
    }
    ends.push_back(x);
    fresh.push_back(solver.timings().fresh_hessians);
  }
  EXPECT_LT((ends[0] - ends[1]).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_GE(fresh[0], 20);  // without: a fresh Hessian at least once per step (the free set changed)
  std::printf("fresh Hessians without reuse %d, with %d; largest difference %.3g m\n", fresh[0], fresh[1], (ends[0] - ends[1]).cwiseAbs().maxCoeff());
  EXPECT_LT(fresh[1], fresh[0] / 2) << "fresh Hessians with reuse " << fresh[1] << ", without " << fresh[0];
}

TEST(Integrator, FailedNewtonHalvesTheStep) {
  SpringSheet s = small_sheet(200);
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, 50);
  const ConstantGravity gravity(s.mass, 9.81);
  NewtonSettings ns;
  ns.max_iterations = 2;  // a big step cannot converge in 2 iterations
  ns.tolerance_m = 1e-12;
  BackwardEulerSolver solver(per_coordinate(s.mass), ns);
  StepSizeController ctl{0.5, 1e-6, 0.5};
  Eigen::VectorXd x = s.x0, v = Eigen::VectorXd::Zero(x.size()), x1;
  int rejections = 0;
  while (true) {
    const StepResult r = solver.step(x, v, s.x0, s.fixed, ctl.dt, {&springs, &gravity}, &x1);
    if (r.converged) break;
    EXPECT_FALSE(r.failure.empty());
    ASSERT_TRUE(ctl.rejected());
    ++rejections;
  }
  EXPECT_GT(rejections, 0);
  EXPECT_LT(ctl.dt, 0.5);
  StepSizeController tiny{1e-6, 1e-6, 1};
  EXPECT_FALSE(tiny.rejected());  // cannot go below dt_min
}

// A term that is infinite where every vertex is: a state a step cannot start from.
class InfiniteTerm : public EnergyTerm {
 public:
  std::string_view name() const override { return "collapsed faces"; }
  double evaluate(const Eigen::VectorXd&, Eigen::VectorXd*, Triplets*, bool) const override {
    return std::numeric_limits<double>::infinity();
  }
};

TEST(Integrator, AStateWhosePotentialIsNotFiniteIsRefusedNamingTheTerm) {
  SpringSheet s = small_sheet(200);
  const SpringTerm springs = SpringTerm::from_mesh(s.sheet.F, s.sheet.X_flat, 50);
  const InfiniteTerm broken;
  BackwardEulerSolver solver(per_coordinate(s.mass), NewtonSettings{});
  Eigen::VectorXd v = Eigen::VectorXd::Zero(s.x0.size()), x1;
  const StepResult r = solver.step(s.x0, v, s.x0, s.fixed, 1e-3, {&springs, &broken}, &x1);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.failure, "the incremental potential is not finite at the initial guess (collapsed faces)");
  // A NaN position breaks the springs: they are named, and the finite term is not.
  Eigen::VectorXd x_nan = s.x0;
  for (int i = 0; i < x_nan.size(); i += 3)
    if (!s.fixed[i / 3]) {
      x_nan[i] = std::numeric_limits<double>::quiet_NaN();
      break;
    }
  const StepResult r2 = solver.step(x_nan, v, x_nan, s.fixed, 1e-3, {&springs}, &x1);
  EXPECT_FALSE(r2.converged);
  EXPECT_NE(r2.failure.find("(springs)"), std::string::npos) << r2.failure;
}

TEST(SheetMesh, NearEquilateralLatticeWithClampedBorder) {
  Params p;
  for (int N : {500, 2500, 10000}) {
    const Sheet s = make_sheet(p, N);
    EXPECT_NEAR(s.num_faces(), N, 0.1 * N);
    const double W = (p.sheet_width_mm - 2 * p.clamp_overlap_mm) * 1e-3;
    const double L = (p.sheet_length_mm - 2 * p.clamp_overlap_mm) * 1e-3;
    EXPECT_NEAR(s.volume.sum(), W * L * p.sheet_thickness_mm * 1e-3, 1e-12);  // covers the free area
    int good = 0;
    for (int f = 0; f < s.num_faces(); ++f) {
      const Eigen::Vector3d l = s.rest_sq_len.row(f).cwiseSqrt();
      const Eigen::Vector3d e1 = s.X_flat.row(s.F(f, 1)) - s.X_flat.row(s.F(f, 0));
      const Eigen::Vector3d e2 = s.X_flat.row(s.F(f, 2)) - s.X_flat.row(s.F(f, 0));
      EXPECT_GT(e1.cross(e2).z(), 0) << "face " << f << " is not CCW";
      if (l.maxCoeff() / l.minCoeff() < 1.25) ++good;
    }
    EXPECT_GT(good, 0.9 * s.num_faces());  // all but the half triangles at the row ends
    for (int v = 0; v < s.num_vertices(); ++v) {
      const bool on_border = std::abs(std::abs(s.X_flat(v, 0)) - W / 2) < 1e-12 ||
                             std::abs(std::abs(s.X_flat(v, 1)) - L / 2) < 1e-12;
      EXPECT_EQ(on_border, s.state[v] == VertexState::kClamped);
    }
    // Every interior edge is a hinge: interior = (3F - border) / 2, border edges in one face.
    std::map<std::pair<int, int>, int> count;
    for (int f = 0; f < s.num_faces(); ++f)
      for (int i = 0; i < 3; ++i) {
        const int a = s.F(f, i), b = s.F(f, (i + 1) % 3);
        ++count[{std::min(a, b), std::max(a, b)}];
      }
    int border_edges = 0;
    for (const auto& [e, c] : count) border_edges += c == 1;
    EXPECT_EQ(2 * static_cast<int>(s.hinges.size()), 3 * s.num_faces() - border_edges);
    for (const Hinge& h : s.hinges) {
      EXPECT_TRUE(s.F(h.f0, 0) == h.v2 || s.F(h.f0, 1) == h.v2 || s.F(h.f0, 2) == h.v2);
      EXPECT_TRUE(s.F(h.f1, 0) == h.v3 || s.F(h.f1, 1) == h.v3 || s.F(h.f1, 2) == h.v3);
    }
  }
  EXPECT_THROW(make_sheet(p, 3), Error);
  p.clamp_overlap_mm = 130;
  EXPECT_THROW(make_sheet(p, 1000), Error);
}

}  // namespace
}  // namespace tf::sim
