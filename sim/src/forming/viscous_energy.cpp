// (o / dt) times the stretching and bending energies with the previous step as reference.
#include "tf/sim/forming/viscous_energy.hpp"

#include <Eigen/Geometry>
#include <string>
#include <utility>

#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"

namespace tf::sim {
namespace {

void check_reference(const Sheet& sheet, double dt, const Eigen::VectorXd& x_prev, const char* what) {
  if (!(dt > 0.0)) throw Error(std::string(what) + ": time step must be > 0 s, got " + std::to_string(dt));
  if (x_prev.size() != 3 * sheet.num_vertices())
    throw Error(std::string(what) + ": previous positions have " + std::to_string(x_prev.size()) +
                " coordinates, the sheet needs " + std::to_string(3 * sheet.num_vertices()));
}

Vec3 face_sq_len(const Faces& F, const Eigen::VectorXd& x, int f) {
  return squared_edge_lengths(x.segment<3>(3 * F(f, 0)), x.segment<3>(3 * F(f, 1)), x.segment<3>(3 * F(f, 2)));
}

}  // namespace

ViscousMembraneEnergy::ViscousMembraneEnergy(const Sheet& sheet, const Params& params, double dt,
                                             const Eigen::VectorXd& x_prev)
    : sheet_(sheet),
      youngs_modulus_pa_(params.youngs_modulus_pa),
      poisson_ratio_(params.poisson_ratio),
      viscosity_s_(params.viscosity_s) {
  reset(dt, x_prev);
}

void ViscousMembraneEnergy::reset(double dt, const Eigen::VectorXd& x_prev) {
  check_reference(sheet_, dt, x_prev, "viscous membrane energy");
  dt_ = dt;
  ref_sq_len_.resize(sheet_.num_faces(), 3);
  for (int f = 0; f < sheet_.num_faces(); ++f) {
    const Vec3 l2 = face_sq_len(sheet_.F, x_prev, f);
    if (!(sixteen_area_sq_from_sq_lengths(l2) > 1e-24 * l2.sum() * l2.sum()))
      throw Error("viscous membrane energy: face " + std::to_string(f) +
                  " is degenerate in the previous step's configuration; the step before went wrong");
    ref_sq_len_.row(f) = l2.transpose();
  }
}

FaceSprings ViscousMembraneEnergy::springs() const {
  return {&ref_sq_len_,
          sheet_.thickness * (viscosity_s_ / dt_ * youngs_modulus_pa_ / (1.0 - poisson_ratio_ * poisson_ratio_)),
          {}};
}

double ViscousMembraneEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                       bool project) const {
  const FaceSprings s[1] = {springs()};
  return evaluate_membrane_faces(sheet_.F, s, poisson_ratio_, x, grad, hess, project, fixed_vertices());
}

ViscousBendingEnergy::ViscousBendingEnergy(const Sheet& sheet, const Params& params, double dt,
                                           const Eigen::VectorXd& x_prev, HingePsd psd)
    : sheet_(sheet),
      youngs_modulus_pa_(params.youngs_modulus_pa),
      poisson_ratio_(params.poisson_ratio),
      viscosity_s_(params.viscosity_s),
      psd_(psd) {
  reset(dt, x_prev);
}

void ViscousBendingEnergy::reset(double dt, const Eigen::VectorXd& x_prev) {
  check_reference(sheet_, dt, x_prev, "viscous bending energy");
  dt_ = dt;
  const int nh = static_cast<int>(sheet_.hinges.size());
  ref_angle_.resize(nh);
  ref_edge_sq_len_.resize(nh);
  ref_summed_area_.resize(nh);
  for (int e = 0; e < nh; ++e) {
    const Hinge& h = sheet_.hinges[e];
    const Vec3 x0 = x_prev.segment<3>(3 * h.v0), x1 = x_prev.segment<3>(3 * h.v1);
    ref_angle_[e] = dihedral_angle(x0, x1, x_prev.segment<3>(3 * h.v2), x_prev.segment<3>(3 * h.v3));
    ref_edge_sq_len_[e] = (x1 - x0).squaredNorm();
    ref_summed_area_[e] = 0.25 * (std::sqrt(sixteen_area_sq_from_sq_lengths(face_sq_len(sheet_.F, x_prev, h.f0))) +
                                  std::sqrt(sixteen_area_sq_from_sq_lengths(face_sq_len(sheet_.F, x_prev, h.f1))));
    if (!(ref_summed_area_[e] > 0.0))
      throw Error("viscous bending energy: hinge " + std::to_string(e) +
                  " has zero area in the previous step's configuration");
  }
}

HingeSprings ViscousBendingEnergy::springs() const {
  const int nh = static_cast<int>(sheet_.hinges.size());
  Eigen::VectorXd k(nh);
  for (int e = 0; e < nh; ++e) {
    const Hinge& h = sheet_.hinges[e];
    k[e] = viscosity_s_ / dt_ *
           hinge_stiffness(youngs_modulus_pa_, poisson_ratio_, 0.5 * (sheet_.thickness[h.f0] + sheet_.thickness[h.f1]),
                           ref_edge_sq_len_[e], ref_summed_area_[e]);
  }
  return {&ref_angle_, std::move(k)};
}

double ViscousBendingEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                      bool project) const {
  const HingeSprings s[1] = {springs()};
  return evaluate_bending_hinges(sheet_.hinges, s, x, grad, hess, project, psd_, fixed_vertices());
}

}  // namespace tf::sim
