#pragma once
// A barrier against the membrane's collapse under in-plane compression (issue 9, the crushed
// faces). The St. Venant-Kirchhoff membrane's compressive force per unit length,
// Y h lambda (lambda^2 - 1) / 2 in uniaxial compression, peaks at lambda = 1/sqrt(3) and falls
// to zero at lambda = 0, so a pull larger than that peak squeezes a face flat at a finite
// energy; creep then relaxes whatever stress is left. On the duck the vacuum pulled a free
// vertex around a convex shoulder of the mold onto its two glued neighbours and the face
// between them reached 4.8 h0 (docs/simulation.md). A real sheet cannot do that: it buckles
// into wrinkles below the mesh's scale and thickens, and its volume, fixed, makes both cost
// more the further it goes. This term stands for that resistance, per face:
//
//   E_f = k Y V_f b(s),  s = A(x) / A_onset,  A_onset = A_flat / onset_thickening,
//   b(s) = -(s - 1)^2 ln s for s < 1, 0 otherwise,
//
// V_f = h0 A_flat the face's volume, A its current area: zero while the face is thinner than
// onset_thickening x h0, C2 at the onset, growing without bound as the face collapses
// (b(s) -> infinity as s -> 0), convex in s (the log barrier of Li et al., IPC, 2020). The
// Hessian's A-curvature part is indefinite; each face's block is projected to PSD on request.
// Faces thinner than the onset contribute nothing and are left out of the evaluation (their
// Hessian blocks, all zero, are not written).
#include <Eigen/Core>
#include <vector>

#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim {

class CompressionBarrier final : public EnergyTerm {
 public:
  // onset_thickening > 1: the thickness h / h0 at which the barrier starts to act;
  // stiffness k > 0: its scale in units of the membrane's, Y V_f.
  CompressionBarrier(const Sheet& sheet, double youngs_modulus_pa, double onset_thickening, double stiffness);
  std::string_view name() const override { return "compression barrier"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                  bool project_psd) const override;
  // Only faces past the onset write Hessian blocks (the others' are zero): which faces those
  // are depends on x.
  bool hessian_elements_depend_on_x() const override { return true; }
  // Whether face f is thicker than the onset at x (its area below A_onset): the barrier acts.
  bool squeezed(int f, const Eigen::VectorXd& x) const;

 private:
  const Sheet& sheet_;
  double scale_;  // k Y
  Eigen::VectorXd onset_area_;  // per face, A_flat / onset_thickening
};

// b(s) and its first two derivatives (exposed for the tests).
struct BarrierValue {
  double b, db, d2b;
};
BarrierValue compression_barrier_profile(double s);

}  // namespace tf::sim
