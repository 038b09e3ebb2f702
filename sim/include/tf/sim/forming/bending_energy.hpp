#pragma once
// Bending: the discrete-shell hinge energy (Grinspun et al. 2003) as written in the paper:
//   E_b = sum_e  Y h_e^3 / (12 (1 - nu^2)) * 3 lbar_e^2 / A_s * (theta_e - thetabar_e)^2,
// h_e the mean thickness of the hinge's two faces, A_s their summed rest area, lbar_e the rest
// length of the hinge edge (the mean of the two faces' rest lengths of that edge: plasticity
// gives each face its own rest shape), theta_e the signed dihedral angle of dihedral_angle.hpp,
// thetabar_e = Sheet::rest_angle.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "tf/sim/forming/dihedral_angle.hpp"
#include "tf/sim/forming/energy.hpp"
#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

// k_e of E = k_e (theta - thetabar)^2.
inline double hinge_stiffness(double youngs_modulus_pa, double nu, double mean_thickness_m,
                              double rest_edge_sq_len, double summed_rest_area) {
  const double h = mean_thickness_m;
  return youngs_modulus_pa * h * h * h / (12.0 * (1.0 - nu * nu)) * 3.0 * rest_edge_sq_len / summed_rest_area;
}

// One hinge (x0 x1 edge, x2 left, x3 right): k (theta - rest)^2 with gradient / Hessian.
double bending_hinge_energy(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                            const Eigen::Vector3d& x3, double rest_angle, double stiffness, Vec12* grad,
                            Mat12* hess);

// How a hinge's Hessian block is made positive semi-definite when project_psd is set. The
// block of sum_p k_p (theta - rest_p)^2 is 2 K g g^T + 2 a H_theta (K = sum k_p, a = sum k_p
// (theta - rest_p), g and H_theta the angle's gradient and Hessian).
enum class HingePsd {
  // The exact block with its negative eigenvalues clamped to zero (the nearest PSD matrix);
  // one 8x8 eigen-decomposition per hinge away from its rest angles (psd_projection.hpp). A
  // hinge whose curvature part is negligible, 2 |a| |H_theta|_F <= kNegligibleHingeCurvature
  // 2 K |g|^2 (the Gauss-Newton part's one eigenvalue), takes the Gauss-Newton block instead:
  // it differs from the clamped block by at most twice that fraction of its eigenvalue in the
  // Frobenius norm (the clamp is the PSD matrix nearest the exact block, so no farther from it
  // than the Gauss-Newton block is), and needs no eigen-decomposition.
  kEigenClamp,
  // The Gauss-Newton block 2 K g g^T: PSD by construction, no eigen-decomposition and no
  // H_theta (6x cheaper assembly, docs/PERFORMANCE.md). It drops 2 a H_theta, small because the
  // rest angles follow the current ones (a is K times the angle change within one step), and
  // equals the exact Hessian wherever theta = rest. NOT the default: on the pyramid at 2.5K
  // triangles its formed sheet differs from the eigen-clamped one by 0.08 mm on average (max
  // 0.7 mm) even at a 1e-8 m Newton tolerance, and by 0.22 mm at the default 1 um, where the
  // eigen-clamped and the previous solver agree to 1 um. Newton's slower (linear) convergence
  // and a different path through the non-convex forming problem change the result.
  kGaussNewton,
};
inline constexpr HingePsd kDefaultHingePsd = HingePsd::kEigenClamp;
// About 98 % of the 10K pyramid's hinge blocks pass this test (the first 500,000 of its fresh
// Hessians', counted in a scratch build; the sheet is flat or bent at its rest angles almost
// everywhere): fresh Hessians' CPU time 0.62 -> 0.27 s at 2.5K
// triangles, 2.85 -> 1.40 s at 10K, the same Newton iterations; the formed sheet the same to
// 3e-6 mm at 2.5K; at 10K to 0.003 mm at the 99th percentile and 0.11 mm at one vertex (a glue
// point that moved within the 1 um tolerance, amplified by sticky contact; docs/PERFORMANCE.md).
inline constexpr double kNegligibleHingeCurvature = 1e-2;

// The corner of face f holding vertex v (0..2), or -1: locates a hinge edge in
// Sheet::rest_sq_len (the hinge edge of f0 is the one opposite v2, of f1 the one opposite v3).
int corner_of(const Faces& F, int f, int v);

// Per-hinge stiffness from the sheet's current rest shape and thickness.
Eigen::VectorXd hinge_stiffnesses(const Sheet& sheet, double youngs_modulus_pa, double nu);

// One family of hinge springs k_e (theta_e - rest_e)^2 over a sheet's hinges (the elastic
// term has one, the viscous term another with the previous step's angles as rest).
struct HingeSprings {
  const Eigen::VectorXd* rest_angle;  // per hinge (radians); must outlive the evaluation
  Eigen::VectorXd stiffness;          // per hinge (J)
};

// Sum over the springs, evaluated in one pass over the hinges: theta, its gradient and (for
// kEigenClamp or an unprojected Hessian) its Hessian are computed once per hinge, and the summed
// block is projected once. Parallel over hinges (TBB); triplets are appended 144 per hinge in
// hinge order. fixed: skip the hinges whose four vertices are all fixed.
double evaluate_bending_hinges(const std::vector<Hinge>& hinges, std::span<const HingeSprings> springs,
                               const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess, bool project_psd,
                               HingePsd psd = kDefaultHingePsd, const std::vector<bool>* fixed = nullptr);

class BendingEnergy final : public EnergyTerm {
 public:
  // Keeps a reference to the sheet (rest angles, rest shape and thickness read at every
  // evaluation).
  BendingEnergy(const Sheet& sheet, const Params& params, HingePsd psd = kDefaultHingePsd);
  std::string_view name() const override { return "bending"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // The springs as of now (rest angles by reference, stiffness from the current rest shape).
  HingeSprings springs() const;
  const Sheet& sheet() const { return sheet_; }
  HingePsd psd() const { return psd_; }

 private:
  const Sheet& sheet_;
  double youngs_modulus_pa_;
  double poisson_ratio_;
  HingePsd psd_;
};

}  // namespace tf::sim
