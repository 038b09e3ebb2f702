#include "tf/sim/integrator.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace tf::sim {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

// Sparse Cholesky of the reduced Hessian (lower triangle), symbolic analysis kept while the
// pattern is unchanged.
struct BackwardEulerSolver::Factorizer {
  LinearSolverKind kind;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower> ldlt;
  Eigen::CholmodSupernodalLLT<SpMat, Eigen::Lower> cholmod;
  std::vector<int> outer, inner;  // pattern of the last analysed matrix
  bool analysed = false;

  bool same_pattern(const SpMat& A) const {
    if (!analysed || static_cast<size_t>(A.outerSize() + 1) != outer.size() ||
        static_cast<size_t>(A.nonZeros()) != inner.size())
      return false;
    return std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }
  // Returns false when the matrix is not positive definite (numerically).
  bool factorize(const SpMat& A, SolverTimings& t) {
    if (!same_pattern(A)) {
      if (kind == LinearSolverKind::kEigenLDLT) ldlt.analyzePattern(A);
      else cholmod.analyzePattern(A);
      outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
      inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
      analysed = true;
      ++t.symbolic_analyses;
    }
    ++t.factorizations;
    if (kind == LinearSolverKind::kEigenLDLT) {
      ldlt.factorize(A);
      if (ldlt.info() != Eigen::Success) return false;
      // LDL^T succeeds on indefinite matrices too: require a positive diagonal.
      return (ldlt.vectorD().array() > 0).all();
    }
    cholmod.factorize(A);
    return cholmod.info() == Eigen::Success;
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    return kind == LinearSolverKind::kEigenLDLT ? Eigen::VectorXd(ldlt.solve(b))
                                                : Eigen::VectorXd(cholmod.solve(b));
  }
};

BackwardEulerSolver::BackwardEulerSolver(Eigen::VectorXd mass_per_dof, NewtonSettings settings)
    : mass_(std::move(mass_per_dof)), settings_(settings), factorizer_(std::make_unique<Factorizer>()) {
  factorizer_->kind = settings_.solver;
}
BackwardEulerSolver::~BackwardEulerSolver() = default;

double BackwardEulerSolver::incremental_potential(const Eigen::VectorXd& x, const Eigen::VectorXd& x_hat,
                                                  double dt, const std::vector<const EnergyTerm*>& terms,
                                                  const std::vector<bool>& fixed) const {
  double kinetic = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!fixed[i / 3]) kinetic += mass_[i] * (x[i] - x_hat[i]) * (x[i] - x_hat[i]);
  double p = 0.5 * kinetic / (dt * dt);
  for (const EnergyTerm* t : terms) p += t->evaluate(x, nullptr, nullptr, false);
  return p;
}

StepResult BackwardEulerSolver::step(const Eigen::VectorXd& x_k, const Eigen::VectorXd& v_k,
                                     const Eigen::VectorXd& x_prescribed, const std::vector<bool>& fixed,
                                     double dt, const std::vector<const EnergyTerm*>& terms,
                                     Eigen::VectorXd* x_end) {
  StepResult r;
  const Eigen::Index n = x_k.size();
  // Reduced numbering of the free coordinates.
  std::vector<int> red(n, -1);
  int m = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!fixed[i / 3]) red[i] = m++;
  const Eigen::VectorXd x_hat = x_k + dt * v_k;
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = fixed[i / 3] ? x_prescribed[i] : x_hat[i];

  r.potential_start = incremental_potential(x, x_hat, dt, terms, fixed);
  double P = r.potential_start;
  if (!std::isfinite(P)) {
    r.failure = "the incremental potential is not finite at the initial guess";
    return r;
  }
  if (m == 0) {  // nothing free: the prescribed positions are the step
    r.converged = true;
    r.potential_end = P;
    *x_end = x;
    return r;
  }
  const double inv_dt2 = 1.0 / (dt * dt);
  Eigen::VectorXd g(n);
  Triplets trip;
  Triplets red_trip;
  SpMat H(m, m);
  for (int it = 0; it < settings_.max_iterations; ++it) {
    r.newton_iterations = it + 1;
    auto t0 = Clock::now();
    g.setZero();
    trip.clear();
    for (const EnergyTerm* t : terms) t->evaluate(x, &g, &trip, true);
    Eigen::VectorXd gr(m);
    red_trip.clear();
    red_trip.reserve(trip.size() / 2 + m);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (red[i] < 0) continue;
      gr[red[i]] = g[i] + mass_[i] * (x[i] - x_hat[i]) * inv_dt2;
      red_trip.emplace_back(red[i], red[i], mass_[i] * inv_dt2);
    }
    for (const auto& tr : trip) {
      const int a = red[tr.row()], b = red[tr.col()];
      if (a >= 0 && b >= 0 && a >= b) red_trip.emplace_back(a, b, tr.value());
    }
    H.setFromTriplets(red_trip.begin(), red_trip.end());
    timings_.assembly_s += seconds_since(t0);

    // Newton direction; shift the diagonal when the factorisation fails or the direction
    // does not descend (the element projection should make this rare).
    t0 = Clock::now();
    Eigen::VectorXd d;
    double shift = 0;
    const double diag_scale = H.diagonal().cwiseAbs().maxCoeff();
    bool ok = false;
    for (int attempt = 0; attempt < 12; ++attempt) {
      SpMat Hs = H;
      if (shift > 0)
        for (int i = 0; i < m; ++i) Hs.coeffRef(i, i) += shift;
      if (factorizer_->factorize(Hs, timings_)) {
        d = factorizer_->solve(-gr);
        if (d.allFinite() && gr.dot(d) < 0) {
          ok = true;
          break;
        }
      }
      shift = shift == 0 ? 1e-8 * diag_scale : shift * 10;
    }
    timings_.factorization_s += seconds_since(t0);
    if (!ok) {
      r.failure = "no descent direction even with a diagonal shift";
      return r;
    }
    const double max_move = d.cwiseAbs().maxCoeff();
    // Backtracking line search on P (Armijo).
    t0 = Clock::now();
    const double slope = gr.dot(d);
    double alpha = 1;
    Eigen::VectorXd x_try = x;
    double P_try = P;
    bool found = false;
    for (int k = 0; k <= settings_.max_line_search_halvings; ++k) {
      for (Eigen::Index i = 0; i < n; ++i)
        if (red[i] >= 0) x_try[i] = x[i] + alpha * d[red[i]];
      P_try = incremental_potential(x_try, x_hat, dt, terms, fixed);
      if (std::isfinite(P_try) && P_try <= P + 1e-4 * alpha * slope) {
        found = true;
        break;
      }
      alpha *= 0.5;
    }
    timings_.line_search_s += seconds_since(t0);
    if (!found) {
      // At round-off level a step that cannot decrease P has converged.
      if (max_move < 10 * settings_.tolerance_m) {
        r.converged = true;
        r.potential_end = P;
        *x_end = x;
        return r;
      }
      r.failure = "the line search found no decrease of the incremental potential";
      return r;
    }
    x = x_try;
    P = P_try;
    if (alpha * max_move < settings_.tolerance_m) {
      r.converged = true;
      r.potential_end = P;
      *x_end = x;
      return r;
    }
  }
  r.failure = "Newton did not converge in " + std::to_string(settings_.max_iterations) + " iterations";
  return r;
}

void StepSizeController::accepted(int newton_iterations) {
  if (newton_iterations <= easy_iterations) dt = std::min(dt_max, dt * growth);
}

bool StepSizeController::rejected() {
  if (dt * 0.5 < dt_min) return false;
  dt *= 0.5;
  return true;
}

}  // namespace tf::sim
