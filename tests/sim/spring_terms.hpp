#pragma once
// Simple energy terms for solver tests, independent of the sheet energies: edge springs
// 1/2 k (l - L)^2 and a constant gravity load. Test-only (the library uses the real terms).
#include <Eigen/Dense>
#include <string_view>
#include <utility>
#include <vector>

#include "tf/sim/forming/energy.hpp"
#include "tf/sim/forming/sheet.hpp"

namespace tf::sim::testing {

class SpringTerm : public EnergyTerm {
 public:
  SpringTerm(std::vector<std::pair<int, int>> edges, std::vector<double> rest, double k)
      : edges_(std::move(edges)), rest_(std::move(rest)), k_(k) {}
  // Every edge of F, rest length from X.
  static SpringTerm from_mesh(const Faces& F, const Vertices& X, double k) {
    std::vector<std::pair<int, int>> e;
    for (int f = 0; f < F.rows(); ++f)
      for (int i = 0; i < 3; ++i) {
        int a = F(f, i), b = F(f, (i + 1) % 3);
        if (a > b) std::swap(a, b);
        e.emplace_back(a, b);
      }
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
    std::vector<double> L;
    for (auto [a, b] : e) L.push_back((X.row(a) - X.row(b)).norm());
    return SpringTerm(e, L, k);
  }
  std::string_view name() const override { return "springs"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* g, Triplets* h, bool psd) const override {
    double E = 0;
    for (size_t s = 0; s < edges_.size(); ++s) {
      const auto [a, b] = edges_[s];
      const Eigen::Vector3d d = x.segment<3>(3 * a) - x.segment<3>(3 * b);
      const double l = d.norm();
      E += 0.5 * k_ * (l - rest_[s]) * (l - rest_[s]);
      const Eigen::Vector3d u = d / l;
      if (g) {
        g->segment<3>(3 * a) += k_ * (l - rest_[s]) * u;
        g->segment<3>(3 * b) -= k_ * (l - rest_[s]) * u;
      }
      if (h) {
        double c = 1 - rest_[s] / l;
        if (psd) c = std::max(c, 0.0);
        const Eigen::Matrix3d H = k_ * (u * u.transpose() + c * (Eigen::Matrix3d::Identity() - u * u.transpose()));
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            h->emplace_back(3 * a + i, 3 * a + j, H(i, j));
            h->emplace_back(3 * b + i, 3 * b + j, H(i, j));
            h->emplace_back(3 * a + i, 3 * b + j, -H(i, j));
            h->emplace_back(3 * b + i, 3 * a + j, -H(i, j));
          }
      }
    }
    return E;
  }

 private:
  std::vector<std::pair<int, int>> edges_;
  std::vector<double> rest_;
  double k_;
};

// E = sum_i m_i g z_i.
class ConstantGravity : public EnergyTerm {
 public:
  ConstantGravity(Eigen::VectorXd mass_per_vertex, double g) : m_(std::move(mass_per_vertex)), g_(g) {}
  std::string_view name() const override { return "gravity"; }
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* grad, Triplets*, bool) const override {
    double E = 0;
    for (Eigen::Index i = 0; i < m_.size(); ++i) {
      E += m_[i] * g_ * x[3 * i + 2];
      if (grad) (*grad)[3 * i + 2] += m_[i] * g_;
    }
    return E;
  }

 private:
  Eigen::VectorXd m_;
  double g_;
};

}  // namespace tf::sim::testing
