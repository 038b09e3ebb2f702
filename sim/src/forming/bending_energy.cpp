// Discrete-shell hinge energy over the sheet's interior edges.
#include "tf/sim/forming/bending_energy.hpp"

#include <cmath>
#include <string>

#include "forming/element_loop.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/psd_projection.hpp"

namespace tf::sim {

double bending_hinge_energy(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                            const Eigen::Vector3d& x3, double rest_angle, double k, Vec12* grad, Mat12* hess) {
  Vec12 g;
  const double theta = dihedral_angle(x0, x1, x2, x3, (grad || hess) ? &g : nullptr, hess);
  const double delta = theta - rest_angle;
  if (grad) *grad = (2.0 * k * delta) * g;
  if (hess) *hess = (2.0 * k) * (g * g.transpose() + delta * *hess);
  return k * delta * delta;
}

int corner_of(const Faces& F, int f, int v) {
  for (int c = 0; c < 3; ++c)
    if (F(f, c) == v) return c;
  return -1;
}

Eigen::VectorXd hinge_stiffnesses(const Sheet& sheet, double youngs_modulus_pa, double nu) {
  const int nh = static_cast<int>(sheet.hinges.size());
  Eigen::VectorXd k(nh);
  for (int e = 0; e < nh; ++e) {
    const Hinge& h = sheet.hinges[e];
    const int c0 = corner_of(sheet.F, h.f0, h.v2), c1 = corner_of(sheet.F, h.f1, h.v3);
    if (c0 < 0 || c1 < 0)
      throw Error("bending energy: hinge " + std::to_string(e) + " names a vertex its faces do not have");
    const Vec3 r0 = sheet.rest_sq_len.row(h.f0).transpose(), r1 = sheet.rest_sq_len.row(h.f1).transpose();
    const double area = 0.25 * (std::sqrt(sixteen_area_sq_from_sq_lengths(r0)) +
                                std::sqrt(sixteen_area_sq_from_sq_lengths(r1)));
    const double edge_sq = 0.5 * (r0[c0] + r1[c1]);
    const double mean_h = 0.5 * (sheet.thickness[h.f0] + sheet.thickness[h.f1]);
    k[e] = hinge_stiffness(youngs_modulus_pa, nu, mean_h, edge_sq, area);
  }
  return k;
}

double evaluate_bending_hinges(const std::vector<Hinge>& hinges, std::span<const HingeSprings> springs,
                               const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess, bool project,
                               HingePsd psd, const std::vector<bool>* fixed) {
  const int nh = static_cast<int>(hinges.size());
  for (const HingeSprings& s : springs)
    if (!s.rest_angle || s.rest_angle->size() != nh || s.stiffness.size() != nh)
      throw Error("bending energy: " + std::to_string(s.rest_angle ? s.rest_angle->size() : 0) +
                  " rest angles and " + std::to_string(s.stiffness.size()) + " stiffnesses for " +
                  std::to_string(nh) + " hinges");
  if (grad && grad->size() != x.size()) throw Error("bending energy: gradient size differs from positions");
  const bool gauss_newton = project && psd == HingePsd::kGaussNewton;
  auto vertices = [&](int e) {
    const Hinge& h = hinges[e];
    return std::array<int, 4>{h.v0, h.v1, h.v2, h.v3};
  };
  auto kernel = [&](int e, Vec12* g, Mat12* H) {
    const Hinge& h = hinges[e];
    Vec12 dtheta;
    const bool need_angle_hessian = H && !gauss_newton;
    const double theta =
        dihedral_angle(x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                       x.segment<3>(3 * h.v3), (g || H) ? &dtheta : nullptr, need_angle_hessian ? H : nullptr);
    // E = sum k_p delta_p^2: dE = 2 a dtheta, d2E = 2 K dtheta dtheta^T + 2 a H_theta.
    double energy = 0, a = 0, K = 0;
    for (const HingeSprings& s : springs) {
      const double k = s.stiffness[e], delta = theta - (*s.rest_angle)[e];
      energy += k * delta * delta;
      a += k * delta;
      K += k;
    }
    if (g) *g = (2.0 * a) * dtheta;
    if (H) {
      // Gauss-Newton by choice, or where the curvature part is negligible (kEigenClamp's note).
      if (gauss_newton ||
          (project && std::abs(a) * H->norm() <= kNegligibleHingeCurvature * K * dtheta.squaredNorm())) {
        H->noalias() = (2.0 * K) * dtheta * dtheta.transpose();
      } else {
        *H = (2.0 * K) * dtheta * dtheta.transpose() + (2.0 * a) * *H;
        // With a = 0 the block is 2K g g^T, PSD already; otherwise clamp.
        if (project && a != 0.0)
          project_psd_hinge(*H, x.segment<3>(3 * h.v0), x.segment<3>(3 * h.v1), x.segment<3>(3 * h.v2),
                            x.segment<3>(3 * h.v3));
      }
    }
    return energy;
  };
  return detail::assemble_elements<12>(nh, vertices, kernel, grad, hess, fixed);
}

BendingEnergy::BendingEnergy(const Sheet& sheet, const Params& params, HingePsd psd)
    : sheet_(sheet),
      youngs_modulus_pa_(params.youngs_modulus_pa),
      poisson_ratio_(params.poisson_ratio),
      psd_(psd) {}

HingeSprings BendingEnergy::springs() const {
  return {&sheet_.rest_angle, hinge_stiffnesses(sheet_, youngs_modulus_pa_, poisson_ratio_)};
}

double BendingEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                               bool project) const {
  const HingeSprings s[1] = {springs()};
  return evaluate_bending_hinges(sheet_.hinges, s, x, grad, hess, project, psd_, fixed_vertices());
}

}  // namespace tf::sim
