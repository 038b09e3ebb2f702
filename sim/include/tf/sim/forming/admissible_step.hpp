#pragma once
// A constraint the line search enforces, written as a term of the incremental potential: 0
// while every sheet triangle with a free corner keeps its orientation and at least
// `min_area_ratio` of its area at the start of the step, +infinity otherwise. The St.
// Venant-Kirchhoff membrane stiffens under stretching but softens under compression and
// lets a triangle collapse or invert at a finite energy; a collapsed triangle then gets an
// unbounded thickness from h = V / A and stiffness to match, and the next steps fail. With
// this term a Newton iterate that collapses a triangle is backtracked (the line search sees a
// non-finite potential), and a step that cannot avoid it is rejected and retried shorter.
// No gradient, no Hessian: it never changes a step that stays admissible.
#include <Eigen/Core>
#include <vector>

#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

class AdmissibleStep final : public EnergyTerm {
 public:
  explicit AdmissibleStep(const Sheet& sheet, double min_area_ratio = 0.05);
  // The start of the step: the area vectors the end of the step is compared with.
  void reset(const Eigen::VectorXd& x_start);
  std::string_view name() const override { return "admissible step"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // Whether face f is admissible at x (for tests and messages).
  bool face_admissible(int f, const Eigen::VectorXd& x) const;

 private:
  const Sheet& sheet_;
  double min_area_ratio_;
  std::vector<Eigen::Vector3d> start_area_vector_;  // per face, 2 A n at the step's start
};

}  // namespace tf::sim
