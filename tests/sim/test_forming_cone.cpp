// A conical cavity (female mold) with sticky contact: the wall thickness along the wall
// against the classical volume-balance result for free forming into a cone
//   h / h0 = ((1 + cos t) / 2) ((H - S sin t) / H)^(sec t - 1),
// t the wall angle from the horizontal, H the depth, S the distance along the wall from the rim.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <vector>

#include "tf/sim/forming/forming.hpp"

namespace tf::sim {
namespace {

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

TEST(FormingCone, WallThicknessFollowsTheVolumeBalance) {
  const double t = 45 * kPi / 180, r_rim = 0.035, top = 0.04, H = r_rim * std::tan(t);
  const Mesh mold = cone_cavity_mold(0.048, top, r_rim, t, 96, 24);
  Params p;
  p.sheet_width_mm = 120;
  p.sheet_length_mm = 130;
  p.chamber_depth_mm = 60;
  p.relaxation_time_s = 0.2;
  p.vacuum_max_time_s = 0.5;  // the sheet is on the wall within milliseconds
  SimulationOptions o;
  o.target_triangles = 2500;
  const FormingResult r = simulate_forming(mold, p, o);
  ASSERT_FALSE(r.phases.empty());
  std::printf("termination: %s\n", r.termination.c_str());
  // Faces glued to the wall: all three vertices glued, centroid inside the rim, below it.
  const int bins = 5;
  std::vector<double> sum(bins, 0), cnt(bins, 0);
  const double wall = H / std::sin(t);
  const Eigen::Vector3d rim_centre = mold.V.colwise().mean().transpose();  // x, y of the axis
  for (int f = 0; f < r.F.rows(); ++f) {
    bool glued = true;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      glued = glued && r.state[r.F(f, k)] == VertexState::kGlued;
      c += r.formed.row(r.F(f, k)).transpose() / 3;
    }
    const double depth = top - c.z();
    const double rad = std::hypot(c.x() - rim_centre.x(), c.y() - rim_centre.y());
    if (!glued || depth < 1e-3 || rad > r_rim) continue;
    const double S = depth / std::sin(t);
    const int b = static_cast<int>(S / wall * bins / 0.8);  // the outer 80 % of the wall
    if (b < 0 || b >= bins) continue;
    sum[b] += r.thickness_m[f] / (p.sheet_thickness_mm * 1e-3);
    cnt[b] += 1;
  }
  // Tolerance 0.12 in h/h0 per bin: the volume balance assumes the free part is a spherical
  // cap of uniform thickness that touches the wall along a circle and that nothing flows after
  // contact; the simulated bubble is thinner at its pole than at its rim (viscous-plastic
  // membrane), and the rim's corner is resolved by only a few triangles. Measured at 2500
  // triangles: deviations 0.01 to 0.07 (docs/simulation.md).
  double previous = 2;
  int checked = 0;
  for (int b = 0; b < bins; ++b) {
    if (cnt[b] < 3) continue;
    ++checked;
    const double S = (b + 0.5) * 0.8 * wall / bins;
    const double expect = (1 + std::cos(t)) / 2 * std::pow((H - S * std::sin(t)) / H, 1 / std::cos(t) - 1);
    std::printf("S = %5.1f mm: h/h0 = %.3f (simulated, %g faces), %.3f (volume balance)\n", S * 1e3, sum[b] / cnt[b],
                cnt[b], expect);
    EXPECT_NEAR(sum[b] / cnt[b], expect, 0.12) << "S = " << S * 1e3 << " mm";
    EXPECT_LT(sum[b] / cnt[b], previous);  // thinner deeper down the wall
    previous = sum[b] / cnt[b];
  }
  EXPECT_GE(checked, 4);
  // The pointed tip of the cavity cannot be reached by a finite mesh whose neighbours are
  // glued: allow a few free vertices there.
  EXPECT_TRUE(r.completed) << r.termination;
  int free_left = 0;
  for (auto st : r.state) free_left += st == VertexState::kFree;
  EXPECT_LE(free_left, 0.01 * r.formed.rows()) << r.termination;
}

}  // namespace
}  // namespace tf::sim
