#pragma once
// Plasticity, plastic rest pose, bending rest angles and thickness (paper §3.2), applied once
// after every accepted step, in this order by update_after_step.
//
// Per face, strains are Green strains relative to the FLAT configuration, in the flat
// triangle's frame (the x, y axes of Sheet::X_flat), stored as e = (e11, e12, e22):
//   eps   = T s,    s = l^2(x) - l^2(X_flat)             (total strain, Eq. (1))
//   eps^e = eps - eps^p                                  (additive split)
//   if ||eps||_F > c_yield:  eps^p += (1 - exp(-c_creep dt)) eps^e
// ||.||_F is the Frobenius norm of the 2x2 tensor (params.cpp says so for yield_strain). The
// factor is the exact solution over one step of the creep law d eps^p/dt = c_creep eps^e with
// the total strain held: eps^e decays as exp(-c_creep t). It equals the paper's dt c_creep for
// small steps and never exceeds 1, so it caps the update without capping the step.
// Rest pose: s^p = T^-1 eps^p, rest_sq_len = l^2(X_flat) + s^p, which must be a triangle.
#include <Eigen/Core>

#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

// 1 - exp(-c dt), computed without cancellation for small c dt.
double creep_factor(double creep_per_s, double dt);

// Total Green strain of face f at positions x relative to the flat configuration.
Eigen::Vector3d total_strain(const Sheet& sheet, const Eigen::VectorXd& x, int f);

struct PlasticityReport {
  int yielded_faces = 0;          // faces whose plastic strain changed
  double max_strain_norm = 0;     // max over faces of ||eps||_F
  double max_elastic_strain_norm = 0;  // max over faces of ||eps^e||_F before the update
};

// Updates Sheet::plastic_strain and rebuilds Sheet::rest_sq_len. Throws tf::sim::Error when
// dt <= 0, x has the wrong size, or a rest triangle would be degenerate (naming the face).
PlasticityReport update_plastic_strain(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt);

// rest_sq_len from X_flat and plastic_strain (throws Error naming the first degenerate face).
void rebuild_rest_pose(Sheet& sheet);

// rest_angle = current dihedral angles at x (bending plasticity follows the shape).
void update_rest_angles(Sheet& sheet, const Eigen::VectorXd& x);

// thickness = volume / current area per face (throws Error naming a face of zero area).
void update_thickness(Sheet& sheet, const Eigen::VectorXd& x);

// All three, in order: plastic strain and rest pose, rest angles, thickness.
PlasticityReport update_after_step(Sheet& sheet, const Eigen::VectorXd& x, const Params& params, double dt);

}  // namespace tf::sim
