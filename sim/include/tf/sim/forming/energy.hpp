#pragma once
// One interface for every term of the incremental potential (stretching, bending, their
// viscous counterparts, gravity, vacuum, inertia): value, exact gradient and Hessian, each
// element's Hessian block optionally projected to positive semi-definite so that Newton
// steps descend. Each term is a small class in its own file with its own finite-difference
// tests (tests/sim/test_energy_*.cpp).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string_view>
#include <vector>

namespace tf::sim {

using Triplets = std::vector<Eigen::Triplet<double>>;

class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  virtual std::string_view name() const = 0;
  // Returns the energy (J) at x (stacked positions, metres, size 3n). Adds the gradient to
  // *grad (size 3n) when grad is non-null and appends the Hessian's triplets to *hess when
  // hess is non-null, each element block clamped to PSD when project_psd is set.
  virtual double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                          bool project_psd) const = 0;
};

}  // namespace tf::sim
