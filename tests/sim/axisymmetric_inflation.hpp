#pragma once
// An independent solver of the free inflation of a clamped circular membrane, for
// test_forming_inflation_creep.cpp: the same continuum problem as the triangle simulation, in
// the radial coordinate only, written from the constitutive law as docs/simulation.md states it
// ("Energies and plasticity") and calling none of the library's energies, solver or plasticity.
//
// A material ring at flat radius R in [0, a] sits at (r(R), z(R)); its stretches are the
// meridional lambda_r = |d(r, z)/dR| and the hoop lambda_t = r / R. In the diagonal (r, theta)
// frame every tensor of the library is diagonal, so per material point (per element here):
//   total Green strain (flat reference)  eps = ((L_r - 1) / 2, (L_t - 1) / 2),  L = lambda^2;
//   energy per flat area of a spring of rest metric g and modulus factor f (St. Venant-Kirchhoff
//   in plane stress about the rest metric, its rest area sqrt(g_r g_t) per flat area):
//     W = 1/2 f Y h / (1 - nu^2) sqrt(g_r g_t) (E_r^2 + E_t^2 + 2 nu E_r E_t),  E = (L / g - 1) / 2;
//   elasticity: g = 1 + 2 eps_ref, eps_ref = eps^p, f = 1; a point that creeps in the step (the
//     yield test on the step's start: ||eps_k|| or ||eps_k - eps^p|| > c_yield, Frobenius norm)
//     has eps_ref = eps_k - (A / B) (eps_k - eps^p), f = B, A = exp(-c dt), B = (1 - A) / (c dt);
//   viscosity: (o / dt) times the same energy with g = L(x_k), f = 1;
//   h = the thickness at the step's start, h0 / (lambda_r lambda_t) (volume conservation);
//   after the step: eps^e = A eps^e_k + B (eps - eps_k) where it crept, A (eps - eps^p) where it
//   first yields at the step's end, unchanged elsewhere (the elastic reading stops the flow on
//   ||eps^e|| = c_yield and does not flow while ||eps - eps^p|| <= c_yield); eps^p = eps - eps^e.
// Vacuum: the potential -p V, V = integral of pi r^2 dz from the pole to the rim (the volume
// between the sheet and its flat plane). Inertia: lumped masses, the row sums of the consistent
// mass matrix (as the lattice's thirds of each face are). Backward Euler as the minimisation of
//   1/2 (x - x_hat)^T M (x - x_hat) / dt^2 + E_el + E_visc - p V,  x_hat = x_k + dt v_k,
// by Newton's method on the exact Hessian (banded, sparse LU) with a backtracking line search.
// Discretisation: N linear elements in R (uniform), one quadrature point at each element's middle
// (lambda_t = (r_i + r_i+1) / (R_i + R_i+1)); the pole node has r = 0, the rim node is clamped at
// (a, 0). Second order in 1 / N.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace tf::sim::axisymmetric {

struct Material {
  double youngs_modulus_pa = 0;
  double poisson_ratio = 0;
  double density_kg_per_m3 = 0;
  double thickness_m = 0;
  double creep_per_s = 0;         // 0: no creep
  double yield_strain = 0;
  bool yield_on_elastic_strain = false;
  double viscosity_s = 0;         // 0: no viscous term
};

class InflatedDisc {
 public:
  InflatedDisc(const Material& m, double radius_m, int elements, double pressure_pa)
      : m_(m), a_(radius_m), n_(elements), p_(pressure_pa) {
    if (elements < 2) throw std::invalid_argument("axisymmetric inflation: at least 2 elements");
    dR_ = a_ / n_;
    R_.resize(n_ + 1);
    for (int i = 0; i <= n_; ++i) R_[i] = a_ * i / n_;
    r_ = R_;
    z_.assign(n_ + 1, 0.0);
    vr_.assign(n_ + 1, 0.0);
    vz_.assign(n_ + 1, 0.0);
    mass_.assign(n_ + 1, 0.0);
    // Row sums of the consistent mass matrix, rho h0 integral of phi_i 2 pi R dR: the weights the
    // pressure's force has too (splitting each annulus at its middle instead gave the pole node
    // 3/4 of the mass its force belongs to, and a pole 1.2 % ahead of its neighbours).
    const double rho_h = m_.density_kg_per_m3 * m_.thickness_m;
    for (int e = 0; e < n_; ++e) {
      mass_[e] += 2 * M_PI * rho_h * dR_ * (R_[e] / 2 + dR_ / 6);
      mass_[e + 1] += 2 * M_PI * rho_h * dR_ * (R_[e] / 2 + dR_ / 3);
    }
    eps_p_.assign(n_, {0, 0});
    eps_start_.assign(n_, {0, 0});
    h_.assign(n_, m_.thickness_m);
  }

  double time() const { return t_; }
  double radius() const { return a_; }
  int elements() const { return n_; }
  double pole_deflection() const { return -z_[0]; }
  // -z at flat radius R (linear between nodes).
  double deflection_at(double R) const {
    const int e = std::clamp(static_cast<int>(R / dR_), 0, n_ - 1);
    const double w = (R - R_[e]) / dR_;
    return -((1 - w) * z_[e] + w * z_[e + 1]);
  }
  // Thickness at flat radius R: linear between element middles, constant before the first and
  // after the last (h is even in R at the pole).
  double thickness_at(double R) const {
    const double s = R / dR_ - 0.5;
    if (s <= 0) return h_[0];
    if (s >= n_ - 1) return h_[n_ - 1];
    const int e = static_cast<int>(s);
    const double w = s - e;
    return (1 - w) * h_[e] + w * h_[e + 1];
  }
  // Largest Frobenius norm of the total strain over the elements (for the test's reporting).
  double max_strain_norm() const {
    double mx = 0;
    for (int e = 0; e < n_; ++e) mx = std::max(mx, std::hypot(eps_start_[e][0], eps_start_[e][1]));
    return mx;
  }
  int creeping_elements() const {
    int k = 0;
    for (int e = 0; e < n_; ++e) k += creeps(e);
    return k;
  }

  // One backward Euler step of length dt; throws std::runtime_error when Newton fails.
  void step(double dt) {
    if (!(dt > 0)) throw std::invalid_argument("axisymmetric inflation: dt must be > 0");
    const double A = std::exp(-m_.creep_per_s * dt);
    const double cdt = m_.creep_per_s * dt;
    const double B = cdt > 0 ? -std::expm1(-cdt) / cdt : 1.0;
    // The springs of this step, per element: the elastic one and the viscous one.
    springs_.assign(n_, {});
    for (int e = 0; e < n_; ++e) {
      const double area = 2 * M_PI * mid(e) * dR_;  // flat area of the element's annulus
      const double stiff = 0.5 * m_.youngs_modulus_pa * h_[e] / (1 - m_.poisson_ratio * m_.poisson_ratio) * area;
      std::array<double, 2> ref = eps_p_[e];
      double f = 1;
      if (creeps(e)) {
        for (int c = 0; c < 2; ++c) ref[c] = eps_start_[e][c] - A / B * (eps_start_[e][c] - eps_p_[e][c]);
        f = B;
      }
      const double gr = 1 + 2 * ref[0], gt = 1 + 2 * ref[1];
      springs_[e].push_back({f * stiff * std::sqrt(gr * gt), gr, gt});
      if (m_.viscosity_s > 0) {
        const auto L = stretches(e, r_.data(), z_.data());
        springs_[e].push_back({m_.viscosity_s / dt * stiff * std::sqrt(L[0] * L[1]), L[0], L[1]});
      }
    }
    // x_hat and the Newton solve.
    std::vector<double> rh(n_ + 1), zh(n_ + 1);
    for (int i = 0; i <= n_; ++i) {
      rh[i] = r_[i] + dt * vr_[i];
      zh[i] = z_[i] + dt * vz_[i];
    }
    std::vector<double> r = r_, z = z_;
    newton(dt, rh, zh, r, z);
    // Plasticity at the step's end, then the thickness.
    for (int e = 0; e < n_; ++e) {
      const auto L = stretches(e, r.data(), z.data());
      const std::array<double, 2> eps{0.5 * (L[0] - 1), 0.5 * (L[1] - 1)};
      const std::array<double, 2> ee{eps[0] - eps_p_[e][0], eps[1] - eps_p_[e][1]};
      std::array<double, 2> ee_new = ee;
      bool flow = false;
      if (creeps(e)) {
        for (int c = 0; c < 2; ++c)
          ee_new[c] = A * (eps_start_[e][c] - eps_p_[e][c]) + B * (eps[c] - eps_start_[e][c]);
        flow = !m_.yield_on_elastic_strain || norm(ee) > m_.yield_strain;
      } else if (A < 1 && norm(m_.yield_on_elastic_strain ? ee : eps) > m_.yield_strain) {
        ee_new = {A * ee[0], A * ee[1]};
        flow = true;
      }
      if (flow && m_.yield_on_elastic_strain) {
        const double nn = norm(ee_new);
        if (nn < m_.yield_strain) {
          const std::array<double, 2> dir = nn > 0 ? ee_new : ee;
          const double nd = norm(dir);
          ee_new = {m_.yield_strain * dir[0] / nd, m_.yield_strain * dir[1] / nd};
        }
      }
      if (flow) eps_p_[e] = {eps[0] - ee_new[0], eps[1] - ee_new[1]};
      eps_start_[e] = eps;
      h_[e] = m_.thickness_m / std::sqrt(L[0] * L[1]);
    }
    for (int i = 0; i <= n_; ++i) {
      vr_[i] = (r[i] - r_[i]) / dt;
      vz_[i] = (z[i] - z_[i]) / dt;
    }
    r_ = r;
    z_ = z;
    t_ += dt;
  }

 private:
  struct Spring {
    double k;       // 1/2 f Y h / (1 - nu^2) sqrt(g_r g_t) x the element's flat area
    double gr, gt;  // rest metric
  };
  using Vec4 = Eigen::Vector4d;
  using Mat4 = Eigen::Matrix4d;

  double mid(int e) const { return 0.5 * (R_[e] + R_[e + 1]); }
  static double norm(const std::array<double, 2>& v) { return std::hypot(v[0], v[1]); }
  bool creeps(int e) const {
    if (!(m_.creep_per_s > 0)) return false;
    const std::array<double, 2>& ek = eps_start_[e];
    const std::array<double, 2> ee{ek[0] - eps_p_[e][0], ek[1] - eps_p_[e][1]};
    return norm(m_.yield_on_elastic_strain ? ee : ek) > m_.yield_strain;
  }
  std::array<double, 2> stretches(int e, const double* r, const double* z) const {
    const double dr = r[e + 1] - r[e], dz = z[e + 1] - z[e], s = r[e] + r[e + 1];
    return {(dr * dr + dz * dz) / (dR_ * dR_), s * s / (4 * mid(e) * mid(e))};
  }

  // Element e's membrane (elastic + viscous) and vacuum energy of q = (r_e, z_e, r_e+1, z_e+1),
  // with its gradient and Hessian.
  double element(int e, const Vec4& q, Vec4* g, Mat4* H) const {
    const double nu = m_.poisson_ratio, Rm = mid(e);
    const double dr = q[2] - q[0], dz = q[3] - q[1], s = q[0] + q[2];
    const double Lr = (dr * dr + dz * dz) / (dR_ * dR_), Lt = s * s / (4 * Rm * Rm);
    double W = 0, Wr = 0, Wt = 0, Wrr = 0, Wtt = 0, Wrt = 0;
    for (const Spring& sp : springs_[e]) {
      const double Er = 0.5 * (Lr / sp.gr - 1), Et = 0.5 * (Lt / sp.gt - 1);
      W += sp.k * (Er * Er + Et * Et + 2 * nu * Er * Et);
      Wr += sp.k * (Er + nu * Et) / sp.gr;
      Wt += sp.k * (Et + nu * Er) / sp.gt;
      Wrr += sp.k / (2 * sp.gr * sp.gr);
      Wtt += sp.k / (2 * sp.gt * sp.gt);
      Wrt += sp.k * nu / (2 * sp.gr * sp.gt);
    }
    // Vacuum: -p pi / 3 (z2 - z1)(r1^2 + r1 r2 + r2^2), the frustum's volume.
    const double S = q[0] * q[0] + q[0] * q[2] + q[2] * q[2];
    const double cv = -p_ * M_PI / 3;
    W += cv * dz * S;
    if (g || H) {
      const Vec4 gLr = 2 / (dR_ * dR_) * Vec4(-dr, -dz, dr, dz);
      const Vec4 gLt = s / (2 * Rm * Rm) * Vec4(1, 0, 1, 0);
      const Vec4 gV = cv * Vec4(dz * (2 * q[0] + q[2]), -S, dz * (q[0] + 2 * q[2]), S);
      if (g) *g = Wr * gLr + Wt * gLt + gV;
      if (H) {
        Mat4 K = Wrr * gLr * gLr.transpose() + Wtt * gLt * gLt.transpose() +
                 Wrt * (gLr * gLt.transpose() + gLt * gLr.transpose());
        const double w = Wr * 2 / (dR_ * dR_);
        for (int c = 0; c < 2; ++c) {
          K(c, c) += w;
          K(c + 2, c + 2) += w;
          K(c, c + 2) -= w;
          K(c + 2, c) -= w;
        }
        const double wt = Wt / (2 * Rm * Rm);
        K(0, 0) += wt;
        K(2, 2) += wt;
        K(0, 2) += wt;
        K(2, 0) += wt;
        Mat4 V = Mat4::Zero();
        V(0, 0) = V(2, 2) = 2 * dz;
        V(0, 2) = V(2, 0) = dz;
        V(0, 1) = V(1, 0) = -(2 * q[0] + q[2]);
        V(0, 3) = V(3, 0) = 2 * q[0] + q[2];
        V(2, 1) = V(1, 2) = -(q[0] + 2 * q[2]);
        V(2, 3) = V(3, 2) = q[0] + 2 * q[2];
        *H = K + cv * V;
      }
    }
    return W;
  }

  // Unknowns: z_0, then r_i, z_i for i = 1 .. N-1 (r_0 = 0 and the rim are prescribed).
  int dof(int node, int c) const {
    if (node == 0) return c == 1 ? 0 : -1;
    if (node == n_) return -1;
    return 2 * node - 1 + c;
  }

  double potential(double dt, const std::vector<double>& rh, const std::vector<double>& zh,
                   const std::vector<double>& r, const std::vector<double>& z, Eigen::VectorXd* grad,
                   std::vector<Eigen::Triplet<double>>* trip) const {
    double P = 0;
    const int nd = 2 * n_ - 1;
    if (grad) grad->setZero(nd);
    for (int i = 0; i < n_; ++i) {  // inertia of the free coordinates
      const double mi = mass_[i] / (dt * dt);
      for (int c = 0; c < 2; ++c) {
        const int d = dof(i, c);
        if (d < 0) continue;
        const double diff = c == 0 ? r[i] - rh[i] : z[i] - zh[i];
        P += 0.5 * mi * diff * diff;
        if (grad) (*grad)[d] += mi * diff;
        if (trip) trip->emplace_back(d, d, mi);
      }
    }
    for (int e = 0; e < n_; ++e) {
      const Vec4 q(r[e], z[e], r[e + 1], z[e + 1]);
      Vec4 g;
      Mat4 H;
      P += element(e, q, grad ? &g : nullptr, trip ? &H : nullptr);
      int d[4] = {dof(e, 0), dof(e, 1), dof(e + 1, 0), dof(e + 1, 1)};
      for (int a = 0; a < 4; ++a) {
        if (d[a] < 0) continue;
        if (grad) (*grad)[d[a]] += g[a];
        if (trip)
          for (int b = 0; b < 4; ++b)
            if (d[b] >= 0) trip->emplace_back(d[a], d[b], H(a, b));
      }
    }
    return P;
  }

  void apply(const Eigen::VectorXd& y, std::vector<double>& r, std::vector<double>& z) const {
    z[0] = y[0];
    for (int i = 1; i < n_; ++i) {
      r[i] = y[2 * i - 1];
      z[i] = y[2 * i];
    }
  }

  void newton(double dt, const std::vector<double>& rh, const std::vector<double>& zh, std::vector<double>& r,
              std::vector<double>& z) const {
    const int nd = 2 * n_ - 1;
    Eigen::VectorXd y(nd);
    y[0] = z[0];
    for (int i = 1; i < n_; ++i) {
      y[2 * i - 1] = r[i];
      y[2 * i] = z[i];
    }
    std::vector<double> rt = r, zt = z;
    for (int it = 0; it < 60; ++it) {
      Eigen::VectorXd g;
      std::vector<Eigen::Triplet<double>> trip;
      apply(y, r, z);
      const double P = potential(dt, rh, zh, r, z, &g, &trip);
      Eigen::SparseMatrix<double> H(nd, nd);
      H.setFromTriplets(trip.begin(), trip.end());
      Eigen::VectorXd d;
      double shift = 0;
      const double diag_max = H.diagonal().cwiseAbs().maxCoeff();
      for (int tries = 0;; ++tries) {
        Eigen::SparseMatrix<double> Hs = H;
        if (shift > 0)
          for (int k = 0; k < nd; ++k) Hs.coeffRef(k, k) += shift;
        Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
        lu.compute(Hs);
        if (lu.info() == Eigen::Success) {
          d = lu.solve(-g);
          if (lu.info() == Eigen::Success && g.dot(d) < 0) break;
        }
        if (tries > 20) throw std::runtime_error("axisymmetric inflation: no descent direction");
        shift = shift > 0 ? 10 * shift : 1e-8 * diag_max;
      }
      double alpha = 1;
      for (int ls = 0;; ++ls) {
        if ((alpha * d).cwiseAbs().maxCoeff() < 1e-13) break;  // at round-off: nothing left to decrease
        apply(y + alpha * d, rt, zt);
        if (potential(dt, rh, zh, rt, zt, nullptr, nullptr) <= P + 1e-4 * alpha * g.dot(d)) break;
        if (ls > 40) throw std::runtime_error("axisymmetric inflation: line search failed at t = " + std::to_string(t_));
        alpha *= 0.5;
      }
      y += alpha * d;
      if ((alpha * d).cwiseAbs().maxCoeff() < 1e-11) {
        apply(y, r, z);
        return;
      }
    }
    throw std::runtime_error("axisymmetric inflation: Newton did not converge at t = " + std::to_string(t_));
  }

  Material m_;
  double a_;
  int n_;
  double p_;
  double dR_ = 0;
  double t_ = 0;
  std::vector<double> R_, r_, z_, vr_, vz_, mass_, h_;
  std::vector<std::array<double, 2>> eps_p_, eps_start_;
  std::vector<std::vector<Spring>> springs_;
};

}  // namespace tf::sim::axisymmetric
