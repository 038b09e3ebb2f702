#pragma once
// Viscosity as a dissipative potential between consecutive steps (paper §3.2):
//   E_visc(x) = (o / dt) E(x; x_k),
// the elastic energy (stretching or bending) with the previous step's configuration x_k as
// the reference: rest squared lengths, rest areas and rest angles are those of x_k, the
// thickness is the sheet's current one. Its stiffness grows as 1/dt. Construct one per step
// (or call reset) with that step's dt and x_k.
#include <Eigen/Core>

#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

class ViscousMembraneEnergy final : public EnergyTerm {
 public:
  // Throws tf::sim::Error when dt <= 0 or x_prev has the wrong size or a degenerate face.
  ViscousMembraneEnergy(const Sheet& sheet, const Params& params, double dt, const Eigen::VectorXd& x_prev);
  void reset(double dt, const Eigen::VectorXd& x_prev);
  std::string_view name() const override { return "viscous membrane"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // The springs as of now (previous step's shape by reference, moduli from the thickness).
  FaceSprings springs() const;
  const Sheet& sheet() const { return sheet_; }
  double poisson_ratio() const { return poisson_ratio_; }

 private:
  const Sheet& sheet_;
  double youngs_modulus_pa_;
  double poisson_ratio_;
  double viscosity_s_;
  double dt_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, 3> ref_sq_len_;  // per face, from x_prev
};

class ViscousBendingEnergy final : public EnergyTerm {
 public:
  ViscousBendingEnergy(const Sheet& sheet, const Params& params, double dt, const Eigen::VectorXd& x_prev,
                       HingePsd psd = kDefaultHingePsd);
  void reset(double dt, const Eigen::VectorXd& x_prev);
  std::string_view name() const override { return "viscous bending"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // The springs as of now (previous step's angles by reference).
  HingeSprings springs() const;
  const Sheet& sheet() const { return sheet_; }
  HingePsd psd() const { return psd_; }

 private:
  const Sheet& sheet_;
  double youngs_modulus_pa_;
  double poisson_ratio_;
  double viscosity_s_;
  HingePsd psd_;
  double dt_ = 0;
  Eigen::VectorXd ref_angle_;        // per hinge, theta(x_prev)
  Eigen::VectorXd ref_edge_sq_len_;  // per hinge, |x1 - x0|^2 at x_prev
  Eigen::VectorXd ref_summed_area_;  // per hinge, A(f0) + A(f1) at x_prev
};

}  // namespace tf::sim
