#include "tf/sim/forming/compression_barrier.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "element_loop.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/psd_projection.hpp"
#include "tf/sim/forming/sheet_mesh.hpp"

namespace tf::sim {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

}  // namespace

BarrierValue compression_barrier_profile(double s) {
  if (s >= 1) return {0, 0, 0};
  if (!(s > 0)) return {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::infinity()};
  const double d = s - 1, l = std::log(s);
  return {-d * d * l, -2 * d * l - d * d / s, -2 * l - 4 * d / s + d * d / (s * s)};
}

CompressionBarrier::CompressionBarrier(const Sheet& sheet, double youngs_modulus_pa, double onset_thickening,
                                       double stiffness)
    : sheet_(sheet), scale_(youngs_modulus_pa * stiffness) {
  if (!(stiffness > 0) || !std::isfinite(stiffness))
    throw Error("compression barrier: the stiffness must be a positive number, got " + std::to_string(stiffness));
  if (!(onset_thickening > 1) || !std::isfinite(onset_thickening))
    throw Error("compression barrier: the onset thickening must be a number above 1, got " +
                std::to_string(onset_thickening));
  onset_area_.resize(sheet.num_faces());
  for (int f = 0; f < sheet.num_faces(); ++f) {
    const Eigen::Vector3d a = sheet.X_flat.row(sheet.F(f, 0)), b = sheet.X_flat.row(sheet.F(f, 1)),
                          c = sheet.X_flat.row(sheet.F(f, 2));
    onset_area_[f] = 0.5 * (b - a).cross(c - a).norm() / onset_thickening;
  }
}

bool CompressionBarrier::squeezed(int f, const Eigen::VectorXd& x) const {
  return face_area(sheet_.F, f, x) < onset_area_[f];
}

double CompressionBarrier::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets* hess,
                                    bool project) const {
  const Faces& F = sheet_.F;
  auto vertices = [&](int f) { return std::array<int, 3>{F(f, 0), F(f, 1), F(f, 2)}; };
  // A face thinner than the onset (s >= 1) has b = b' = 0 (the kernel's zeros below): it is
  // left out of the loop, so only faces the barrier acts on write Hessian blocks (issue 9: the
  // zero blocks of every face cost 5 % of the 10K pyramid's CPU time and 15 % of its memory).
  // NaN positions give s = NaN, which is not left out (the kernel returns +infinity for them).
  auto inactive = [&](int f) { return face_area(F, f, x) / onset_area_[f] >= 1; };
  auto kernel = [&](int f, Eigen::Matrix<double, 9, 1>* g, Eigen::Matrix<double, 9, 9>* H) -> double {
    const Eigen::Vector3d p[3] = {x.segment<3>(3 * F(f, 0)), x.segment<3>(3 * F(f, 1)), x.segment<3>(3 * F(f, 2))};
    // n = (p1 - p0) x (p2 - p0), A = |n| / 2 (face_area's formula); dn/dp_i = -skew(p_{i+1} - p_{i-1}).
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    const double nn = n.norm();
    const double A0 = onset_area_[f];
    const BarrierValue bv = compression_barrier_profile(0.5 * nn / A0);
    const double scale = scale_ * sheet_.volume[f];
    if (g) g->setZero();
    if (H) H->setZero();
    if (bv.b == 0 && bv.db == 0) return 0;
    // A collapsed face: the potential is +infinity, so the line search backtracks from it (the
    // gradient stays zero rather than NaN, which would poison the sum over the faces).
    if (!std::isfinite(bv.b) || !(nn > 0)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d u = n / nn;
    Eigen::Matrix<double, 3, 9> D;
    for (int i = 0; i < 3; ++i) D.block<3, 3>(0, 3 * i) = -skew(p[(i + 1) % 3] - p[(i + 2) % 3]);
    const Eigen::Matrix<double, 9, 1> dA = 0.5 * D.transpose() * u;  // gradient of the area
    if (g) *g = scale * bv.db / A0 * dA;
    if (H) {
      // Hessian of A: (1/2) [D^T (I - u u^T) D / |n| + the bilinear part of n contracted with u].
      Eigen::Matrix<double, 9, 9> d2A = D.transpose() * (Eigen::Matrix3d::Identity() - u * u.transpose()) * D / nn;
      const Eigen::Matrix3d S = skew(u);
      for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3;
        d2A.block<3, 3>(3 * i, 3 * j) -= S;
        d2A.block<3, 3>(3 * j, 3 * i) += S;
      }
      d2A *= 0.5;
      *H = scale * (bv.d2b / (A0 * A0) * dA * dA.transpose() + bv.db / A0 * d2A);
      if (project) project_psd_translation_invariant<9>(*H);
    }
    return scale * bv.b;
  };
  return detail::assemble_elements<9>(sheet_.num_faces(), vertices, kernel, grad, hess, fixed_vertices(), inactive);
}

}  // namespace tf::sim
