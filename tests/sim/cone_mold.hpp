#pragma once
// The conical cavity (female mold) of test_forming_cone and test_forming_convergence, and the
// wall profile of a formed sheet on it: h/h0 per band along the wall, each band's median (one
// crushed or torn face cannot move it), against the classical volume balance.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "tf/sim/forming/forming.hpp"
#include "small_machine.hpp"

namespace tf::sim::test {

constexpr double kPi = 3.14159265358979323846;

// A round block of radius r_out and height top with a conical cavity of rim radius r_rim and
// wall angle t (pointed, depth r_rim tan t); open at the bottom (the plate is below it).
Mesh cone_cavity_mold(double r_out, double top, double r_rim, double t, int segments, int rings) {
  Mesh m;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  const double depth = r_rim * std::tan(t);
  auto ring = [&](double r, double z) {
    const int first = static_cast<int>(V.size());
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * kPi * k / segments;
      V.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
    return first;
  };
  auto band = [&](int inner, int outer, bool up) {  // quads between two rings
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      if (up) {
        F.emplace_back(inner + k, outer + k, outer + k1);
        F.emplace_back(inner + k, outer + k1, inner + k1);
      } else {
        F.emplace_back(inner + k, outer + k1, outer + k);
        F.emplace_back(inner + k, inner + k1, outer + k1);
      }
    }
  };
  const int bottom = ring(r_out, 0);
  const int outer_top = ring(r_out, top);
  band(outer_top, bottom, true);  // outer wall, normal outward
  int prev = ring(r_rim, top);
  band(prev, outer_top, true);   // top annulus, normal up
  for (int i = 1; i < rings; ++i) {
    const double f = 1.0 - double(i) / rings;
    const int cur = ring(r_rim * f, top - depth * (1 - f));
    band(cur, prev, true);  // cone wall, normal toward the cavity's axis and up
    prev = cur;
  }
  const int apex = static_cast<int>(V.size());
  V.emplace_back(0, 0, top - depth);
  for (int k = 0; k < segments; ++k) F.emplace_back(apex, prev + k, prev + (k + 1) % segments);
  m.V.resize(static_cast<int>(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(static_cast<int>(i)) = V[i].transpose();
  m.F.resize(static_cast<int>(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<int>(i)) = F[i].transpose();
  return m;
}

struct ConeCase {
  double t = 45 * kPi / 180, r_rim = 0.035, top = 0.04;
  double depth() const { return r_rim * std::tan(t); }
  double wall() const { return depth() / std::sin(t); }
  Mesh mold() const { return cone_cavity_mold(0.048, top, r_rim, t, 96, 24); }
  Params params() const {
    Params p = small_machine();
    p.vacuum_max_time_s = 0.5;  // the sheet is on the wall within milliseconds
    return p;
  }
  // Volume balance h/h0 at distance S along the wall from the rim.
  double volume_balance(double S) const {
    const double H = depth();
    return (1 + std::cos(t)) / 2 * std::pow((H - S * std::sin(t)) / H, 1 / std::cos(t) - 1);
  }
};

struct WallProfile {
  std::vector<double> S;       // band centre, distance along the wall from the rim (m)
  std::vector<double> median;  // h/h0, median over the band's glued faces
  std::vector<double> mean;    // h/h0, plain mean (for the record)
  std::vector<int> count;
  double min_on_wall = 0;      // thinnest glued face on the wall, h/h0
};

inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  if (v.size() % 2) return v[m];
  return 0.5 * (v[m] + *std::max_element(v.begin(), v.begin() + m));
}

// Whether face f of the formed sheet has all three corners glued to the mold, and its centroid.
inline bool all_corners_glued(const FormingResult& r, int f) {
  for (int k = 0; k < 3; ++k)
    if (r.state[r.F(f, k)] != VertexState::kGlued) return false;
  return true;
}
inline Eigen::Vector3d formed_centroid(const FormingResult& r, int f) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) c += r.formed.row(r.F(f, k)).transpose() / 3;
  return c;
}

// Faces glued to the wall (all three vertices glued, centroid inside the rim and more than 1 mm
// below it) in `bins` bands over the outer `span` of the wall.
inline WallProfile cone_wall_profile(const ConeCase& cc, const Mesh& mold, const FormingResult& r, double h0,
                                     int bins = 5, double span = 0.8) {
  WallProfile w;
  std::vector<std::vector<double>> band(bins);
  w.min_on_wall = 1e9;
  const Eigen::Vector3d axis = mold.V.colwise().mean().transpose();
  for (int f = 0; f < r.F.rows(); ++f) {
    const bool glued = all_corners_glued(r, f);
    const Eigen::Vector3d c = formed_centroid(r, f);
    const double depth = cc.top - c.z();
    const double rad = std::hypot(c.x() - axis.x(), c.y() - axis.y());
    if (!glued || depth < 1e-3 || rad > cc.r_rim) continue;
    const double S = depth / std::sin(cc.t);
    const int b = static_cast<int>(S / cc.wall() * bins / span);
    if (b < 0 || b >= bins) continue;
    band[b].push_back(r.thickness_m[f] / h0);
    w.min_on_wall = std::min(w.min_on_wall, r.thickness_m[f] / h0);
  }
  for (int b = 0; b < bins; ++b) {
    w.S.push_back((b + 0.5) * span * cc.wall() / bins);
    w.count.push_back(static_cast<int>(band[b].size()));
    w.median.push_back(median_of(band[b]));
    double sum = 0;
    for (double v : band[b]) sum += v;
    w.mean.push_back(band[b].empty() ? 0 : sum / band[b].size());
  }
  return w;
}

}  // namespace tf::sim::test
