#pragma once
// `thermoform calibrate` (paper §3.3): the grid search over the four material parameters on
// a coarse sheet, a bounded local search from the best grid point, and the final evaluation of
// both at full sheet resolution; every simulation recorded in the state folder as it finishes,
// evaluated in parallel on a pool of jobs and shared among MPI ranks.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "tf/host/calibration/calibration_state.hpp"
#include "tf/host/calibration/ranks.hpp"
#include "tf/host/calibration/search_space.hpp"
#include "tf/sim/calibration/measured.hpp"
#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/params.hpp"

namespace tf::host::calibration {

struct CalibrateOptions {
  std::string mold_path, measured_path, params_path, ranges_path, out_path, state_dir;
  int grid = 5;
  int search_triangles = 1500;   // the sheet of the grid and the local search
  int triangles = 10000;         // the sheet of the final evaluation (as `thermoform simulate`)
  int jobs = 0;                  // simulations at a time per rank; 0: the cores of this machine / ranks on it
  int refine_evaluations = 64;   // budget of each local search (0: none)
  int local_starts = 3;          // local searches, from the best distinct grid points
  int final_candidates = 3;      // search points re-simulated at full resolution first (at least the grid's and the local search's best)
  // Then more, in the order of their search error, while one could be more than
  // same_tolerance_mm better at full resolution than the best found (judged by the coarse -
  // full differences of the points re-simulated), up to final_max in all.
  int final_max = 12;
  double same_tolerance_mm = 0.01;
  double max_translation_mm = 2.0;
  // Abandon a grid or local-search simulation once the lower bound of its error
  // (tf/sim/calibration/settled_error_bound.hpp) shows it cannot be among the points the stage
  // keeps; never changes the result, only which losing points have an error in errors.csv. Off
  // by default: the final stage needs the coarse errors of points beyond those the grid keeps,
  // and re-simulating the abandoned ones it checks costs back what the early stop saved
  // (docs/PERFORMANCE.md, "Calibration", third session).
  bool early_stop = false;
};

// Runs one simulation and its error; the seam where a test can count or a benchmark time.
struct EvaluationRequest {
  std::string stage;
  int index = -1;
  std::vector<double> u;  // normalised coordinates in the search space
  int triangles = 0;
  bool keep_points = false;  // keep the per-point errors (the final stage)
};

struct CalibrateResult {
  Evaluation grid_best;            // at the search resolution
  Evaluation refined_best;         // the best of the local searches, search resolution
  std::vector<Evaluation> local_search_bests;  // each local search's best, in the order of their starts
  Evaluation grid_best_full;       // both at full resolution
  Evaluation refined_best_full;
  Evaluation chosen;               // the one written to PARAMS.json (best at full resolution)
  std::vector<Evaluation> final_candidates;  // every point re-simulated at full resolution
  int discrepancy_probes = 0;      // grid points a quarter and half way down the ranking, re-simulated for D
  int discrepancy_samples = 0;     // points with both errors, search and full resolution
  double discrepancy_margin_mm = 0;  // max (search - full) + 2 sd over them
  int final_left_unchecked = 0;    // points that might still be better, left by final_max
  sim::Params params;              // PARAMS.json's content
  std::vector<Evaluation> evaluations;  // every record of the state, in order
  int simulations_run = 0;         // by this process, this run
  int simulations_reused = 0;      // read back from the state folder
  double wall_s = 0;
  std::vector<std::string> outputs;  // files written
};

// Everything the run needs that comes from files, loaded once.
struct CalibrationInputs {
  sim::Mesh mold;
  sim::MeasuredSheet measured;
  sim::Params base;
  SearchSpace space;
};
CalibrationInputs load_inputs(const CalibrateOptions& o);

// The fingerprint of what determines the results (not --jobs, not --out).
nlohmann::json fingerprint(const CalibrateOptions& o, const CalibrationInputs& in);

// The whole run. On ranks other than 0 the result holds the bests but no files are written.
CalibrateResult calibrate(const CalibrateOptions& o, const CalibrationInputs& in, const Ranks& ranks);

}  // namespace tf::host::calibration
