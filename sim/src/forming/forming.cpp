// simulate_forming: relaxation, raise and vacuum (paper §3.2 "Simulation stages") on the
// backward-Euler solver, with sticky contact against the rising mold and its base plate.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "tf/sim/forming/admissible_step.hpp"
#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/forming/compression_barrier.hpp"
#include "tf/sim/forming/contact.hpp"
#include "tf/sim/forming/cpu_clock.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/external_energy.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/forming/forming_placement.hpp"
#include "tf/sim/forming/integrator.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/plasticity.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"
#include "tf/sim/forming/viscous_energy.hpp"

namespace tf::sim {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g s", t);
  return buf;
}

// Per-vertex thickness: the mean of the incident faces' thicknesses.
Eigen::VectorXd vertex_thickness(const Sheet& s) {
  Eigen::VectorXd h = Eigen::VectorXd::Zero(s.num_vertices());
  Eigen::VectorXd n = Eigen::VectorXd::Zero(s.num_vertices());
  for (int f = 0; f < s.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      h[s.F(f, k)] += s.thickness[f];
      n[s.F(f, k)] += 1;
    }
  return h.cwiseQuotient(n.cwiseMax(1));
}

struct Phase {
  const char* name;
  double duration_s;
  bool vacuum;
  bool stop_when_all_glued;
  double dt_max;
};

// The vacuum pulls a free vertex only when the mold or the base plate lies on its vacuum
// side, no farther than the chamber is deep (a ray from the vertex along -normal, the
// direction the pressure pulls, meets them before a wall): the evacuated air is between the
// sheet and the mold, and no gap between them is deeper than the chamber. A patch the
// pressure would drive anywhere else is one that has turned over (passed through the sheet
// or the mold between two glued rings, a web at an undercut): on the real machine the air
// there is on the atmosphere side, and the constant pull on it, against a membrane that
// creeps without limit, would blow it out of the machine. Clamped and glued vertices stay active (they are
// prescribed; keeping them leaves every free vertex's ring closed).
std::vector<char> vacuum_activity(const Sheet& sheet, const Eigen::VectorXd& x, const MoldContact& contact,
                                  double lift, double reach, int* inactive_free) {
  const int nv = sheet.num_vertices();
  const Vertices normal = vertex_normals(unflatten(x), sheet.F);
  std::vector<char> active(nv, 1);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 64), [&](const tbb::blocked_range<int>& range) {
    for (int v = range.begin(); v != range.end(); ++v) {
      if (sheet.state[v] != VertexState::kFree) continue;
      const Eigen::Vector3d origin = x.segment<3>(3 * v) - Eigen::Vector3d(0, 0, lift);
      active[v] = contact.ray_hits(origin, -normal.row(v).transpose(), reach);
    }
  });
  *inactive_free = static_cast<int>(std::count(active.begin(), active.end(), 0));
  return active;
}

// The vacuum phase's first step: the pressure accelerates a free vertex by at most
// p / (rho h) (h its faces' least thickness, the thinned sheet moves fastest), so a step that
// keeps it within max_vacuum_move_spacings lattice spacings at that acceleration from its
// current speed is the first the move bound would accept; starting at max_step_vacuum_s
// instead was refused for moving ~10 spacings after a full solve (10K pyramid: 11 Newton
// iterations, 6 fresh Hessians). A backward-Euler step moves by v dt + a dt^2 under a constant
// acceleration (v1 = v0 + a dt, x1 = x0 + v1 dt), twice the exact 1/2 a dt^2: sized for the
// exact motion, the first step moved 1.8 bounds and was refused after 26 Newton iterations
// (2.5K pyramid, Dec 21). The move bound still checks the step.
double vacuum_onset_step_s(const Sheet& sheet, const Eigen::VectorXd& vel, const Params& params,
                           const SimulationOptions& options, double spacing) {
  const double p = params.vacuum_pressure_kpa * 1e3;
  const double bound = options.max_vacuum_move_spacings * spacing;
  if (!(bound > 0) || !(p > 0)) return std::numeric_limits<double>::infinity();
  double h = std::numeric_limits<double>::infinity(), v = 0;
  for (int f = 0; f < sheet.num_faces(); ++f) {
    bool free = false;
    for (int k = 0; k < 3; ++k) free |= sheet.state[sheet.F(f, k)] == VertexState::kFree;
    if (free) h = std::min(h, sheet.thickness[f]);
  }
  for (int i = 0; i < sheet.num_vertices(); ++i)
    if (sheet.state[i] == VertexState::kFree) v = std::max(v, vel.segment<3>(3 * i).norm());
  if (!std::isfinite(h)) return std::numeric_limits<double>::infinity();
  const double a = p / (params.density_kg_per_m3 * h);
  return (std::sqrt(v * v + 4 * a * bound) - v) / (2 * a);  // a dt^2 + v dt = bound
}

// The vacuum's steps aim at this fraction of max_glue_squeeze (see the controller below).
constexpr double kGlueSqueezeTarget = 0.5;

}  // namespace

double vacuum_stall_time_s(const Params& params, const SimulationOptions& options) {
  const double p = params.vacuum_pressure_kpa * 1e3;
  if (!(options.vacuum_stall_crossings > 0) || !(p > 0)) return 0;
  const double crossing = std::sqrt(2 * params.chamber_depth_mm * 1e-3 * params.density_kg_per_m3 *
                                    params.sheet_thickness_mm * 1e-3 / p);
  return options.vacuum_stall_crossings * crossing;
}

FormingResult simulate_forming(const Mesh& mold, const Params& params, const SimulationOptions& options,
                               const ProgressFn& progress) {
  const auto wall0 = Clock::now();
  const double cpu0 = process_cpu_s();
  const MoldPlacement placed = place_mold_for_forming(mold, params);
  Sheet sheet = make_sheet(params, options.target_triangles);
  const double z_clamp = params.chamber_depth_mm * 1e-3;
  const int nv = sheet.num_vertices();

  FormingResult res;
  res.F = sheet.F;
  res.flat_mm = sheet.X_flat.leftCols<2>() * 1e3;
  res.mold_to_sim = placed.translation;

  // Base plate: the platform top around the mold, filling the vacuum box, whose walls stand
  // under the clamp frame's inner edge (the free sheet's border).
  const Eigen::Vector2d box_half((params.sheet_width_mm - 2 * params.clamp_overlap_mm) * 0.5e-3,
                                 (params.sheet_length_mm - 2 * params.clamp_overlap_mm) * 0.5e-3);
  const MoldContact contact(placed.V, mold.F, -box_half, box_half, true);

  Eigen::VectorXd x = flatten(sheet.X_flat);
  for (int v = 0; v < nv; ++v) x[3 * v + 2] = z_clamp;
  Eigen::VectorXd vel = Eigen::VectorXd::Zero(x.size());
  std::vector<Eigen::Vector3d> glued_at(nv, Eigen::Vector3d::Zero());  // mold-frame positions

  NewtonSettings ns;
  ns.tolerance_m = options.newton_tolerance_m;
  ns.solver = options.use_cholmod ? LinearSolverKind::kCholmod : LinearSolverKind::kEigenLDLT;
  ns.solver_threads = options.solver_threads;
  BackwardEulerSolver solver(per_coordinate(lumped_masses(sheet, params)), ns);

  const MembraneEnergy membrane(sheet, params);
  const BendingEnergy bending(sheet, params);
  const GravityEnergy gravity(sheet, params);
  VacuumEnergy vacuum(sheet, params.vacuum_pressure_kpa * 1e3, Eigen::Vector3d::Zero());
  AdmissibleStep admissible(sheet);
  std::unique_ptr<CompressionBarrier> barrier;
  if (options.compression_barrier_onset > 0)
    barrier = std::make_unique<CompressionBarrier>(sheet, params.youngs_modulus_pa, options.compression_barrier_onset,
                                                   options.compression_barrier_stiffness);
  std::unique_ptr<ViscousMembraneEnergy> visc_membrane;
  std::unique_ptr<ViscousBendingEnergy> visc_bending;
  const bool viscous = params.viscosity_s > 0;

  const double mold_top = placed.V.col(2).maxCoeff();
  const double spacing = std::sqrt(sheet.rest_sq_len.mean());  // mean lattice edge length
  const double lift = platform_lift_m(params);
  const double raise_time = lift / params.raise_speed_m_per_s;
  res.final_mold_lift_m = lift;
  const Phase phases[] = {
      {"relaxation", params.relaxation_time_s, false, false, options.max_step_relaxation_s},
      {"raise", raise_time, false, false, options.max_raise_step_m / params.raise_speed_m_per_s},
      {"vacuum", params.vacuum_max_time_s, true, true, options.max_step_vacuum_s},
  };
  // Mold lift (m) at time t since the start of the raise phase.
  double raise_t0 = -1;
  auto mold_lift = [&](double t) {
    if (raise_t0 < 0) return 0.0;
    return std::min(lift, std::max(0.0, (t - raise_t0) * params.raise_speed_m_per_s));
  };

  // How far a sheet vertex may look for the mold on its vacuum side (see vacuum_activity).
  const double reach = z_clamp;
  int inactive_free = 0;  // free vertices the vacuum does not pull in the current step
  int held_free = 0;      // free vertices left when the vacuum had nothing more to pull
  int stalled_free = 0;   // free vertices left when gluing stopped (vacuum_stall_time_s)
  int last_free = nv + 1;
  const double stall_time_s = vacuum_stall_time_s(params, options);
  double last_gluing_t = 0;
  auto count_free = [&] {
    int n = 0;
    for (auto s : sheet.state) n += s == VertexState::kFree;
    return n;
  };

  double t = 0;
  bool stopped = false;
  bool last_rejected = false;
  // The relaxation starts at its largest step: the clamped sheet sags from rest towards its
  // equilibrium under gravity, which backward Euler reaches at any step size; growing from 1 ms
  // cost the 10K pyramid 0.5 s and left its formed sheet the same to 1e-6 mm (issue 9, Dec 21).
  double dt_carry = std::numeric_limits<double>::infinity();
  int newton_before_phase = 0;  // the earlier phases' Newton iterations, for FormingStep
  for (const Phase& ph : phases) {
    if (stopped) break;
    PhaseReport rep;
    rep.name = ph.name;
    const auto pw0 = Clock::now();
    const double t_start = t, t_end = t + ph.duration_s;
    if (std::string(ph.name) == "raise") raise_t0 = t;
    const int free_at_phase_start = count_free();
    StepSizeController ctl{std::min(dt_carry, ph.dt_max), 1e-8, ph.dt_max};
    if (ph.vacuum) ctl.dt = std::min(ctl.dt, vacuum_onset_step_s(sheet, vel, params, options, spacing));
    if (ph.stop_when_all_glued && free_at_phase_start == 0) {
      res.termination = "all free vertices glued";
    }
    while (t < t_end - 1e-12 && !stopped) {
      if (ph.stop_when_all_glued && count_free() == 0) break;
      std::vector<char> vacuum_active;
      if (ph.vacuum && stall_time_s > 0) {
        const int nfree = count_free();
        if (nfree < last_free) {
          last_free = nfree;
          last_gluing_t = t;
        }
        // However many are still free: a contact front that has not advanced for 100 chamber
        // crossings will not (a web, a fold, a region the mold cannot reach), and the rest of
        // vacuum_max_time_s would only let them creep (issue 10: a relief ran 168 s this way).
        if (t - last_gluing_t >= stall_time_s) {
          stalled_free = nfree;
          break;
        }
      }
      if (ph.vacuum) {
        vacuum_active = vacuum_activity(sheet, x, contact, mold_lift(t), reach, &inactive_free);
        // Nothing left for the vacuum to pull: every free vertex is on a turned-over patch.
        if (ph.stop_when_all_glued && inactive_free == count_free()) {
          held_free = inactive_free;
          break;
        }
      }
      if (options.max_wall_time_s > 0 && since(wall0) > options.max_wall_time_s) {
        res.termination = "stopped by the wall-time limit (" + fmt_time(options.max_wall_time_s) +
                          ") at t = " + fmt_time(t) + " in the " + ph.name + " phase";
        stopped = true;
        break;
      }
      if (raise_t0 >= 0 && !ph.vacuum) {
        // While the mold is still far below the sheet, steps may cover half the gap; near it,
        // at most max_raise_step_m of travel, so contact spreads at the mesh's resolution.
        double lowest = std::numeric_limits<double>::infinity();
        for (int v = 0; v < nv; ++v)
          if (sheet.state[v] == VertexState::kFree) lowest = std::min(lowest, x[3 * v + 2]);
        const double gap = lowest - mold_lift(t) - mold_top;
        ctl.dt_max = std::max(options.max_raise_step_m, 0.5 * gap) / params.raise_speed_m_per_s;
        // Jump to half the (grown) limit after an accepted step only: after a rejected one the
        // halved step must stand, or a step that cannot converge is retried forever.
        if (!last_rejected) ctl.dt = std::max(ctl.dt, 0.5 * ctl.dt_max);
        ctl.dt = std::min(ctl.dt, ctl.dt_max);
      }
      const double dt = std::min(ctl.dt, t_end - t);
      const double lift0 = mold_lift(t), lift1 = mold_lift(t + dt);
      std::vector<bool> fixed(nv);
      Eigen::VectorXd x_presc = x;
      for (int v = 0; v < nv; ++v) {
        fixed[v] = sheet.state[v] != VertexState::kFree;
        if (sheet.state[v] == VertexState::kGlued)
          x_presc.segment<3>(3 * v) = glued_at[v] + Eigen::Vector3d(0, 0, lift1);
      }
      admissible.reset(x);
      std::vector<const EnergyTerm*> terms{&membrane, &bending, &gravity, &admissible};
      if (barrier) terms.push_back(barrier.get());
      StepResult r;
      Eigen::VectorXd x1;
      try {
        if (viscous) {
          if (!visc_membrane) {
            visc_membrane = std::make_unique<ViscousMembraneEnergy>(sheet, params, dt, x);
            visc_bending = std::make_unique<ViscousBendingEnergy>(sheet, params, dt, x);
          } else {
            visc_membrane->reset(dt, x);
            visc_bending->reset(dt, x);
          }
          terms.push_back(visc_membrane.get());
          terms.push_back(visc_bending.get());
        }
        if (ph.vacuum) {
          vacuum.set_active(std::move(vacuum_active), x);
          terms.push_back(&vacuum);
        }
        // The faces that creep in this step get the effective modulus of the creep law over
        // dt (plasticity.hpp); redone for every retry, since it depends on dt.
        prepare_creep_step(sheet, params, dt);
        r = solver.step(x, vel, x_presc, fixed, dt, terms, &x1);
      } catch (const Error& e) {
        r.converged = false;
        r.failure = e.what();
      }
      rep.newton_iterations += r.newton_iterations;
      last_rejected = !r.converged;
      if (!r.converged) {
        ++res.timings.rejected_steps;
        if (!ctl.rejected()) {
          res.termination = "cannot continue at t = " + fmt_time(t) + " in the " + ph.name +
                            " phase: " + r.failure + " even at a step of " + fmt_time(ctl.dt);
          stopped = true;
        }
        continue;
      }
      // Vacuum onset: the free sheet accelerates at ~6e4 m/s^2; a step that moves a vertex
      // more than one lattice spacing is redone shorter, so contact spreads at the mesh's
      // resolution instead of 94 % of the sheet gluing in one step (issue 9).
      if (ph.vacuum && options.max_vacuum_move_spacings > 0) {
        double moved = 0;
        for (int v = 0; v < nv; ++v)
          if (sheet.state[v] == VertexState::kFree)
            moved = std::max(moved, (x1.segment<3>(3 * v) - x.segment<3>(3 * v)).norm());
        const double bound = options.max_vacuum_move_spacings * spacing;
        if (moved > bound && ctl.dt * 0.5 >= ctl.dt_min) {
          ++res.timings.rejected_steps;
          ++res.timings.bounded_steps;
          ctl.dt = std::max(ctl.dt_min, ctl.dt * std::max(0.1, 0.9 * bound / moved));
          last_rejected = true;
          continue;
        }
      }
      // Contact: each free vertex's motion in the mold's frame, against the offset surfaces;
      // then the step again with the new contacts prescribed, so that the free sheet around
      // them sees the mold (up to kContactPasses solves; a re-solve that fails keeps the last).
      const auto tc = Clock::now();
      const Eigen::VectorXd hv = vertex_thickness(sheet);
      const std::vector<VertexState> state_before = sheet.state;
      std::vector<int> newly_glued;
      std::vector<ContactHit> hits(nv);
      const Eigen::VectorXd x_solved = x1;  // the first solve's end of step, before any gluing
      // A step whose gluing collapses or inverts a face (neighbours glued closer than the
      // admissible-step bound allows) is refused and redone shorter. Gluing at the projection
      // can move a vertex toward its glued neighbours (onto a convex shoulder of the mold, where
      // the closest surface point lies toward them): a face squeezed past the compression
      // barrier's onset by the gluing, which the solve did not see, is refused too (the shorter
      // step stops the vertex nearer the surface). So is a step whose gluing shrinks a face by
      // more than max_glue_squeeze of its solved area: a vertex projected back from deep inside
      // the mold lands sideways, toward its glued neighbours (issue 10's relief: 1.00 -> 1.23 h0
      // in one gluing). settled_only: only the faces with no free corner left, which a re-solve
      // cannot move; *squeeze (when given): the largest fraction by which the gluing shrank a
      // face looked at.
      auto gluing_refused = [&](bool settled_only, double* squeeze) {
        bool refused = false;
        for (int f = 0; f < sheet.num_faces(); ++f) {
          bool touched = false, settled = true;
          for (int k = 0; k < 3; ++k) {
            const int v = sheet.F(f, k);
            touched |= sheet.state[v] == VertexState::kGlued && state_before[v] == VertexState::kFree;
            settled &= sheet.state[v] != VertexState::kFree;
          }
          if (!touched || (settled_only && !settled)) continue;
          const double solved_area = face_area(sheet.F, f, x_solved), area = face_area(sheet.F, f, x1);
          if (squeeze) *squeeze = std::max(*squeeze, 1 - area / solved_area);
          refused |= !admissible.face_admissible(f, x1) ||
                     (barrier && barrier->squeezed(f, x1) && !barrier->squeezed(f, x) && !barrier->squeezed(f, x_solved)) ||
                     (options.max_glue_squeeze > 0 && area < (1 - options.max_glue_squeeze) * solved_area);
        }
        return refused;
      };
      for (int pass = 0;; ++pass) {
        int newly = 0;
        CpuLap query_cpu;
        // The queries in parallel (Embree's are thread-safe), the gluing in vertex order.
        tbb::parallel_for(tbb::blocked_range<int>(0, nv, 64), [&](const tbb::blocked_range<int>& range) {
          for (int v = range.begin(); v != range.end(); ++v) {
            hits[v] = ContactHit{};
            if (sheet.state[v] != VertexState::kFree) continue;
            const Eigen::Vector3d a = x.segment<3>(3 * v) - Eigen::Vector3d(0, 0, lift0);
            const Eigen::Vector3d b = x1.segment<3>(3 * v) - Eigen::Vector3d(0, 0, lift1);
            hits[v] = contact.first_contact(a, b, 0.5 * hv[v], options.glue_at_projection);
          }
        });
        for (int v = 0; v < nv; ++v) {
          const ContactHit& hit = hits[v];
          if (!hit.hit) continue;
          sheet.state[v] = VertexState::kGlued;
          glued_at[v] = hit.point;
          x1.segment<3>(3 * v) = hit.point + Eigen::Vector3d(0, 0, lift1);
          newly_glued.push_back(v);
          ++newly;
        }
        query_cpu.lap(&res.timings.cpu_contact_query_s);
        if (newly == 0 || pass + 1 >= options.contact_passes) break;
        // A face whose corners are all glued now is final: if it is refused, so is the step (when
        // it can still be shortened), and the re-solve is not made (the 2.5K pyramid's first
        // vacuum attempt: 11 Newton iterations).
        if (options.refuse_collapsing_contact && ctl.dt * 0.5 >= ctl.dt_min && gluing_refused(true, nullptr)) break;
        std::vector<bool> fixed2(nv);
        Eigen::VectorXd x_presc2 = x1;
        for (int v = 0; v < nv; ++v) fixed2[v] = sheet.state[v] != VertexState::kFree;
        Eigen::VectorXd x2;
        StepResult r2;
        try {
          r2 = solver.step(x, vel, x_presc2, fixed2, dt, terms, &x2);
        } catch (const Error&) {
          r2.converged = false;
        }
        rep.newton_iterations += r2.newton_iterations;
        ++res.timings.contact_resolves;
        if (!r2.converged) break;
        x1 = x2;
      }
      res.timings.contact_s += since(tc);
      bool collapsed = false;
      double squeeze = 0;  // the largest fraction by which this step's gluing shrank a face
      if (options.refuse_collapsing_contact && !newly_glued.empty()) collapsed = gluing_refused(false, &squeeze);
      if (collapsed && ctl.dt * 0.5 >= ctl.dt_min) {
        sheet.state = state_before;
        ++res.timings.rejected_steps;
        ++res.timings.collapse_refusals;
        // A step refused for its squeeze is redone at the length that squeeze predicts for the
        // target (see below); one refused for a collapse or the barrier's onset, at half.
        if (options.max_glue_squeeze > 0 && squeeze > options.max_glue_squeeze)
          ctl.dt = std::max(ctl.dt_min, ctl.dt * std::clamp(kGlueSqueezeTarget * options.max_glue_squeeze / squeeze, 0.1, 0.5));
        else
          ctl.rejected();
        last_rejected = true;
        continue;
      }
      const auto tu = Clock::now();
      CpuLap update_cpu;
      try {
        update_after_step(sheet, x1, params, dt);
      } catch (const Error& e) {
        res.termination = "cannot continue at t = " + fmt_time(t + dt) + " in the " + ph.name +
                          " phase: " + e.what();
        stopped = true;
      }
      res.timings.update_s += since(tu);
      update_cpu.lap(&res.timings.cpu_update_s);
      vel = (x1 - x) / dt;
      x = x1;
      t += dt;
      ++rep.steps;
      ctl.accepted();
      // The vacuum's next step is sized from this one's gluing squeeze, which grows with how
      // deep the sheet went into the mold within the step, so about in proportion to the step:
      // aimed at kGlueSqueezeTarget of the limit, as an ODE controller aims below its error
      // tolerance. Growing by 1.5 after every step instead ran into the limit every second or
      // third step, each refusal a wasted solve (10K pyramid: 18 refusals in 42 attempts).
      if (ph.vacuum && options.max_glue_squeeze > 0 && squeeze > 0)
        ctl.dt = std::min(ctl.dt, dt * std::max(0.5, kGlueSqueezeTarget * options.max_glue_squeeze / squeeze));
      dt_carry = ctl.dt;
      const int nfree = count_free();
      const FormingStep step{ph.name, t, dt, mold_lift(t), x, sheet.thickness, sheet.state,
                             &res.F, &res.flat_mm, placed.translation, nfree,
                             newton_before_phase + rep.newton_iterations, solver.timings().fresh_hessians};
      // The vacuum ends when every free vertex has glued, long before vacuum_max_time_s (the
      // pyramid: under 1 ms of 5 s), so its progress is the larger of the time and the share
      // glued of the vertices free when it began.
      double fraction = ph.duration_s > 0 ? (t - t_start) / ph.duration_s : 1.0;
      if (ph.stop_when_all_glued && free_at_phase_start > 0)
        fraction = std::max(fraction, 1.0 - static_cast<double>(nfree) / free_at_phase_start);
      report(progress, ph.name, fraction,
             "t = " + fmt_time(t) + ", dt = " + fmt_time(dt) + ", free vertices " + std::to_string(nfree));
      if (options.step_observer) {
        if (options.step_observer(step)) {
          res.termination = "stopped by the caller's step observer at t = " + fmt_time(t) + " in the " + ph.name + " phase";
          stopped = true;
        }
      }
    }
    rep.simulated_time_s = t - t_start;
    rep.wall_time_s = since(pw0);
    newton_before_phase += rep.newton_iterations;
    res.phases.push_back(rep);
  }

  if (!stopped) {
    const int nfree = count_free();
    res.completed = true;
    if (nfree == 0) {
      res.termination = "all free vertices glued";
    } else if (held_free > 0 || stalled_free > 0) {
      res.termination =
          held_free > 0
              ? "all free vertices glued but " + std::to_string(held_free) +
                    " on turned-over patches that the vacuum cannot pull onto the mold"
              : "the contact front stalled: " + std::to_string(stalled_free) + " of " + std::to_string(nv) +
                    " vertices still free, none glued for " + fmt_time(stall_time_s) +
                    " of vacuum (wrinkles, webs or folds held by their glued neighbours)";
      Eigen::Vector3d at = Eigen::Vector3d::Zero();
      for (int v = 0; v < nv; ++v)
        if (sheet.state[v] == VertexState::kFree) {
          at = (x.segment<3>(3 * v) - Eigen::Vector3d(0, 0, mold_lift(t)) - placed.translation) * 1e3;
          break;
        }
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "%d sheet vertices stayed free where the sheet folded over itself (a web at an undercut "
                    "or a deep narrow gap), for example at (%.1f, %.1f, %.1f) mm in the mold's coordinates; "
                    "the sheet there does not follow the mold",
                    held_free + stalled_free, at.x(), at.y(), at.z());
      res.warnings.push_back(buf);
    } else {
      res.termination = "vacuum_max_time_s reached with " + std::to_string(nfree) + " of " + std::to_string(nv) +
                        " vertices still free";
    }
  }
  // Back into the MOLD file's coordinates: undo the lift and the placement.
  const double lift_end = mold_lift(t);
  res.final_mold_lift_m = lift_end;
  Vertices X = unflatten(x);
  X.col(2).array() -= lift_end;
  res.formed = X.rowwise() - placed.translation.transpose();
  res.thickness_m = sheet.thickness;
  res.state = sheet.state;
  const SolverTimings& st = solver.timings();
  res.timings.assembly_s = st.assembly_s;
  res.timings.factorization_s = st.factorization_s;
  res.timings.line_search_s = st.line_search_s;
  res.timings.factorizations = st.factorizations;
  res.timings.symbolic_analyses = st.symbolic_analyses;
  res.timings.analyses_kept = st.analyses_kept;
  res.timings.fresh_hessians = st.fresh_hessians;
  res.timings.shifted_factorizations = st.shifted_factorizations;
  res.timings.cpu_setup_s = st.cpu_setup_s;
  res.timings.cpu_hessian_s = st.cpu_hessian_s;
  res.timings.cpu_gather_s = st.cpu_gather_s;
  res.timings.cpu_pattern_s = st.cpu_pattern_s;
  res.timings.cpu_gradient_s = st.cpu_gradient_s;
  res.timings.cpu_factor_s = st.cpu_factor_s;
  res.timings.cpu_symbolic_s = st.cpu_symbolic_s;
  res.timings.cpu_solve_s = st.cpu_solve_s;
  res.timings.cpu_line_search_s = st.cpu_line_search_s;
  res.timings.cpu_total_s = process_cpu_s() - cpu0;
  return res;
}

}  // namespace tf::sim
