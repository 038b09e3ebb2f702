#pragma once
// Shared by the energy tests: a small sheet built here (independent of the production mesher),
// random states, rigid motions, and central-difference checks of an EnergyTerm's gradient
// and Hessian.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cmath>
#include <map>
#include <random>
#include <utility>

#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/green_strain.hpp"
#include "tf/sim/params.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim::test {

// The paper's sheet material (Y, nu, viscosity), spelled out so the energy tests do not move
// when the defaults of Params do.
inline Params paper_material() {
  Params p;
  p.youngs_modulus_pa = 2.75e6;
  p.poisson_ratio = 0.35;
  p.viscosity_s = 2.5e-5;
  return p;
}

// An nx x ny grid of squares of side `cell` (metres), each split along alternating diagonals,
// faces CCW seen from +z, in the plane z = 0; thickness h0; border vertices clamped.
inline Sheet grid_sheet(int nx, int ny, double cell, double h0) {
  Sheet s;
  const int n = (nx + 1) * (ny + 1);
  s.X_flat.resize(n, 3);
  s.state.assign(n, VertexState::kFree);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const int v = j * (nx + 1) + i;
      s.X_flat.row(v) << (i - 0.5 * nx) * cell, (j - 0.5 * ny) * cell, 0.0;
      if (i == 0 || j == 0 || i == nx || j == ny) s.state[v] = VertexState::kClamped;
    }
  s.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        s.F.row(f++) << a, b, d;
        s.F.row(f++) << a, d, c;
      } else {
        s.F.row(f++) << a, b, c;
        s.F.row(f++) << b, d, c;
      }
    }
  const int nf = f;
  s.rest_sq_len.resize(nf, 3);
  s.volume.resize(nf);
  s.thickness.setConstant(nf, h0);
  s.plastic_strain.setZero(nf, 3);
  for (int k = 0; k < nf; ++k) {
    const Vec3 x0 = s.X_flat.row(s.F(k, 0)), x1 = s.X_flat.row(s.F(k, 1)), x2 = s.X_flat.row(s.F(k, 2));
    s.rest_sq_len.row(k) = squared_edge_lengths(x0, x1, x2).transpose();
    s.volume[k] = h0 * 0.5 * (x1 - x0).cross(x2 - x0).norm();
  }
  // Hinges: each interior edge (u, v) seen as u->v in face fa and v->u in face fb.
  std::map<std::pair<int, int>, std::pair<int, int>> directed;  // (from, to) -> (face, opposite vertex)
  for (int k = 0; k < nf; ++k)
    for (int c = 0; c < 3; ++c) directed[{s.F(k, c), s.F(k, (c + 1) % 3)}] = {k, s.F(k, (c + 2) % 3)};
  for (const auto& [edge, fo] : directed) {
    if (edge.first > edge.second) continue;
    auto other = directed.find({edge.second, edge.first});
    if (other == directed.end()) continue;
    s.hinges.push_back(Hinge{edge.first, edge.second, fo.second, other->second.second, fo.first, other->second.first});
  }
  s.rest_angle.setZero(static_cast<Eigen::Index>(s.hinges.size()));
  return s;
}

inline Eigen::VectorXd perturbed(const Sheet& s, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  Eigen::VectorXd x = flatten(s.X_flat);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += u(rng);
  return x;
}

// R x + t applied to every vertex.
inline Eigen::VectorXd rigidly_moved(const Eigen::VectorXd& x, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::VectorXd y(x.size());
  for (Eigen::Index i = 0; i < x.size() / 3; ++i) y.segment<3>(3 * i) = R * x.segment<3>(3 * i) + t;
  return y;
}

inline Eigen::Matrix3d some_rotation(double angle, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

inline Eigen::MatrixXd dense_hessian(const EnergyTerm& term, const Eigen::VectorXd& x, bool project) {
  Triplets t;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  term.evaluate(x, &g, &t, project);
  Eigen::SparseMatrix<double> H(x.size(), x.size());
  H.setFromTriplets(t.begin(), t.end());
  return Eigen::MatrixXd(H);
}

inline Eigen::VectorXd gradient(const EnergyTerm& term, const Eigen::VectorXd& x) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  term.evaluate(x, &g, nullptr, false);
  return g;
}

// Central differences of the energy (gradient) and of the gradient (Hessian), step h (metres).
// Returns the relative errors ||fd - exact|| / ||exact||.
struct FdErrors {
  double gradient;
  double hessian;
};
inline FdErrors finite_difference_errors(const EnergyTerm& term, const Eigen::VectorXd& x, double h) {
  const Eigen::VectorXd g = gradient(term, x);
  const Eigen::MatrixXd H = dense_hessian(term, x, false);
  Eigen::VectorXd g_fd(x.size());
  Eigen::MatrixXd H_fd(x.size(), x.size());
  Eigen::VectorXd xp = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    xp[i] = x[i] + h;
    const double ep = term.evaluate(xp, nullptr, nullptr, false);
    const Eigen::VectorXd gp = gradient(term, xp);
    xp[i] = x[i] - h;
    const double em = term.evaluate(xp, nullptr, nullptr, false);
    const Eigen::VectorXd gm = gradient(term, xp);
    xp[i] = x[i];
    g_fd[i] = (ep - em) / (2 * h);
    H_fd.col(i) = (gp - gm) / (2 * h);
  }
  return {(g_fd - g).norm() / g.norm(), (H_fd - H).norm() / H.norm()};
}

}  // namespace tf::sim::test
