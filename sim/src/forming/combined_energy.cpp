// Elastic + viscous stretching and bending evaluated per element in one pass.
#include "tf/sim/forming/combined_energy.hpp"

#include "tf/sim/error.hpp"

namespace tf::sim {

namespace {
const MembraneEnergy& same_membrane_material(const MembraneEnergy& elastic, const ViscousMembraneEnergy& viscous) {
  if (&elastic.sheet() != &viscous.sheet() || elastic.poisson_ratio() != viscous.poisson_ratio())
    throw Error("combined membrane energy: the elastic and viscous terms are over different sheets or materials");
  return elastic;
}
const BendingEnergy& same_bending_sheet(const BendingEnergy& elastic, const ViscousBendingEnergy& viscous) {
  if (&elastic.sheet() != &viscous.sheet())
    throw Error("combined bending energy: the elastic and viscous terms are over different sheets");
  return elastic;
}
}  // namespace

CombinedMembraneEnergy::CombinedMembraneEnergy(const MembraneEnergy& elastic, const ViscousMembraneEnergy& viscous)
    : elastic_(same_membrane_material(elastic, viscous)),
      springs_{with_quadratic_forms(elastic.springs(), elastic.poisson_ratio()),
               with_quadratic_forms(viscous.springs(), elastic.poisson_ratio())} {}

double CombinedMembraneEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                        bool project) const {
  return evaluate_membrane_faces(elastic_.sheet().F, springs_, elastic_.poisson_ratio(), x, grad, hess, project,
                                 fixed_vertices());
}

CombinedBendingEnergy::CombinedBendingEnergy(const BendingEnergy& elastic, const ViscousBendingEnergy& viscous)
    : elastic_(same_bending_sheet(elastic, viscous)), springs_{elastic.springs(), viscous.springs()} {}

double CombinedBendingEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                       bool project) const {
  return evaluate_bending_hinges(elastic_.sheet().hinges, springs_, x, grad, hess, project, elastic_.psd(),
                                 fixed_vertices());
}

std::vector<const EnergyTerm*> combine_elastic_and_viscous_terms(const std::vector<const EnergyTerm*>& terms,
                                                                 std::vector<std::unique_ptr<EnergyTerm>>* storage) {
  std::vector<const EnergyTerm*> out;
  std::vector<bool> used(terms.size(), false);
  for (size_t i = 0; i < terms.size(); ++i) {
    if (used[i]) continue;
    const EnergyTerm* combined = nullptr;
    if (const auto* m = dynamic_cast<const MembraneEnergy*>(terms[i])) {
      for (size_t j = i + 1; j < terms.size() && !combined; ++j) {
        const auto* v = dynamic_cast<const ViscousMembraneEnergy*>(terms[j]);
        if (used[j] || !v || &v->sheet() != &m->sheet() || v->poisson_ratio() != m->poisson_ratio()) continue;
        storage->push_back(std::make_unique<CombinedMembraneEnergy>(*m, *v));
        combined = storage->back().get();
        used[j] = true;
      }
    } else if (const auto* b = dynamic_cast<const BendingEnergy*>(terms[i])) {
      for (size_t j = i + 1; j < terms.size() && !combined; ++j) {
        const auto* v = dynamic_cast<const ViscousBendingEnergy*>(terms[j]);
        if (used[j] || !v || &v->sheet() != &b->sheet()) continue;
        storage->push_back(std::make_unique<CombinedBendingEnergy>(*b, *v));
        combined = storage->back().get();
        used[j] = true;
      }
    }
    out.push_back(combined ? combined : terms[i]);
  }
  return out;
}

}  // namespace tf::sim
