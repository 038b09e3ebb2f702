#pragma once
// Backward Euler as the minimisation of the incremental potential
//   P(x) = 1/2 (x - x^)^T M (x - x^) / dt^2 + sum_terms E(x),   x^ = x_k + dt v_k,
// by Newton's method with a backtracking (Armijo) line search on P itself. The Hessian is
// made positive semi-definite per element by the terms (project_psd), a diagonal shift is the
// fallback when the factorisation still fails; vertices with prescribed end-of-step positions
// (clamped, glued) are eliminated from the linear system; the symbolic analysis is reused
// while the sparsity pattern of the reduced system stays the same or the free set only shrinks
// (NewtonSettings::keep_analysis_down_to).
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tf/sim/forming/energy.hpp"

namespace tf::sim {

enum class LinearSolverKind { kEigenLDLT, kCholmod };

struct NewtonSettings {
  int max_iterations = 30;          // more than this is a failed step (the step is halved)
  double tolerance_m = 1e-7;        // converged when no vertex moves more than this in one iteration
  int max_line_search_halvings = 40;
  LinearSolverKind solver = LinearSolverKind::kEigenLDLT;
  // Threads the linear solver's libraries (OpenBLAS, CHOLMOD's OpenMP regions) may use during a
  // factorisation or solve; <= 0: their defaults. 1 by default: on these matrices their extra
  // threads only spin (solver_threads.hpp; 10 K pyramid: about half the CPU time went there).
  int solver_threads = 1;
  // Evaluate each elastic term and its viscous counterpart over the same elements as one term
  // (combined_energy.hpp): one pass, one PSD projection and one triplet block per element.
  bool combine_elastic_and_viscous = true;
  // Reuse the last factorisation (any dt, the same free set) while it descends fast; see step().
  bool reuse_factorization = true;
  // ... also when vertices were fixed since it was made (the free set within its rows).
  bool reuse_across_fixing = true;
  // Evaluate only the elements with a free vertex (EnergyTerm::set_fixed_vertices): the others
  // are constants of the step. Off only to measure what it saves.
  bool skip_fixed_elements = true;
  // Keep a symbolic analysis (fill-reducing ordering, elimination tree; the last two are kept)
  // while the free coordinates are a subset of those it was made for and at least this fraction
  // of them: the
  // Hessian is then assembled in the analysed rows, those fixed since decoupled (zero
  // off-diagonal, right-hand side 0). Each factorisation costs the analysed pattern's flops, so
  // a much smaller free set is analysed anew. > 1: a new analysis for every new pattern. 0.95:
  // on the pyramid lower values saved analyses but added more factorisation flops than the
  // analyses cost (docs/PERFORMANCE.md, issue 9, helper sim9p).
  double keep_analysis_down_to = 0.95;
};

// Where the wall time of the solver went (seconds, accumulated over all steps).
struct SolverTimings {
  double assembly_s = 0;       // energy gradients + Hessian triplets + sparse matrix build
  double factorization_s = 0;  // symbolic + numeric factorisation and solves
  double line_search_s = 0;    // potential evaluations in the line search
  int factorizations = 0;
  int symbolic_analyses = 0;
  int analyses_kept = 0;  // new gather lists made within a kept analysis (a smaller free set or pattern)
  int fresh_hessians = 0;          // Newton iterations that assembled a new Hessian
  int shifted_factorizations = 0;  // factorisations of a diagonally shifted Hessian
  // Process CPU time (cpu_clock.hpp, all threads) per stage, seconds: the step's set-up (free
  // numbering, initial potential), fresh Hessians' term evaluations (element kernels with
  // their PSD projections, gradients, triplets), the gather into the sparse matrix (with the
  // diagonal shift), gradient-only evaluations of reused factorisations, numeric + symbolic
  // factorisations, triangular solves, line-search potentials.
  double cpu_setup_s = 0;
  double cpu_hessian_s = 0;
  double cpu_gather_s = 0;
  double cpu_pattern_s = 0;  // of cpu_gather_s: the matrix's pattern and gather lists, made anew
                             // when the free set or the terms' structure changes
  double cpu_gradient_s = 0;
  double cpu_factor_s = 0;
  double cpu_symbolic_s = 0;  // of cpu_factor_s: symbolic analyses (fill-reducing ordering, elimination tree)
  double cpu_solve_s = 0;
  double cpu_line_search_s = 0;
};

struct StepResult {
  bool converged = false;
  int newton_iterations = 0;
  int hessian_evaluations = 0;  // iterations that assembled and factorised a fresh Hessian
  std::string failure;          // why it did not converge ("" on success)
  double potential_start = 0;   // P at the initial guess (J)
  double potential_end = 0;     // P at the accepted end-of-step positions (J)
};

class BackwardEulerSolver {
 public:
  // mass_per_dof: lumped mass (kg) of every coordinate (size 3n, each vertex's mass repeated).
  BackwardEulerSolver(Eigen::VectorXd mass_per_dof, NewtonSettings settings = {});
  ~BackwardEulerSolver();
  BackwardEulerSolver(const BackwardEulerSolver&) = delete;
  BackwardEulerSolver& operator=(const BackwardEulerSolver&) = delete;

  // One step of length dt from positions x_k with velocities v_k. fixed[i] marks vertex i
  // as prescribed: its end-of-step position is taken from x_prescribed. The initial guess is
  // x_k + dt v_k for free vertices. On convergence *x_end holds the end-of-step positions;
  // otherwise *x_end is unchanged. The terms see full 3n position vectors.
  StepResult step(const Eigen::VectorXd& x_k, const Eigen::VectorXd& v_k,
                  const Eigen::VectorXd& x_prescribed, const std::vector<bool>& fixed, double dt,
                  const std::vector<const EnergyTerm*>& terms, Eigen::VectorXd* x_end);

  // P(x) for the given step (exposed for tests: it must decrease at every iteration).
  double incremental_potential(const Eigen::VectorXd& x, const Eigen::VectorXd& x_hat, double dt,
                               const std::vector<const EnergyTerm*>& terms,
                               const std::vector<bool>& fixed) const;

  const SolverTimings& timings() const { return timings_; }
  const NewtonSettings& settings() const { return settings_; }

 private:
  struct Factorizer;
  struct Assembly;
  // P(x) as above; with g, also the terms' gradient at x (without the kinetic part) in *g.
  double potential_and_terms_gradient(const Eigen::VectorXd& x, const Eigen::VectorXd& x_hat, double dt,
                                      const std::vector<const EnergyTerm*>& terms, const std::vector<bool>& fixed,
                                      Eigen::VectorXd* g) const;
  // Builds assembly_->H from assembly_->trip (each term's name and triplet count in term_counts),
  // in the free numbering red (m free coordinates) or in the last analysis's rows.
  // varying_ranges: the triplet ranges [begin, end) of the terms whose elements depend on x
  // (EnergyTerm::hessian_elements_depend_on_x), compared index by index.
  void assemble_reduced(const std::vector<std::pair<std::string_view, size_t>>& term_counts,
                        const std::vector<std::pair<size_t, size_t>>& varying_ranges,
                        const std::vector<int>& red, int m, double inv_dt2);
  Eigen::VectorXd mass_;
  NewtonSettings settings_;
  SolverTimings timings_;
  std::unique_ptr<Factorizer> factorizer_;
  std::unique_ptr<Assembly> assembly_;
  bool factor_valid_ = false;  // factorizer_ holds a usable factorisation for factor_red_
  std::vector<int> factor_red_;
  std::vector<int> factor_rows_;  // full coordinate -> row of the factorised matrix (-1: none)
  int factor_row_count_ = 0;
  // Whether every free coordinate of red is a row of the factorised matrix.
  bool within_factor_rows(const std::vector<int>& red) const;
  // The factorisation's solve for a right-hand side over red's free coordinates (size m), in the
  // factorised matrix's rows: zero on its rows not free now (decoupled rows of coordinates fixed
  // since its analysis, or vertices contact fixed since it was made), the solution read back on
  // the free ones.
  Eigen::VectorXd solve_in_factor_rows(const Eigen::VectorXd& b, const std::vector<int>& red, int m);
  double last_relative_shift_ = 0;  // diagonal shift / largest diagonal of the last fresh Hessian
};

// Adaptive step size: halved on a failed step, grown by `growth` after every accepted one,
// within [min, max]. It does not look at how the solver converged (fresh Hessians, Newton
// iterations): a faster solver must not change the sequence of steps, hence the result.
struct StepSizeController {
  double dt;
  double dt_min;
  double dt_max;
  double growth = 1.5;
  // After a converged step.
  void accepted();
  // After a failed step; false when the step cannot be halved any more.
  bool rejected();
};

}  // namespace tf::sim
