// thermoform calibrate: the parameter fit of paper §3.3 (docs/calibration.md, "Fitting the
// parameters"): grid search on a coarse sheet, local search, final evaluation at full
// resolution, resumable through --state, parallel on --jobs and across MPI ranks.
#include <cstdio>
#include <iostream>
#include <memory>

#include "tf/host/calibration/calibrate.hpp"
#include "tf/host/command.hpp"
#include "tf/sim/error.hpp"

namespace {

namespace cal = tf::host::calibration;

tf::host::CommandRegistrar reg{
    "calibrate",
    "Fit the four material parameters to MEASURED.json (grid search + local search): writes PARAMS.json, errors.csv, pictures",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto o = std::make_shared<cal::CalibrateOptions>();
      cmd.add_option("--mold", o->mold_path, "the calibration mold (mm; OBJ, STL or any format assimp reads)")->required();
      cmd.add_option("--measured", o->measured_path, "MEASURED.json from `thermoform measure` (or any source of measured sheet points)")
          ->required();
      cmd.add_option("--out", o->out_path,
                     "PARAMS.json to write (the best parameters); beside it STEM_errors.csv, STEM_report.json, "
                     "STEM_histogram.png, STEM_error_map.png")
          ->required();
      cmd.add_option("--params", o->params_path, "PARAMS.json with the fixed parameters (sheet, machine); default: the paper's");
      cmd.add_option("--grid", o->grid, "points per parameter of the grid (default 5: 625 simulations)");
      cmd.add_option("--ranges", o->ranges_path,
                     "R.json: {\"youngs_modulus_pa\": [lo, hi], ...}; default the paper's ranges (Y [5e5, 5e6] Pa, creep "
                     "[0, 1000] 1/s, yield [0, 0.1], viscosity [0, 1e-4] s)");
      cmd.add_option("--jobs", o->jobs, "simulations at a time (per MPI rank); default: the cores / the ranks on this machine");
      cmd.add_option("--state", o->state_dir, "state folder: finished simulations, for resuming (default: OUT.state)");
      cmd.add_option("--search-triangles", o->search_triangles, "sheet triangles of the grid and local search (default 1500)");
      cmd.add_option("--triangles", o->triangles, "sheet triangles of the final evaluation (default 10000, as simulate)");
      cmd.add_option("--refine-evaluations", o->refine_evaluations, "trial points of each local search (default 64; 0: none)");
      cmd.add_option("--local-starts", o->local_starts,
                     "local searches, from the best distinct grid points (default 3: the error has more than one basin)");
      cmd.add_option("--final-candidates", o->final_candidates,
                     "best search points re-simulated at full resolution first, the best of all re-simulated wins (default 3)");
      cmd.add_option("--final-max", o->final_max,
                     "at most this many points re-simulated at full resolution (default 12; see --same-tolerance-mm)");
      cmd.add_option("--same-tolerance-mm", o->same_tolerance_mm,
                     "after the --final-candidates, more search points are re-simulated at full resolution while one "
                     "could be more than this much better there than the best found (default 0.01 mm)");
      cmd.add_flag("--early-stop", o->early_stop,
                   "abandon a grid or local-search simulation once a lower bound of its error shows it cannot be "
                   "among the points its stage keeps (saves about 6 % of CPU; off by default: the final stage then "
                   "has to finish the abandoned points it checks)");
      cmd.add_option("--max-translation-mm", o->max_translation_mm, "bound of the registration translation (default 2 mm)");
      return [o]() {
        if (o->state_dir.empty()) o->state_dir = o->out_path + ".state";
        cal::Ranks ranks;
        cal::CalibrationInputs in;
        cal::CalibrateResult r;
        try {
          in = cal::load_inputs(*o);
          r = cal::calibrate(*o, in, ranks);
        } catch (const std::exception& e) {
          if (ranks.size() == 1) throw;
          std::fprintf(stderr, "error (rank %d): %s\n", ranks.rank(), e.what());
          ranks.abort_all(1);
        }
        if (!ranks.root()) return 0;
        auto line = [&](const char* what, const cal::Evaluation& e) {
          std::printf("%-34s error %.4f mm (translation %.2f %.2f %.2f mm) at", what, e.error_mm, e.translation_mm.x(),
                      e.translation_mm.y(), e.translation_mm.z());
          for (size_t d = 0; d < in.space.ranges.size(); ++d)
            std::printf(" %s %.6g", in.space.ranges[d].name.c_str(), e.values[d]);
          std::printf(" [%d triangles]\n", e.triangles);
        };
        line("grid best:", r.grid_best);
        line("local search best:", r.refined_best);
        line("grid best, full resolution:", r.grid_best_full);
        line("local search best, full resolution:", r.refined_best_full);
        for (const auto& e : r.final_candidates) line("candidate, full resolution:", e);
        line("chosen (PARAMS.json):", r.chosen);
        std::printf("calibrate: best error %.4f mm; %d simulations run, %d from the state, %.1f s; wrote", r.chosen.error_mm,
                    r.simulations_run, r.simulations_reused, r.wall_s);
        for (const auto& f : r.outputs) std::printf(" %s", f.c_str());
        std::printf("\n");
        return 0;
      };
    }};

}  // namespace
