// Additive plasticity with exactly integrated creep, the plastic rest pose, rest angles and
// incompressible thickness (paper §3.2).
#include "tf/sim/forming/plasticity.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "tf/sim/forming/dihedral_angle.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"

namespace tf::sim {
namespace {

void flat_corners(const Sheet& sheet, int f, Vec2 q[3]) {
  for (int c = 0; c < 3; ++c) q[c] = sheet.X_flat.row(sheet.F(f, c)).head<2>().transpose();
}

Vec3 flat_sq_len(const Vec2 q[3]) {
  return {(q[2] - q[1]).squaredNorm(), (q[0] - q[2]).squaredNorm(), (q[1] - q[0]).squaredNorm()};
}

Mat3 flat_T(const Sheet& sheet, int f, Vec2 q[3]) {
  flat_corners(sheet, f, q);
  try {
    return strain_matrix_T(q[0], q[1], q[2]);
  } catch (const Error& e) {
    throw Error("sheet face " + std::to_string(f) + ": flat triangle is degenerate (" + e.what() + ")");
  }
}

Vec3 current_sq_len(const Sheet& sheet, const Eigen::VectorXd& x, int f) {
  return squared_edge_lengths(x.segment<3>(3 * sheet.F(f, 0)), x.segment<3>(3 * sheet.F(f, 1)),
                              x.segment<3>(3 * sheet.F(f, 2)));
}

// body(i) for i in [0, n) in parallel (each element's update is independent); when some throw,
// the error of the lowest i is rethrown, so the message is the same on any number of threads.
template <class Body>
void for_each_element(int n, const Body& body) {
  std::mutex m;
  int first = std::numeric_limits<int>::max();
  std::string what;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      try {
        body(i);
      } catch (const Error& e) {
        const std::lock_guard<std::mutex> lock(m);
        if (i < first) {
          first = i;
          what = e.what();
        }
        return;  // a range stops at its first error, the lowest of the range
      }
    }
  });
  if (first != std::numeric_limits<int>::max()) throw Error(what);
}

void check_positions(const Sheet& sheet, const Eigen::VectorXd& x, const char* what) {
  if (x.size() != 3 * sheet.num_vertices())
    throw Error(std::string(what) + ": " + std::to_string(x.size()) + " coordinates for a sheet of " +
                std::to_string(sheet.num_vertices()) + " vertices");
}

}  // namespace

double creep_factor(double creep_per_s, double dt) { return -std::expm1(-creep_per_s * dt); }

Eigen::Vector3d total_strain(const Sheet& sheet, const Eigen::VectorXd& x, int f) {
  Vec2 q[3];
  const Mat3 T = flat_T(sheet, f, q);
  return T * (current_sq_len(sheet, x, f) - flat_sq_len(q));
}

namespace {

// Squared rest lengths of face f for a reference strain eps_ref (flat frame); throws naming the
// face when they are not a strict triangle (I + 2 eps_ref not positive definite).
Vec3 rest_for_strain(const Sheet& sheet, int f, const Vec3& eps_ref) {
  Vec2 q[3];
  const Mat3 T = flat_T(sheet, f, q);
  const Vec3 rest = flat_sq_len(q) + sq_length_change_for_strain(T, eps_ref);
  Vec2 r0, r1, r2;
  if (!triangle_from_sq_lengths(rest, r0, r1, r2)) {
    std::ostringstream msg;
    msg << "sheet face " << f << ": the plastic rest shape is not a triangle (squared rest lengths " << rest[0]
        << ", " << rest[1] << ", " << rest[2] << " m^2 from plastic strain (" << eps_ref[0] << ", " << eps_ref[1]
        << ", " << eps_ref[2] << ")); the plastic flow of one step collapsed the face: use a smaller time step "
        << "or check creep_per_s and yield_strain";
    throw Error(msg.str());
  }
  return rest;
}

void ensure_plastic_state(Sheet& sheet) {
  if (sheet.plastic_strain.rows() != sheet.num_faces()) sheet.plastic_strain.setZero(sheet.num_faces(), 3);
  if (sheet.step_start_strain.rows() != sheet.num_faces()) sheet.step_start_strain.setZero(sheet.num_faces(), 3);
}

// The overstress y = eps^e - kappa eps^p = eps - (1 + kappa) eps^p: the elastic strain less the
// back strain of the kinematic hardening, what drives the creep (d eps^p/dt = c y).
Vec3 overstress(const Vec3& eps, const Vec3& ep, double kappa) { return eps - (1 + kappa) * ep; }

// The yield test's measure: the total strain (the paper's text) or, read on the elastic strain,
// the overstress, whose yield surface ||y||_F = c_yield is centred on the back strain kappa eps^p
// and moves with it (without hardening y = eps^e, Mueller and Gross's test). Not ||eps^e||_F: with
// hardening a fixed surface would keep the stress at the yield stress until the back strain
// exceeds it, and would let a partly unloaded face flow back while still in tension
// (docs/simulation.md, Plasticity).
double yield_measure(const Params& params, const Vec3& eps, const Vec3& ep) {
  return strain_frobenius_norm(params.yield_on_elastic_strain != 0 ? overstress(eps, ep, params.plastic_hardening_ratio)
                                                                   : eps);
}

// Whether face f creeps during the coming step: the yield test on the state at the step's start.
bool creeps_in_step(const Sheet& sheet, const Params& params, int f) {
  if (!(params.creep_per_s > 0)) return false;
  return yield_measure(params, sheet.step_start_strain.row(f).transpose(), sheet.plastic_strain.row(f).transpose()) >
         params.yield_strain;
}

}  // namespace

CreepStep creep_step(double creep_per_s, double dt, double hardening) {
  CreepStep cs;
  cs.hardening = hardening;
  const double rate = creep_per_s * (1 + hardening);  // the overstress y decays at c (1 + kappa)
  const double cdt = rate * dt;
  cs.decay = std::exp(-cdt);
  cs.modulus_factor = cdt > 1e-8 ? creep_factor(rate, dt) / cdt : 1.0 - 0.5 * cdt;
  cs.solve_modulus_factor = (hardening + cs.modulus_factor) / (1 + hardening);
  return cs;
}

void rebuild_rest_pose(Sheet& sheet) {
  if (sheet.plastic_strain.rows() != sheet.num_faces()) sheet.plastic_strain.setZero(sheet.num_faces(), 3);
  sheet.rest_sq_len.resize(sheet.num_faces(), 3);
  for_each_element(sheet.num_faces(), [&](int f) {
    sheet.rest_sq_len.row(f) = rest_for_strain(sheet, f, sheet.plastic_strain.row(f).transpose()).transpose();
  });
  sheet.modulus_factor.resize(0);
}

int prepare_creep_step(Sheet& sheet, const Params& params, double dt) {
  if (!(dt > 0.0)) throw Error("plasticity: time step must be > 0 s, got " + std::to_string(dt));
  ensure_plastic_state(sheet);
  const int nf = sheet.num_faces();
  const CreepStep cs = creep_step(params.creep_per_s, dt, params.plastic_hardening_ratio);
  const double kappa = cs.hardening;
  // The reference strain (b eps_k - a y_k) / (kappa + b), y_k = eps_k - (1 + kappa) eps^p_k, is
  // ((b - a) eps_k + a (1 + kappa) eps^p_k) / (kappa + b): weights b - a >= 0 on eps_k, a (1 + kappa)
  // on eps^p_k and kappa (1 - a) / (kappa + b) >= 0 on the flat sheet (strain 0), summing to 1. All
  // three are triangles (I + 2 eps positive definite, a convex condition), so it is one.
  std::vector<char> creeps(nf, 0);
  sheet.modulus_factor.setOnes(nf);
  if (sheet.rest_sq_len.rows() != nf) sheet.rest_sq_len.resize(nf, 3);
  for_each_element(nf, [&](int f) {
    const Vec3 ep = sheet.plastic_strain.row(f).transpose();
    Vec3 ref = ep;
    if (creeps_in_step(sheet, params, f)) {
      const Vec3 eps_k = sheet.step_start_strain.row(f).transpose();
      const Vec3 y_k = eps_k - (1 + kappa) * ep;
      ref = (cs.modulus_factor * eps_k - cs.decay * y_k) / (kappa + cs.modulus_factor);
      sheet.modulus_factor[f] = cs.solve_modulus_factor;
      creeps[f] = 1;
    }
    sheet.rest_sq_len.row(f) = rest_for_strain(sheet, f, ref).transpose();
  });
  const int creeping = static_cast<int>(std::count(creeps.begin(), creeps.end(), 1));
  if (creeping == 0) sheet.modulus_factor.resize(0);
  return creeping;
}

PlasticityReport update_plastic_strain(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt) {
  if (!(dt > 0.0)) throw Error("plasticity: time step must be > 0 s, got " + std::to_string(dt));
  check_positions(sheet, x, "plasticity");
  ensure_plastic_state(sheet);
  const CreepStep cs = creep_step(params.creep_per_s, dt, params.plastic_hardening_ratio);
  const double kappa = cs.hardening;
  const bool elastic_reading = params.yield_on_elastic_strain != 0;
  const double cy = params.yield_strain;
  const int nf = sheet.num_faces();
  // Per face, then reduced in face order: ||eps||, ||eps^e|| and whether it flowed.
  Eigen::VectorXd strain_norm(nf), elastic_norm(nf);
  std::vector<char> flowed(nf, 0);
  for_each_element(nf, [&](int f) {
    const Vec3 eps = total_strain(sheet, x, f);
    const Vec3 ep = sheet.plastic_strain.row(f).transpose();
    const Vec3 ee = eps - ep;  // the elastic strain had nothing crept during the step
    const Vec3 y = overstress(eps, ep, kappa);  // likewise the overstress (y = ee without hardening)
    strain_norm[f] = strain_frobenius_norm(eps);
    elastic_norm[f] = strain_frobenius_norm(ee);
    bool flow = false;
    Vec3 y_new = y;
    if (creeps_in_step(sheet, params, f)) {
      // Creeping since the step's start: the Maxwell law integrated exactly along a strain that
      // changes at a constant rate over the step, as prepare_creep_step's effective modulus does.
      // With hardening the overstress y follows the same law at the rate c (1 + kappa), and
      // eps^e = (kappa eps + y) / (1 + kappa).
      const Vec3 eps_k = sheet.step_start_strain.row(f).transpose();
      y_new = cs.decay * overstress(eps_k, ep, kappa) + cs.modulus_factor * (eps - eps_k);
      flow = !elastic_reading || strain_frobenius_norm(y) > cy;  // elastic reading: unloaded inside the surface
    } else if (cs.decay < 1.0 && yield_measure(params, eps, ep) > cy) {
      // Yields during this step: the strain held at its end value (creep from the next step on
      // inside the solve).
      y_new = cs.decay * y;
      flow = true;
    }
    if (flow && elastic_reading) {
      // The elastic reading stops the flow at the (moved) yield surface ||y||_F = c_yield.
      const double n = strain_frobenius_norm(y_new);
      if (n < cy) y_new = cy * (n > 0 ? Vec3(y_new / n) : Vec3(y / strain_frobenius_norm(y)));
    }
    if (flow) {
      const Vec3 ee_new = (kappa * eps + y_new) / (1 + kappa);
      sheet.plastic_strain.row(f) = (eps - ee_new).transpose();
      flowed[f] = 1;
    }
    sheet.step_start_strain.row(f) = eps.transpose();
  });
  PlasticityReport report;
  if (nf > 0) {
    report.max_strain_norm = std::max(report.max_strain_norm, strain_norm.maxCoeff());
    report.max_elastic_strain_norm = std::max(report.max_elastic_strain_norm, elastic_norm.maxCoeff());
  }
  report.yielded_faces = static_cast<int>(std::count(flowed.begin(), flowed.end(), 1));
  rebuild_rest_pose(sheet);
  return report;
}

void update_rest_angles(Sheet& sheet, const Eigen::VectorXd& x) {
  check_positions(sheet, x, "rest angles");
  const int nh = static_cast<int>(sheet.hinges.size());
  sheet.rest_angle.resize(nh);
  for_each_element(nh, [&](int e) {
    const Hinge& h = sheet.hinges[e];
    sheet.rest_angle[e] = dihedral_angle(x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                                         x.segment<3>(3 * h.v3));
  });
}

void update_thickness(Sheet& sheet, const Eigen::VectorXd& x) {
  check_positions(sheet, x, "thickness");
  sheet.thickness.resize(sheet.num_faces());
  for_each_element(sheet.num_faces(), [&](int f) {
    const double area = face_area(sheet.F, f, x);
    if (!(area > 0.0))
      throw Error("sheet face " + std::to_string(f) + " has collapsed to zero area; its thickness V / A is "
                  "undefined (the step that produced it should have been rejected)");
    sheet.thickness[f] = sheet.volume[f] / area;
  });
}

PlasticityReport update_after_step(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt) {
  PlasticityReport report = update_plastic_strain(sheet, x, params, dt);
  update_rest_angles(sheet, x);
  update_thickness(sheet, x);
  return report;
}

}  // namespace tf::sim
