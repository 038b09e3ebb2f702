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

  // The caller holds the coordinates of the vertices marked here fixed (size: vertices; null:
  // none). A per-element term then skips every element whose vertices are all fixed: its
  // energy is a constant of the solve and its gradient and Hessian fall on fixed coordinates
  // only, so a solve over the free coordinates is the same, at the cost of the elements that
  // can still move (the vacuum phase ends with a few dozen free vertices of thousands). The
  // value returned then omits those constants. The solver sets it for one step and clears it.
  // False when the triplets evaluate() writes (their number and indices, in order) depend only
  // on the sheet's connectivity and the fixed vertices, true when they depend on x too (a term
  // that leaves out the elements whose Hessian block is zero there, the compression barrier).
  // The solver reuses its matrix pattern and gather lists while the triplets' structure stays
  // the same; for such a term it compares every triplet's indices, not a sample.
  virtual bool hessian_elements_depend_on_x() const { return false; }

  void set_fixed_vertices(const std::vector<bool>* fixed) const { fixed_ = fixed; }
  const std::vector<bool>* fixed_vertices() const { return fixed_; }

 private:
  mutable const std::vector<bool>* fixed_ = nullptr;
};

}  // namespace tf::sim
