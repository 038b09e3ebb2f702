// theta = atan2(y, c) with y = -|a| [a, b, d], c = (a.d)(a.b) - |a|^2 (b.d), differentiated by
// hand in the nine edge coordinates (a, b, d) and mapped to the four vertices.
#include "tf/sim/forming/dihedral_angle.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace tf::sim {
namespace {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using V9 = Eigen::Matrix<double, 9, 1>;
using M9 = Eigen::Matrix<double, 9, 9>;

M3 skew(const V3& v) {
  M3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;  // skew(v) w = v x w
}

}  // namespace

double dihedral_angle(const V3& x0, const V3& x1, const V3& x2, const V3& x3) {
  const V3 a = x1 - x0, b = x2 - x0, d = x3 - x1;
  const double c = a.dot(d) * a.dot(b) - a.squaredNorm() * b.dot(d);
  const double y = -a.norm() * a.dot(b.cross(d));
  return std::atan2(y, c);
}

double dihedral_angle(const V3& x0, const V3& x1, const V3& x2, const V3& x3, Vec12* grad, Mat12* hess) {
  const V3 a = x1 - x0, b = x2 - x0, d = x3 - x1;
  const double ab = a.dot(b), ad = a.dot(d), bd = b.dot(d), aa = a.squaredNorm();
  const double r = std::sqrt(aa);
  const double tau = a.dot(b.cross(d));
  const double c = ad * ab - aa * bd;
  const double y = -r * tau;
  const double theta = std::atan2(y, c);
  if (!grad && !hess) return theta;

  // First derivatives in (a, b, d).
  V9 gc, gtau, gr = V9::Zero();
  gc << d * ab + b * ad - 2.0 * a * bd, a * ad - aa * d, a * ab - aa * b;
  gtau << b.cross(d), d.cross(a), a.cross(b);
  gr.head<3>() = a / r;
  const V9 gy = -(tau * gr + r * gtau);
  const double R = c * c + y * y;
  const V9 g9 = (c * gy - y * gc) / R;

  // Map (a, b, d) -> (x0, x1, x2, x3): a = x1 - x0, b = x2 - x0, d = x3 - x1.
  auto to12 = [](const V9& v) {
    Vec12 out;
    out.segment<3>(0) = -v.segment<3>(0) - v.segment<3>(3);
    out.segment<3>(3) = v.segment<3>(0) - v.segment<3>(6);
    out.segment<3>(6) = v.segment<3>(3);
    out.segment<3>(9) = v.segment<3>(6);
    return out;
  };
  if (grad) *grad = to12(g9);
  if (!hess) return theta;

  // Second derivatives of c, tau, r in (a, b, d); blocks (row, column).
  const M3 I = M3::Identity();
  M9 Hc = M9::Zero(), Htau = M9::Zero(), Hr = M9::Zero();
  Hc.block<3, 3>(0, 0) = d * b.transpose() + b * d.transpose() - 2.0 * bd * I;
  Hc.block<3, 3>(0, 3) = d * a.transpose() + ad * I - 2.0 * a * d.transpose();
  Hc.block<3, 3>(0, 6) = ab * I + b * a.transpose() - 2.0 * a * b.transpose();
  Hc.block<3, 3>(3, 6) = a * a.transpose() - aa * I;
  Hc.block<3, 3>(3, 0) = Hc.block<3, 3>(0, 3).transpose();
  Hc.block<3, 3>(6, 0) = Hc.block<3, 3>(0, 6).transpose();
  Hc.block<3, 3>(6, 3) = Hc.block<3, 3>(3, 6).transpose();
  Htau.block<3, 3>(0, 3) = -skew(d);
  Htau.block<3, 3>(0, 6) = skew(b);
  Htau.block<3, 3>(3, 6) = -skew(a);
  Htau.block<3, 3>(3, 0) = Htau.block<3, 3>(0, 3).transpose();
  Htau.block<3, 3>(6, 0) = Htau.block<3, 3>(0, 6).transpose();
  Htau.block<3, 3>(6, 3) = Htau.block<3, 3>(3, 6).transpose();
  const V3 ahat = a / r;
  Hr.block<3, 3>(0, 0) = (I - ahat * ahat.transpose()) / r;
  const M9 Hy = -(gr * gtau.transpose() + gtau * gr.transpose() + tau * Hr + r * Htau);

  // d/dx of (c gy - y gc) / R.
  M9 H9 = (c * Hy - y * Hc + gy * gc.transpose() - gc * gy.transpose()) / R -
          g9 * (2.0 * c * gc + 2.0 * y * gy).transpose() / R;
  H9 = 0.5 * (H9 + H9.transpose()).eval();

  // H12 = S^T H9 S with S the constant 9x12 map above: apply it to columns, then rows.
  Eigen::Matrix<double, 12, 9> HS;  // S^T H9
  for (int j = 0; j < 9; ++j) HS.col(j) = to12(H9.col(j));
  for (int i = 0; i < 12; ++i) hess->row(i) = to12(HS.row(i).transpose()).transpose();
  return theta;
}

}  // namespace tf::sim
