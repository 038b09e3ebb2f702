#pragma once
// Stretching: St. Venant-Kirchhoff in plane stress on every face (paper §3.2, E_s),
//   W_f = 1/2 Abar Y h / (1 - nu^2) ((1 - nu) tr(eps^2) + nu tr(eps)^2),
// eps the Green strain of Eq. (1) relative to the face's rest shape (Sheet::rest_sq_len),
// Abar the rest area, h = Sheet::thickness. Because eps is linear in the squared-length
// changes s_k = l_k^2 - lbar_k^2 and tr(eps), tr(eps^2) are frame invariants, W_f = s^T Q s
// with a 3x3 Q that depends on the rest lengths only: gradient 2 J^T Q s, Hessian
// 2 J^T Q J + 2 sum_k (Q s)_k d^2 s_k (J = ds/dx), exact and cheap.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "tf/sim/forming/energy.hpp"
#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

// The quadratic form Q of one face: W = s^T Q s. `modulus` is Y h / (1 - nu^2) (times the
// viscous factor o/dt for the viscous term). Throws nothing: a degenerate rest triangle gives
// a non-finite Q (rest shapes are checked where they are made, see plasticity.hpp).
Eigen::Matrix3d membrane_quadratic_form(const Eigen::Vector3d& rest_sq_len, double modulus, double nu);

// One face at corners x0 x1 x2: returns W, sets *grad (9) and *hess (9x9) when non-null.
double membrane_face_energy(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                            const Eigen::Vector3d& rest_sq_len, const Eigen::Matrix3d& Q, Vec9* grad,
                            Mat9* hess);

// One family of face springs s_p^T Q_p s_p over a sheet's faces (the elastic term has one, the
// viscous term another with the previous step's shape as rest).
struct FaceSprings {
  const Eigen::Matrix<double, Eigen::Dynamic, 3>* rest_sq_len;  // per face; must outlive the evaluation
  Eigen::VectorXd modulus;  // per face, Y h / (1 - nu^2) times any factor (N/m)
  // Per face, membrane_quadratic_form of its rest lengths and modulus, made once for many
  // evaluations (with_quadratic_forms); empty: made at every evaluation.
  std::vector<Eigen::Matrix3d> quadratic_form;
};

// The springs with every face's quadratic form made (in parallel): for a caller that evaluates
// them many times while their rest lengths and moduli stay the same (one solver step).
FaceSprings with_quadratic_forms(FaceSprings springs, double nu);

// The elastic stretching term. Keeps references to the sheet (rest shape and thickness are
// read at every evaluation, so plasticity and thickness updates are seen) and copies Y, nu.
class MembraneEnergy final : public EnergyTerm {
 public:
  MembraneEnergy(const Sheet& sheet, const Params& params);
  std::string_view name() const override { return "membrane"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // The springs as of now (rest shape by reference, moduli from the current thickness).
  FaceSprings springs() const;
  const Sheet& sheet() const { return sheet_; }
  double poisson_ratio() const { return poisson_ratio_; }

 private:
  const Sheet& sheet_;
  double youngs_modulus_pa_;
  double poisson_ratio_;
};

// Shared by MembraneEnergy, ViscousMembraneEnergy and their combination: the sum over the
// springs of membrane_face_energy, in one pass over the faces. The springs of a face share the
// edge vectors, so the summed Hessian is 2 J^T (sum Q_p) J + 2 sum_k q_k d^2 s_k with
// q = sum_p Q_p s_p, and the summed block is projected once (only when some q_k < 0).
// Parallel over faces (TBB); triplets are appended 81 per face in face order. fixed: skip the
// faces whose corners are all fixed (EnergyTerm::set_fixed_vertices).
double evaluate_membrane_faces(const Faces& F, std::span<const FaceSprings> springs, double nu,
                               const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess, bool project_psd,
                               const std::vector<bool>* fixed = nullptr);

}  // namespace tf::sim
