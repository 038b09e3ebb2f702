// bench_sim_forming: the forming simulation of the pyramid calibration mold (paper §3.3) with
// the paper's parameters. Prints, per sheet resolution, the median wall time of repeated runs,
// the process's peak RSS and where the time went (assembly, factorisation, contact queries,
// line search). Run one resolution per process for a clean peak RSS:
//   bench_sim_forming --triangles 10000 --repeats 3 [--solver cholmod|eigen] [--mold examples/pyramid.stl]
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "tf/sim/forming/forming.hpp"
#include "tf/sim/forming/forming_output.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace {

// The calibration pyramid when no file is given: square base 120 mm, 60 mm tall, closed.
tf::sim::Mesh generated_pyramid() {
  tf::sim::Mesh m;
  const double b = 0.06, h = 0.06;
  m.V.resize(5, 3);
  m.V << -b, -b, 0, b, -b, 0, b, b, 0, -b, b, 0, 0, 0, h;
  m.F.resize(6, 3);
  m.F << 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 0, 2, 1, 0, 3, 2;
  m.source_path = "generated pyramid 120 x 120 x 60 mm";
  return m;
}

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// The 1-minute load average: other processes share the cores, and the figures say so.
double load_average() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark of the forming simulation on the pyramid calibration mold"};
  std::vector<int> triangles{2500};
  int repeats = 3;
  std::string solver = "cholmod";
  std::string mold_path, positions_path;
  app.add_option("--positions", positions_path,
                 "write the last run's formed vertex positions (mm, MOLD coordinates) and states, one vertex a line, "
                 "to compare two builds' results");
  app.add_option("--triangles", triangles, "sheet resolutions (one process per value gives a clean peak RSS)");
  app.add_option("--repeats", repeats, "runs per resolution (median reported)");
  double newton_tolerance_m = tf::sim::SimulationOptions{}.newton_tolerance_m;
  app.add_option("--newton-tolerance-m", newton_tolerance_m,
                 "Newton tolerance (m): to see how much of a difference between two builds' results is solver tolerance");
  app.add_option("--solver", solver, "cholmod (supernodal, the default) or eigen (SimplicialLDLT)")
      ->check(CLI::IsMember({"cholmod", "eigen"}));
  app.add_option("--mold", mold_path, "mold file (mm); default: examples/pyramid.stl if present, else a generated pyramid");
  tf::sim::SimulationOptions defaults;
  int solver_threads = defaults.solver_threads;
  app.add_option("--solver-threads", solver_threads,
                 "threads of OpenBLAS and CHOLMOD's OpenMP during factorisations and solves (0: the libraries' defaults)");
  bool projection = defaults.glue_at_projection, refuse = defaults.refuse_collapsing_contact;
  int passes = defaults.contact_passes;
  double move_spacings = defaults.max_vacuum_move_spacings;
  app.add_option("--glue-at-projection", projection, "contact: glue at the projection of the end-of-step position (1) "
                 "or where the path meets the offset surface (0)");
  app.add_option("--contact-passes", passes, "solves per step with new contacts prescribed (1: no re-solve)");
  app.add_option("--vacuum-move-spacings", move_spacings, "largest vacuum-step move in lattice spacings (0: off)");
  app.add_option("--refuse-collapse", refuse, "redo a step whose contacts collapse a face (1) or not (0)");
  double glue_squeeze = defaults.max_glue_squeeze;
  app.add_option("--max-glue-squeeze", glue_squeeze,
                 "redo a step whose gluing shrinks a face by more than this fraction of its solved area (0: off)");
  double barrier_onset = defaults.compression_barrier_onset;
  bool timeline = false;
  app.add_flag("--timeline", timeline,
               "print every accepted step of the last run: phase, t, dt, free vertices, and the wall time, Newton "
               "iterations and fresh Hessians since the "
               "previous accepted step (refused and redone attempts included)");
  app.add_option("--compression-barrier-onset", barrier_onset,
                 "thickness (in h0) above which the compression barrier acts (0: no barrier)");
  CLI11_PARSE(app, argc, argv);
  const auto bundled = std::filesystem::path(__FILE__).parent_path().parent_path() / "examples" / "pyramid.stl";
  if (mold_path.empty() && std::filesystem::exists(bundled)) mold_path = bundled.string();
  const tf::sim::Mesh mold = mold_path.empty() ? generated_pyramid() : tf::sim::load_model(mold_path);
  std::printf("mold: %s; solver: %s; repeats: %d\n", mold_path.empty() ? mold.source_path.c_str() : mold_path.c_str(),
              solver == "cholmod" ? "CHOLMOD supernodal LLT" : "Eigen SimplicialLDLT", repeats);
  std::printf("%9s %9s %9s %9s %9s %9s %9s %9s %7s %6s %s\n", "triangles", "median_s", "assembly", "factor",
              "linesrch", "contact", "updates", "rss_MiB", "newton", "steps", "termination");
  for (int n : triangles) {
    std::vector<double> wall, cpu;
    double load_first = -1, load_last = -1;
    tf::sim::FormingResult last;
    for (int r = 0; r < repeats; ++r) {
      tf::sim::SimulationOptions o;
      o.target_triangles = n;
      o.use_cholmod = solver == "cholmod";
      o.solver_threads = solver_threads;
      o.newton_tolerance_m = newton_tolerance_m;
      o.glue_at_projection = projection;
      o.contact_passes = passes;
      o.max_vacuum_move_spacings = move_spacings;
      o.refuse_collapsing_contact = refuse;
      o.max_glue_squeeze = glue_squeeze;
      o.compression_barrier_onset = barrier_onset;
      const double load0 = load_average(), cpu0 = cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      auto t_prev = t0;
      if (timeline && r + 1 == repeats)
        o.step_observer = [&t_prev, newton = 0, fresh = 0](const tf::sim::FormingStep& s) mutable {
          const auto now = std::chrono::steady_clock::now();
          std::printf("  step %-10s t %.6f s  dt %.3e s  free %6d  wall %7.1f ms  Newton %3d  fresh %2d\n", s.phase,
                      s.t_s, s.dt_s, s.free_vertices, 1e3 * std::chrono::duration<double>(now - t_prev).count(),
                      s.newton_iterations - newton, s.fresh_hessians - fresh);
          t_prev = now;
          newton = s.newton_iterations;
          fresh = s.fresh_hessians;
          return false;
        };
      last = tf::sim::simulate_forming(mold, tf::sim::Params{}, o);
      wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      cpu.push_back(cpu_seconds() - cpu0);
      if (load_first < 0) load_first = load0;
      load_last = load_average();
      std::printf("  run %d: %d triangles, wall %.2f s, CPU %.2f s, %d factorisations (%d shifted), %d fresh Hessians, "
                  "%d symbolic analyses (%d new free sets within a kept one), %d rejected steps, load average %.2f -> %.2f\n",
                  r + 1, static_cast<int>(last.F.rows()), wall.back(), cpu.back(),
                  last.timings.factorizations, last.timings.shifted_factorizations, last.timings.fresh_hessians,
                  last.timings.symbolic_analyses, last.timings.analyses_kept, last.timings.rejected_steps, load0,
                  load_average());
      std::fflush(stdout);
    }
    {
      // The faces whose corners are all glued: their thinnest edge and thickest face (a
      // crushed glued face is short and thick, issue 9).
      double min_edge = 1e9, max_h = 0, min_h = 1e9;
      for (Eigen::Index f = 0; f < last.F.rows(); ++f) {
        bool all = true;
        for (int k = 0; k < 3; ++k) all &= last.state[last.F(f, k)] == tf::sim::VertexState::kGlued;
        if (!all) continue;
        for (int k = 0; k < 3; ++k)
          min_edge = std::min(min_edge, (last.formed.row(last.F(f, k)) - last.formed.row(last.F(f, (k + 1) % 3))).norm());
        max_h = std::max(max_h, last.thickness_m[f]);
        min_h = std::min(min_h, last.thickness_m[f]);
      }
      std::printf("  glued faces: shortest edge %.3f mm, thickness %.4f to %.4f mm; all faces %.4f to %.4f mm; "
                  "%d contact re-solves, %d bounded vacuum steps, %d collapse refusals\n",
                  min_edge * 1e3, min_h * 1e3, max_h * 1e3, last.thickness_m.minCoeff() * 1e3,
                  last.thickness_m.maxCoeff() * 1e3, last.timings.contact_resolves, last.timings.bounded_steps,
                  last.timings.collapse_refusals);
    }
    {
      // Where the last run's CPU time went (process CPU time, all threads; cpu_clock.hpp).
      const auto& t = last.timings;
      const double known = t.cpu_setup_s + t.cpu_hessian_s + t.cpu_gather_s + t.cpu_gradient_s + t.cpu_factor_s +
                           t.cpu_solve_s + t.cpu_line_search_s + t.cpu_contact_query_s + t.cpu_update_s;
      std::printf("  CPU stages (s): total %.2f = fresh Hessians %.2f + gather %.2f + gradients %.2f + "
                  "factorisations %.2f + solves %.2f + line search %.2f + step set-up %.2f + contact queries %.2f + "
                  "updates %.2f + other per-step %.2f; the gather's new patterns %.2f, the factorisations' symbolic analyses %.2f\n",
                  t.cpu_total_s, t.cpu_hessian_s, t.cpu_gather_s, t.cpu_gradient_s, t.cpu_factor_s, t.cpu_solve_s,
                  t.cpu_line_search_s, t.cpu_setup_s, t.cpu_contact_query_s, t.cpu_update_s, t.cpu_total_s - known, t.cpu_pattern_s,
                  t.cpu_symbolic_s);
    }
    for (const auto& p : last.phases)
      std::printf("  phase %-10s %8.4f s simulated, %5d steps, %5d Newton iterations, %7.2f s wall\n", p.name.c_str(),
                  p.simulated_time_s, p.steps, p.newton_iterations, p.wall_time_s);
    if (!positions_path.empty()) {
      std::FILE* f = std::fopen(positions_path.c_str(), "w");
      if (!f) {
        std::fprintf(stderr, "bench_sim_forming: cannot write %s\n", positions_path.c_str());
        return 1;
      }
      for (Eigen::Index v = 0; v < last.formed.rows(); ++v)
        std::fprintf(f, "%.6f %.6f %.6f %d\n", last.formed(v, 0) * 1e3, last.formed(v, 1) * 1e3,
                     last.formed(v, 2) * 1e3, static_cast<int>(last.state[v]));
      std::fclose(f);
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    int newton = 0, steps = 0;
    for (const auto& p : last.phases) newton += p.newton_iterations, steps += p.steps;
    const auto& t = last.timings;
    std::printf("%9ld %9.2f %9.2f %9.2f %9.2f %9.3f %9.2f %9.0f %7d %6d %s\n", static_cast<long>(last.F.rows()),
                median(wall), t.assembly_s, t.factorization_s, t.line_search_s, t.contact_s, t.update_s,
                ru.ru_maxrss / 1024.0, newton, steps, last.termination.c_str());
    // One line to quote (docs/PERFORMANCE.md): medians over the runs, the process's page faults
    // and peak RSS, the last run's counts, and the load the figures were taken at.
    std::printf("SUMMARY triangles %ld: median wall %.2f s, median CPU %.2f s, peak RSS %.0f MiB, %ld minor page "
                "faults, %d factorisations (%d shifted), %d fresh Hessians, %d Newton iterations, %d steps, %d runs, "
                "load %.1f -> %.1f, %s\n",
                static_cast<long>(last.F.rows()), median(wall), median(cpu), ru.ru_maxrss / 1024.0,
                static_cast<long>(ru.ru_minflt), t.factorizations, t.shifted_factorizations, t.fresh_hessians, newton,
                steps, repeats, load_first, load_last, last.termination.c_str());
  }
  return 0;
}
