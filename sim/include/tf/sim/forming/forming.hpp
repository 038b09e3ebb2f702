#pragma once
// The forming simulation's public API (paper §3.2): a mold in, the formed sheet out, with
// the flat-to-formed correspondence the print image needs (the sheet keeps its connectivity:
// vertex i sits at flat_mm.row(i) on the printed sheet and at formed.row(i) after forming).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/params.hpp"
#include "tf/sim/progress.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

// The state after an accepted step, for a caller that traces a run (a test's trace) or watches
// it (the calibration's early stop, issue 15), both through SimulationOptions::step_observer: positions in the
// simulation frame (metres; the mold sits raised by mold_lift_m), per-face thickness and
// per-vertex state as the next step will see them. Valid only during the call. A glued vertex
// stays glued where it touched the mold (forming prescribes it there for the rest of the run),
// so its position in the MOLD file's coordinates, in_mold_frame_m(v), is already its final one.
struct FormingStep {
  const char* phase;  // "relaxation", "raise", "vacuum"
  double t_s;
  double dt_s;
  double mold_lift_m;
  const Eigen::VectorXd& x;
  const Eigen::VectorXd& thickness_m;
  const std::vector<VertexState>& state;
  const Faces* F = nullptr;                                          // the sheet's triangles
  const Eigen::Matrix<double, Eigen::Dynamic, 2>* flat_mm = nullptr;  // as FormingResult::flat_mm
  Eigen::Vector3d mold_to_sim{0, 0, 0};                              // as FormingResult::mold_to_sim
  int free_vertices = 0;
  // The run's work so far, refused and redone attempts included (a trace's cost per step).
  int newton_iterations = 0;
  int fresh_hessians = 0;
  Eigen::Vector3d in_mold_frame_m(int v) const {
    return x.segment<3>(3 * v) - Eigen::Vector3d(0, 0, mold_lift_m) - mold_to_sim;
  }
};
// Called after every accepted step; returning true stops the run there (completed = false,
// termination says so).
using StepObserver = std::function<bool(const FormingStep&)>;

struct SimulationOptions {
  int target_triangles = 10000;  // sheet resolution
  double max_wall_time_s = 0;    // 0: no limit
  // Solver controls (defaults are what the docs' convergence study used). Largest step per
  // phase (s); the raise's is also limited to max_raise_step_m of mold travel per step. The
  // relaxation's sag reaches its equilibrium at any step (backward Euler; its steps end in one
  // Newton iteration after 0.6 s): on the 2.5K pyramid steps of 12.5 ms, 50 ms, 0.2 s and the
  // whole 1 s gave the same formed sheet to 0.005 mm at the 99th percentile (Dec 21; 0.05 s until
  // then, 20 steps against 5).
  double max_step_relaxation_s = 0.2;
  double max_step_vacuum_s = 2e-3;
  double max_raise_step_m = 1e-3;
  double newton_tolerance_m = 1e-6;  // largest vertex move of a converged Newton iteration
  // CHOLMOD supernodal LLT (with OpenBLAS: 26 s against 33 s for Eigen's SimplicialLDLT on the
  // 10K pyramid, docs/PERFORMANCE.md) or Eigen's SimplicialLDLT.
  bool use_cholmod = true;
  // Threads of the linear solver's libraries (NewtonSettings::solver_threads; <= 0: theirs).
  int solver_threads = 1;
  // The vacuum phase ends early when no free vertex has glued for this many times the time
  // the vacuum needs to pull a free sheet across the whole chamber, t = sqrt(2 d rho h0 / p)
  // (2.2 ms for the paper's machine: 100 times is 0.22 s), however many vertices are still
  // free: the contact front has stalled, what is left are wrinkles, webs and folds held by their
  // glued neighbours, which the rest of vacuum_max_time_s would only creep (0: off).
  double vacuum_stall_crossings = 100;
  // Contact (issue 9). Glue a vertex at the projection of its end-of-step position onto the
  // offset of the surface its path met (false: where the path reaches the offset surface).
  bool glue_at_projection = true;
  // Solves per step: the first, then again with the new contacts prescribed (1: no re-solve).
  int contact_passes = 2;
  // In the vacuum phase a step that moves a free vertex more than this many mean lattice
  // spacings is redone shorter (0: off).
  double max_vacuum_move_spacings = 1.0;
  // Redo a step shorter when its new contacts collapse or invert a face.
  bool refuse_collapsing_contact = true;
  // Redo a step shorter when gluing its new contacts shrinks a face by more than this fraction
  // of the area the solve gave it (0: off). Gluing projects a vertex that went through the mold
  // onto the surface; the deeper it went, the farther that moves it sideways, and faces whose
  // corners glued together were squeezed by up to 19 % (issue 10's relief: 1.23 h0 at 1000
  // triangles, 1.33 h0 at 3000, in places that moved with the mesh). A shorter step goes less
  // deep, so the squeeze vanishes as the step shrinks. Measured (Dec 21, docs/simulation.md,
  // Contact): 0.05 holds the relief's thickest face at 1.01-1.04 h0 from 700 to 3000 triangles
  // and the 10K pyramid's at 1.00 h0 (1.27 without), and the wall bands of test_forming_
  // convergence agree better across meshes and steps, for 33 % more CPU time on the 10K pyramid
  // (24 vacuum steps instead of 6); 0.1 costs 6 % and fixes the relief too, but the cone's bands
  // then no longer converge in the step; 0.2 leaves the relief at 1.23 h0.
  double max_glue_squeeze = 0.05;
  // The thickness, in h0, above which the compression barrier (compression_barrier.hpp)
  // resists a face's further squeezing; 0: no barrier (the membrane alone, which lets a face
  // collapse under a pull above its largest compressive force).
  double compression_barrier_onset = 1.5;
  // Its stiffness k in units of the membrane's (E_f = k Y V_f b(s)).
  double compression_barrier_stiffness = 10;
  // Watches every accepted step and may stop the run (see FormingStep); empty: none.
  StepObserver step_observer;
};

struct PhaseReport {
  std::string name;              // "relaxation", "raise", "vacuum"
  double simulated_time_s = 0;
  int steps = 0;
  int newton_iterations = 0;
  double wall_time_s = 0;
};

// Where the wall time went (seconds, whole run): solver assembly, factorisations and solves,
// line-search evaluations, contact queries, post-step updates (plasticity, thickness).
struct FormingTimings {
  double assembly_s = 0;
  double factorization_s = 0;
  double line_search_s = 0;
  double contact_s = 0;
  double update_s = 0;
  int factorizations = 0;
  int symbolic_analyses = 0;
  int analyses_kept = 0;           // new free sets solved within a kept analysis (SolverTimings)
  int rejected_steps = 0;
  int fresh_hessians = 0;          // Newton iterations that assembled a new Hessian
  int shifted_factorizations = 0;  // factorisations of a diagonally shifted Hessian
  int contact_resolves = 0;        // steps solved again with their new contacts prescribed
  int bounded_steps = 0;           // vacuum steps redone shorter for moving too far
  int collapse_refusals = 0;       // steps redone shorter because gluing collapsed or squeezed a face
  // Process CPU time (all threads) per stage, seconds: the solver's stages (SolverTimings'
  // cpu_* fields), the contact queries (without their re-solves, which count as solver
  // stages), the post-step updates, and the whole run; the rest of cpu_total_s is per-step
  // set-up (vacuum activity, creep moduli, term lists, vectors).
  double cpu_total_s = 0;
  double cpu_setup_s = 0;
  double cpu_hessian_s = 0;
  double cpu_gather_s = 0;
  double cpu_pattern_s = 0;  // part of cpu_gather_s (SolverTimings)
  double cpu_gradient_s = 0;
  double cpu_factor_s = 0;
  double cpu_symbolic_s = 0;  // part of cpu_factor_s (SolverTimings)
  double cpu_solve_s = 0;
  double cpu_line_search_s = 0;
  double cpu_contact_query_s = 0;
  double cpu_update_s = 0;
};

struct FormingResult {
  Faces F;                        // the sheet's triangles
  Eigen::Matrix<double, Eigen::Dynamic, 2> flat_mm;  // flat sheet, mm, origin at the sheet centre,
                                                     // x right, y away from the operator
  Vertices formed;                // formed sheet, metres, in the MOLD file's own coordinates
  Eigen::VectorXd thickness_m;    // per face, after forming
  std::vector<VertexState> state; // per vertex at the end (free, clamped, glued)
  std::vector<PhaseReport> phases;
  std::string termination;        // why the simulation stopped ("all free vertices glued", ...)
  bool completed = false;         // false: stopped early (see termination), result is partial
  std::vector<std::string> warnings;
  FormingTimings timings;
  // The placement: MOLD file coordinates = simulation frame - mold_to_sim (metres); the
  // simulation frame has the lowered platform top at z = 0 and the clamp plane at
  // z = chamber_depth. At the end the mold sits raised by final_mold_lift_m.
  Eigen::Vector3d mold_to_sim{0, 0, 0};
  double final_mold_lift_m = 0;
};

// The stall time above for these parameters (s; 0 when vacuum_stall_crossings is 0).
double vacuum_stall_time_s(const Params& params, const SimulationOptions& options);

}  // namespace tf::sim

namespace tf::sim {
// Runs relaxation, raise and vacuum for `mold` (metres, in its file's coordinates; placed on
// the platform internally). Throws tf::sim::Error for input it cannot simulate (a mold larger
// than the sheet's forming area or taller than the chamber, bad parameters); a run that cannot
// continue returns what it has with completed = false and the reason in termination.
FormingResult simulate_forming(const Mesh& mold, const Params& params, const SimulationOptions& options,
                               const ProgressFn& progress = {});
}  // namespace tf::sim
