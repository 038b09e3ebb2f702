// St. Venant-Kirchhoff stretching as a quadratic form in the squared-length changes.
#include "tf/sim/forming/membrane_energy.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "forming/element_loop.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/forming/psd_projection.hpp"

namespace tf::sim {
namespace {
constexpr int kEdgeFrom[3] = {1, 2, 0};  // edge k runs from corner kEdgeFrom[k] to kEdgeTo[k]
constexpr int kEdgeTo[3] = {2, 0, 1};
}  // namespace

Eigen::Matrix3d membrane_quadratic_form(const Eigen::Vector3d& rest_sq_len, double modulus, double nu) {
  // eps = c sum_k s_k M_k, M_k = t_i t_j^T + t_j t_i^T, c = -1 / (16 A^2) (green_strain.hpp):
  // tr M_k = 2 G_ij, tr(M_k M_m) = 2 (G_ip G_jq + G_iq G_jp), G the Gram matrix of the t's.
  const Mat3 G = edge_normal_gram(rest_sq_len);
  const double sixteen_area_sq = sixteen_area_sq_from_sq_lengths(rest_sq_len);
  const double area = 0.25 * std::sqrt(sixteen_area_sq);
  const double c2 = 1.0 / (sixteen_area_sq * sixteen_area_sq);
  Vec3 tr;
  Mat3 trsq;
  for (int k = 0; k < 3; ++k) {
    const int i = kEdgeFrom[k], j = kEdgeTo[k];
    tr[k] = 2.0 * G(i, j);
    for (int m = 0; m < 3; ++m) {
      const int p = kEdgeFrom[m], q = kEdgeTo[m];
      trsq(k, m) = 2.0 * (G(i, p) * G(j, q) + G(i, q) * G(j, p));
    }
  }
  return (0.5 * area * modulus * c2) * ((1.0 - nu) * trsq + nu * tr * tr.transpose());
}

namespace {
// Gradient and Hessian of sum_p s_p^T Q_p s_p given the edge vectors u_k (x_to - x_from),
// q = sum_p Q_p s_p and Qsum = sum_p Q_p (the springs differ only in their rest lengths, which
// are constants, so J = ds/dx and d^2 s_k are shared).
void membrane_derivatives(const Vec3 u[3], const Vec3& q, const Mat3& Qsum, Vec9* grad, Mat9* hess) {
  // J = ds/dx (3 x 9): ds_k/dx_to = 2 u_k, ds_k/dx_from = -2 u_k.
  Eigen::Matrix<double, 3, 9> J = Eigen::Matrix<double, 3, 9>::Zero();
  for (int k = 0; k < 3; ++k) {
    J.block<1, 3>(k, 3 * kEdgeTo[k]) = 2.0 * u[k].transpose();
    J.block<1, 3>(k, 3 * kEdgeFrom[k]) = -2.0 * u[k].transpose();
  }
  if (grad) *grad = 2.0 * J.transpose() * q;
  if (hess) {
    hess->noalias() = 2.0 * J.transpose() * Qsum * J;
    // + 2 q_k d^2 s_k, d^2 s_k = 2 [I -I; -I I] on the edge's two corners.
    for (int k = 0; k < 3; ++k) {
      const double w = 4.0 * q[k];
      const int a = 3 * kEdgeFrom[k], b = 3 * kEdgeTo[k];
      for (int d = 0; d < 3; ++d) {
        (*hess)(a + d, a + d) += w;
        (*hess)(b + d, b + d) += w;
        (*hess)(a + d, b + d) -= w;
        (*hess)(b + d, a + d) -= w;
      }
    }
  }
}
}  // namespace

double membrane_face_energy(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                            const Eigen::Vector3d& rest_sq_len, const Eigen::Matrix3d& Q, Vec9* grad,
                            Mat9* hess) {
  const Vec3* x[3] = {&x0, &x1, &x2};
  Vec3 u[3];  // edge vectors x_to - x_from
  Vec3 s;
  for (int k = 0; k < 3; ++k) {
    u[k] = *x[kEdgeTo[k]] - *x[kEdgeFrom[k]];
    s[k] = u[k].squaredNorm() - rest_sq_len[k];
  }
  const Vec3 q = Q * s;
  const double energy = s.dot(q);
  if (grad || hess) membrane_derivatives(u, q, Q, grad, hess);
  return energy;
}

double evaluate_membrane_faces(const Faces& F, std::span<const FaceSprings> springs, double nu,
                               const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess, bool project,
                               const std::vector<bool>* fixed) {
  const int nf = static_cast<int>(F.rows());
  if (x.size() % 3 != 0) throw Error("membrane energy: positions are not 3 coordinates per vertex");
  for (const FaceSprings& sp : springs)
    if (!sp.rest_sq_len || sp.rest_sq_len->rows() != nf || sp.modulus.size() != nf ||
        (!sp.quadratic_form.empty() && static_cast<int>(sp.quadratic_form.size()) != nf))
      throw Error("membrane energy: rest lengths and thickness do not match the sheet's " + std::to_string(nf) +
                  " faces");
  if (grad && grad->size() != x.size()) throw Error("membrane energy: gradient size differs from positions");
  auto vertices = [&](int f) { return std::array<int, 3>{F(f, 0), F(f, 1), F(f, 2)}; };
  auto kernel = [&](int f, Vec9* g, Mat9* H) {
    Vec3 u[3];  // edge vectors x_to - x_from
    Vec3 l2;
    for (int k = 0; k < 3; ++k) {
      u[k] = x.segment<3>(3 * F(f, kEdgeTo[k])) - x.segment<3>(3 * F(f, kEdgeFrom[k]));
      l2[k] = u[k].squaredNorm();
    }
    double energy = 0;
    Vec3 q = Vec3::Zero();
    Mat3 Qsum = Mat3::Zero();
    for (const FaceSprings& sp : springs) {
      const Vec3 rest = sp.rest_sq_len->row(f).transpose();
      const Mat3 Q = sp.quadratic_form.empty() ? membrane_quadratic_form(rest, sp.modulus[f], nu) : sp.quadratic_form[f];
      const Vec3 s = l2 - rest;
      const Vec3 qp = Q * s;
      energy += s.dot(qp);
      q += qp;
      Qsum += Q;
    }
    if (g || H) membrane_derivatives(u, q, Qsum, g, H);
    // Each Q_p is PSD for -1 < nu <= 1/2, so J^T Qsum J is; the block can only be indefinite
    // when some summed edge force q_k is compressive. Skip the eigen-decomposition otherwise.
    if (H && project && q.minCoeff() < 0.0) project_psd_translation_invariant<9>(*H);
    return energy;
  };
  return detail::assemble_elements<9>(nf, vertices, kernel, grad, hess, fixed);
}

FaceSprings with_quadratic_forms(FaceSprings springs, double nu) {
  const int nf = static_cast<int>(springs.modulus.size());
  if (!springs.rest_sq_len || springs.rest_sq_len->rows() != nf)
    throw Error("membrane energy: rest lengths and moduli of different face counts");
  springs.quadratic_form.resize(static_cast<size_t>(nf));
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 256), [&](const tbb::blocked_range<int>& r) {
    for (int f = r.begin(); f != r.end(); ++f)
      springs.quadratic_form[f] = membrane_quadratic_form(springs.rest_sq_len->row(f).transpose(), springs.modulus[f], nu);
  });
  return springs;
}

MembraneEnergy::MembraneEnergy(const Sheet& sheet, const Params& params)
    : sheet_(sheet), youngs_modulus_pa_(params.youngs_modulus_pa), poisson_ratio_(params.poisson_ratio) {}

FaceSprings MembraneEnergy::springs() const {
  FaceSprings s{&sheet_.rest_sq_len, sheet_.thickness * (youngs_modulus_pa_ / (1.0 - poisson_ratio_ * poisson_ratio_)), {}};
  // Faces that creep during the step carry the effective modulus of the exactly integrated
  // creep law (prepare_creep_step in plasticity.hpp).
  if (sheet_.modulus_factor.size() == s.modulus.size()) s.modulus.array() *= sheet_.modulus_factor.array();
  return s;
}

double MembraneEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                bool project) const {
  const FaceSprings s[1] = {springs()};
  return evaluate_membrane_faces(sheet_.F, s, poisson_ratio_, x, grad, hess, project, fixed_vertices());
}

}  // namespace tf::sim
