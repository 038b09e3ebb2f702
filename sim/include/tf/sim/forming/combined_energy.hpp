#pragma once
// The elastic and the viscous term of the same elements evaluated as one term: stretching
// (MembraneEnergy + ViscousMembraneEnergy, per face) and bending (BendingEnergy +
// ViscousBendingEnergy, per hinge). Value and gradient equal the two terms' sum (to round-off);
// the per-element geometry (edge vectors, the dihedral angle and its derivatives) is computed
// once instead of twice, and each element's summed Hessian block is made PSD once, so an element
// writes one block of triplets instead of two.
//
// Projection of the sum, not the sum of projections: the projection of a symmetric block is the
// nearest PSD matrix to it, so the projected sum is at least as close to the true Hessian as
// the sum of the projected parts (which is PSD, hence a candidate), and it is PSD itself, so
// the assembled Newton matrix (PSD blocks + the positive mass diagonal / dt^2) stays positive
// definite and every Newton direction descends. A block is left unprojected wherever the
// summed block is already PSD (e.g. an edge stretched by the elastic term and compressed by the
// viscous one, or the other way round), where the separate projections would have changed it.
#include <memory>
#include <vector>

#include "tf/sim/forming/bending_energy.hpp"
#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/membrane_energy.hpp"
#include "tf/sim/forming/viscous_energy.hpp"

namespace tf::sim {

// Both take the terms' springs when made (rest lengths and angles by reference; moduli, hinge
// stiffnesses and each face's quadratic form as values): the solver makes them for one step
// (combine_elastic_and_viscous_terms), in which the sheet does not change and they are
// evaluated some ten times; made anew for every evaluation, the stiffnesses and quadratic forms
// were about 6 % of a 2.5K pyramid's CPU time (docs/PERFORMANCE.md). A caller that changes the
// sheet's rest shape, thickness or creep factors makes them again.
class CombinedMembraneEnergy final : public EnergyTerm {
 public:
  // Both terms must be over the same sheet with the same Poisson ratio (tf::sim::Error
  // otherwise).
  CombinedMembraneEnergy(const MembraneEnergy& elastic, const ViscousMembraneEnergy& viscous);
  std::string_view name() const override { return "membrane + viscous membrane"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;

 private:
  const MembraneEnergy& elastic_;
  FaceSprings springs_[2];  // the elastic and the viscous term's
};

class CombinedBendingEnergy final : public EnergyTerm {
 public:
  // Both terms must be over the same sheet (tf::sim::Error otherwise); the elastic term's
  // HingePsd is used.
  CombinedBendingEnergy(const BendingEnergy& elastic, const ViscousBendingEnergy& viscous);
  std::string_view name() const override { return "bending + viscous bending"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;

 private:
  const BendingEnergy& elastic_;
  HingeSprings springs_[2];  // the elastic and the viscous term's
};

// The terms with each elastic term and a viscous term of the same kind over the same sheet
// replaced by their combination (at the elastic term's place; the viscous one is dropped);
// every other term is kept, in order. The combined terms are owned by *storage, which must
// outlive the returned pointers.
std::vector<const EnergyTerm*> combine_elastic_and_viscous_terms(const std::vector<const EnergyTerm*>& terms,
                                                                 std::vector<std::unique_ptr<EnergyTerm>>* storage);

}  // namespace tf::sim
